#!/usr/bin/env bash
# Build the dashboard's Docker image where the build cannot reach the internet: a base image made
# locally with Debian's mmdebstrap when none can be pulled, and the Python dependencies from a
# wheelhouse built on the host and served to the build on loopback only. docs/docker.md says more.
#
#   docker/build-offline.sh [TAG [DOCKER-BUILD-OPTION...]]    (default tag: mrtrack; --no-cache, say)
#
# MRTRACK_BASE=IMAGE    a base image to use as it is (python:3.11-slim, or any with python3 >= 3.11
#                       and its venv module); default: python:3.11-slim if it is here or can be
#                       pulled, otherwise local/bookworm-python:3.11, made once by mmdebstrap
# MRTRACK_WHEELHOUSE=DIR where the wheels are kept between builds (default ~/.cache/mrtrack-wheelhouse)
#
# Every step says its name; a failing step is named on stderr. The loopback server is stopped by its
# process id however the script ends.
set -euo pipefail
cd "$(dirname "$0")/.."

TAG=${1:-mrtrack}
shift || true
WHEELHOUSE=${MRTRACK_WHEELHOUSE:-$HOME/.cache/mrtrack-wheelhouse}
LOCAL_BASE=local/bookworm-python:3.11
STEP=start
SERVER_PID=
WORK=$(mktemp -d)

cleanup() {
    rc=$?
    if [ -n "$SERVER_PID" ]; then kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true; fi
    rm -rf "$WORK"
    if [ "$rc" -ne 0 ]; then echo "build-offline: failed at step: $STEP (exit $rc)" >&2; fi
    exit "$rc"
}
trap cleanup EXIT
step() { STEP=$1; echo "build-offline: $STEP" >&2; }

step "base image"
BASE=${MRTRACK_BASE:-}
if [ -z "$BASE" ]; then
    if docker image inspect python:3.11-slim >/dev/null 2>&1 \
        || timeout 60 docker pull --quiet python:3.11-slim >/dev/null 2>&1; then
        BASE=python:3.11-slim
    else
        BASE=$LOCAL_BASE
        if ! docker image inspect "$BASE" >/dev/null 2>&1; then
            step "base image: mmdebstrap bookworm (python3, python3-venv)"
            mmdebstrap --quiet --variant=minbase --include=python3,python3-venv bookworm "$WORK/base.tar"
            step "base image: docker import $BASE"
            docker import "$WORK/base.tar" "$BASE" >/dev/null
            rm -f "$WORK/base.tar"
        fi
    fi
fi
echo "build-offline: base image $BASE" >&2

step "wheelhouse ($WHEELHOUSE)"
mkdir -p "$WHEELHOUSE"
python3 -m pip wheel --quiet --disable-pip-version-check -w "$WHEELHOUSE" . setuptools wheel
rm -f "$WHEELHOUSE"/multirate_tracking-*.whl  # the image installs the project from the build context

step "wheelhouse served on loopback"
python3 -u -m http.server --bind 127.0.0.1 --directory "$WHEELHOUSE" 0 >"$WORK/http.log" 2>&1 &
SERVER_PID=$!
PORT=
for _ in $(seq 100); do
    PORT=$(sed -n 's/.* port \([0-9][0-9]*\).*/\1/p' "$WORK/http.log" | head -n 1)
    [ -n "$PORT" ] && break
    kill -0 "$SERVER_PID" 2>/dev/null || { cat "$WORK/http.log" >&2; exit 1; }
    sleep 0.1
done
[ -n "$PORT" ] || { echo "build-offline: the loopback server gave no port" >&2; exit 1; }

step "docker build -t $TAG"
docker build --network host --tag "$TAG" \
    --build-arg BASE="$BASE" \
    --build-arg PIP_FIND_LINKS="http://127.0.0.1:$PORT/" \
    --build-arg PIP_NO_INDEX=1 \
    "$@" .
STEP=done
