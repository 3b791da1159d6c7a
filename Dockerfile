# The hosted demo of the design dashboard. With the internet:
#   docker build -t mrtrack .
#   docker run -d --restart unless-stopped -p 127.0.0.1:8080:8080 --read-only --tmpfs /tmp --cap-drop ALL \
#       --security-opt no-new-privileges --memory 2g -v mrtrack-exports:/home/mrtrack/exports mrtrack
# Without it (a local base image, the dependencies from a wheelhouse on loopback): docs/docker.md.
ARG BASE=python:3.11-slim

# -- build: the project and its dependencies into a venv (PEP 668: Debian's python3 wants one) ----------
FROM ${BASE} AS build
# the stage's image is left untagged by a daemon without BuildKit: docker/build-offline.sh removes it by this
LABEL org.multirate-tracking.stage=build
# pip reads these from the environment; an offline build points them at a wheelhouse
ARG PIP_INDEX_URL
ARG PIP_FIND_LINKS
ARG PIP_NO_INDEX
ARG PIP_TRUSTED_HOST
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONDONTWRITEBYTECODE=1
WORKDIR /src
COPY pyproject.toml setup.py README.md LICENSE ./
COPY core ./core
COPY app ./app
COPY static ./static
# pip compiles every module to bytecode here (the image's root is read-only when it runs);
# pip and setuptools leave the venv afterwards (nothing in the image installs anything), and so do
# the dependencies' own test suites (about 100 MB that nothing imports)
RUN python3 -m venv /opt/mrtrack \
 && /opt/mrtrack/bin/python -m pip install --quiet . \
 && /opt/mrtrack/bin/python -m pip uninstall --quiet --yes pip setuptools \
 && find /opt/mrtrack/lib -type d -name tests -prune -exec rm -rf {} + \
 && mrtrack_version="$(/opt/mrtrack/bin/python -c 'import core; print(core.__version__)')" \
 && echo "multirate-tracking ${mrtrack_version} installed"

# -- the image: the venv, the compiled kernels and the start family, a non-root user ---------------------
FROM ${BASE}
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PATH=/opt/mrtrack/bin:${PATH} \
    MRTRACK_CACHE=/tmp/mrtrack-cache \
    MRTRACK_CACHE_SEED=/opt/mrtrack/cache \
    MPLCONFIGDIR=/tmp/matplotlib
COPY --from=build /opt/mrtrack /opt/mrtrack
# Built as root into the read-only seed (core.cache_dir): the paper-ramp family the server opens with,
# and every kernel of the hot path compiled by numba (app.runtime.warm.warm_up). At run time the caches
# live in /tmp (a tmpfs on a read-only root), filled from the seed in milliseconds, so the first
# flight loads machine code instead of compiling.
RUN MRTRACK_CACHE=/opt/mrtrack/cache MRTRACK_CACHE_SEED= python -c "from app.model.state import Settings; \
from core.rotorcraft.design import design_family; design_family(Settings.initial().design); \
from app.runtime.warm import warm_up; print(f'compiled in {warm_up():.1f} s')" \
 && chmod -R a+rX,go-w /opt/mrtrack/cache \
 && useradd --create-home --uid 10001 --shell /usr/sbin/nologin mrtrack \
 && mkdir -p /home/mrtrack/exports && chown mrtrack:mrtrack /home/mrtrack/exports

USER 10001:10001
WORKDIR /home/mrtrack
# exports go here: a volume (anonymous unless one is named at run time), writable on a read-only root
VOLUME ["/home/mrtrack/exports"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD ["python", "-c", "import urllib.request, sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8080/', timeout=4).status == 200 else 1)"]
CMD ["mrtrack", "serve", "--host", "0.0.0.0", "--port", "8080", "--export-dir", "/home/mrtrack/exports"]
