# The hosted demo of the design dashboard: `docker build -t mrtrack . && docker run -p 8080:8080 mrtrack`
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    MRTRACK_CACHE=/home/mrtrack/.cache/mrtrack

RUN useradd --create-home --uid 10001 mrtrack
WORKDIR /src
COPY pyproject.toml README.md ./
COPY core ./core
COPY app ./app
COPY static ./static
RUN pip install . && rm -rf /src

USER mrtrack
WORKDIR /home/mrtrack
# design the paper-ramp family once at build time, so the container opens with it from the disk cache
RUN python -c "from app.state import Settings; from core.rotorcraft.design import design_family; design_family(Settings.initial().design)"
# compile the truth model, the trim, the linearization and the flight loop (numba) once at build time, as
# this user, into $MRTRACK_CACHE/numba (core/jit.py): the container's first flight loads machine code
RUN python -c "from core.simulate import warm_up; print(f'compiled in {warm_up():.1f} s')"

EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD python -c "import urllib.request, sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8080/', timeout=4).status == 200 else 1)"
CMD ["mrtrack", "serve", "--host", "0.0.0.0", "--port", "8080", "--export-dir", "/home/mrtrack/exports"]
