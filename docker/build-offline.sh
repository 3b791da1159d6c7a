#!/usr/bin/env bash
# Build the dashboard's Docker image where the build cannot reach the internet: a base image made
# locally with Debian's mmdebstrap when none can be pulled, and the Python dependencies from a
# wheelhouse built on the host and served to the build on loopback only. docs/docker.md says more.
#
#   docker/build-offline.sh [--port N] [--python PY] [TAG [DOCKER-BUILD-OPTION...]]
#
#   TAG            the image's tag (default mrtrack); DOCKER-BUILD-OPTION: passed on (--no-cache, say)
#   --port N       the loopback port the wheelhouse is served on (default 0: a free one)
#   --python PY    the interpreter that builds the wheels (default python3). Its minor version must be
#                  the base image's (a wheel built for 3.12 does not install on 3.11): checked first.
#
# MRTRACK_BASE=IMAGE    a base image to use as it is (python:3.11-slim, or any with python3 >= 3.11
#                       and its venv module); default: python:3.11-slim if it is here or can be
#                       pulled, otherwise local/bookworm-python:3.11, made once by mmdebstrap
# MRTRACK_WHEELHOUSE=DIR where the wheels are kept between builds (default ~/.cache/mrtrack-wheelhouse)
#
# Every step says its name; a failing step is named on stderr. The loopback server is stopped by its
# process id however the script ends. The build stage's image (left untagged by a daemon without
# BuildKit) is removed after the build, by its label.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { echo "usage: docker/build-offline.sh [--port N] [--python PY] [TAG [DOCKER-BUILD-OPTION...]]" >&2; }
PORT_ASKED=0
PYTHON=python3
while [ $# -gt 0 ]; do
    case $1 in
        --port)
            [ $# -ge 2 ] || { usage; echo "build-offline: --port needs a number" >&2; exit 2; }
            PORT_ASKED=$2; shift 2 ;;
        --port=*) PORT_ASKED=${1#--port=}; shift ;;
        --python)
            [ $# -ge 2 ] || { usage; echo "build-offline: --python needs an interpreter" >&2; exit 2; }
            PYTHON=$2; shift 2 ;;
        --python=*) PYTHON=${1#--python=}; shift ;;
        -h|--help) usage; exit 0 ;;
        *) break ;;
    esac
done
if ! [[ $PORT_ASKED =~ ^[0-9]+$ ]] || [ "${#PORT_ASKED}" -gt 5 ] || [ "$PORT_ASKED" -gt 65535 ]; then
    echo "build-offline: --port $PORT_ASKED is not a port number from 0 to 65535 (0: a free one)" >&2
    exit 2
fi
if ! command -v "$PYTHON" >/dev/null 2>&1; then
    echo "build-offline: --python $PYTHON: no such interpreter on PATH" >&2
    exit 2
fi
TAG=${1:-mrtrack}
shift || true
STAGE_LABEL="org.multirate-tracking.stage=build"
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

step "python versions (wheels by $PYTHON, the image's python3)"
HOST_PY=$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
IMAGE_PY=$(docker run --rm --network none --entrypoint python3 "$BASE" \
    -c 'import sys; print("%d.%d" % sys.version_info[:2])')
if [ "$HOST_PY" != "$IMAGE_PY" ]; then
    echo "build-offline: the wheels would be built by $PYTHON (Python $HOST_PY), but $BASE runs Python" \
        "$IMAGE_PY, which cannot install them: pass --python python$IMAGE_PY (or MRTRACK_BASE with Python $HOST_PY)" >&2
    exit 2
fi

step "wheelhouse ($WHEELHOUSE)"
mkdir -p "$WHEELHOUSE"
"$PYTHON" -m pip wheel --quiet --disable-pip-version-check -w "$WHEELHOUSE" . setuptools wheel
rm -f "$WHEELHOUSE"/multirate_tracking-*.whl  # the image installs the project from the build context

step "wheelhouse served on loopback"
"$PYTHON" -u -m http.server --bind 127.0.0.1 --directory "$WHEELHOUSE" "$PORT_ASKED" >"$WORK/http.log" 2>&1 &
SERVER_PID=$!
PORT=
for _ in $(seq 100); do
    PORT=$(sed -n 's/.* port \([0-9][0-9]*\).*/\1/p' "$WORK/http.log" | head -n 1)
    [ -n "$PORT" ] && break
    kill -0 "$SERVER_PID" 2>/dev/null || { cat "$WORK/http.log" >&2; exit 1; }
    sleep 0.1
done
[ -n "$PORT" ] || { echo "build-offline: the loopback server gave no port (port $PORT_ASKED taken?):" \
    "$(tail -n 3 "$WORK/http.log")" >&2; exit 1; }

step "docker build -t $TAG"
docker build --network host --tag "$TAG" \
    --build-arg BASE="$BASE" \
    --build-arg PIP_FIND_LINKS="http://127.0.0.1:$PORT/" \
    --build-arg PIP_NO_INDEX=1 \
    "$@" .

step "remove the build stage's image"
# a daemon without BuildKit leaves the build stage's image untagged (the size of the venv); BuildKit leaves none
stale=$(docker image ls --quiet --filter dangling=true --filter "label=$STAGE_LABEL")
if [ -n "$stale" ]; then docker image rm $stale >/dev/null 2>&1 || true; fi
STEP=done
