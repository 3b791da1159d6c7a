"""Benchmark: the Docker image from nothing, its size, and its start to the first flight.

- build: ``docker/build-offline.sh`` with nothing cached: the local base image removed (made again by
  mmdebstrap unless python:3.11-slim can be pulled), an empty wheelhouse (every wheel downloaded
  from the package index), ``docker build --no-cache``; then a rebuild after a source change
  (a file of app/ touched: the layers from ``COPY app`` on are built again, the wheelhouse reused);
- size: ``docker image inspect``'s Size;
- start: the image run hardened (the README's flags, a new named volume) N times: seconds from
  ``docker run`` to the server's "designed and flown" line, on the host's clock, and the server's
  own figure (seconds since its process started).

Removes the tag it builds and the local base image before the build: do not point it at an image
you keep. Usage: python3 benchmarks/bench_docker.py [--tag TAG] [--runs N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HARDENED = ["--read-only", "--tmpfs", "/tmp", "--cap-drop", "ALL", "--security-opt", "no-new-privileges",
            "--memory", "2g"]


def docker(*args: str, check: bool = True) -> str:
    return subprocess.run(["docker", *args], capture_output=True, text=True, check=check, timeout=600).stdout


def build(tag: str, wheelhouse: str, *options: str) -> float:
    t0 = time.monotonic()
    subprocess.run([str(ROOT / "docker" / "build-offline.sh"), tag, *options], cwd=ROOT, check=True,
                   env={**os.environ, "MRTRACK_WHEELHOUSE": wheelhouse}, stdout=subprocess.DEVNULL)
    return time.monotonic() - t0


def start(tag: str) -> tuple[float, float]:
    """(host seconds from `docker run` to the first-flight line, the server's own seconds)."""
    volume = f"mrtrack-bench-{uuid.uuid4().hex[:12]}"
    docker("volume", "create", volume)
    cid = ""
    try:
        t0 = time.monotonic()
        cid = docker("run", "--detach", *HARDENED, "-v", f"{volume}:/home/mrtrack/exports",
                     "-p", "127.0.0.1::8080", tag).strip()
        deadline = t0 + 120
        while time.monotonic() < deadline:
            logs = subprocess.run(["docker", "logs", cid], capture_output=True, text=True).stdout
            m = re.search(r"flown ([0-9.]+) s after launch", logs)
            if m:
                return time.monotonic() - t0, float(m.group(1))
            time.sleep(0.05)
        raise RuntimeError(f"no first flight within 120 s:\n{logs}")
    finally:
        if cid:
            docker("rm", "--force", cid, check=False)
        docker("volume", "rm", "--force", volume, check=False)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tag", default="mrtrack:bench")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "docker.json"))
    args = ap.parse_args()

    docker("rmi", "--force", args.tag, "local/bookworm-python:3.11", check=False)
    with tempfile.TemporaryDirectory(prefix="mrtrack-bench-wheels-") as wheelhouse:
        cold = build(args.tag, wheelhouse, "--no-cache")
        touched = ROOT / "app" / "__init__.py"
        text = touched.read_text()
        try:
            touched.write_text(text + "\n")  # a source change: the layers from COPY app on are built again
            rebuild = build(args.tag, wheelhouse)
        finally:
            touched.write_text(text)
    size = int(docker("image", "inspect", "--format", "{{.Size}}", args.tag).strip())
    starts = [start(args.tag) for _ in range(args.runs)]
    result = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
                   f"docker {docker('version', '--format', '{{.Server.Version}}').strip()}",
        "build_from_nothing_s": round(cold, 1),
        "rebuild_after_source_change_s": round(rebuild, 1),
        "image_size_bytes": size,
        "image_size_gb": round(size / 1e9, 2),
        "first_flight_host_s": [round(h, 2) for h, _ in starts],
        "first_flight_server_s": [s for _, s in starts],
    }
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    docker("rmi", "--force", args.tag, check=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
