"""Exports: file names, the 3-D view as PNG, Fig. 6-8 analogs, the run as .npz + JSON.

Plots only: every number comes from the SimResult arrays that core computed.
"""

from __future__ import annotations

import io
import re
import time
from pathlib import Path

import numpy as np

_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


def sanitize(name: str, default: str = "export") -> str:
    """A file-name stem safe anywhere: [A-Za-z0-9._-] only, no "..", no leading dot, at most 80 characters."""
    stem = re.sub(r"\.{2,}", "_", _SAFE.sub("_", str(name))).strip("._-")[:80]
    return stem or default


def stamped(stem: str) -> str:
    return f"{sanitize(stem)}-{time.strftime('%Y%m%d-%H%M%S')}"


def save(export_dir: Path, filename: str, content: bytes) -> Path:
    """Write ``content`` to export_dir/filename (filename sanitized again; never outside export_dir)."""
    export_dir.mkdir(parents=True, exist_ok=True)
    stem, dot, ext = filename.rpartition(".")
    name = f"{sanitize(stem)}.{sanitize(ext, 'bin')}" if dot else sanitize(filename)
    path = export_dir / name
    path.write_bytes(content)
    return path


def png_bytes(image: np.ndarray) -> bytes:
    """An (H, W, 3|4) uint8 image as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg

    buf = io.BytesIO()
    mpimg.imsave(buf, np.ascontiguousarray(image), format="png")
    return buf.getvalue()


def figure_bytes(run, fmt: str, title: str = "", single_run=None) -> bytes:
    """The Fig. 6-8 analogs of ``run`` (core.report.run_figure) as PNG or PDF bytes."""
    import matplotlib

    matplotlib.use("Agg")
    from core.report import run_figure

    buf = io.BytesIO()
    run_figure(run, single_run, title).savefig(buf, format=fmt, dpi=110)
    return buf.getvalue()
