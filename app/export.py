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


FIG6_GROUPS = (
    ("actuation [deg]", "u", slice(0, 4), ("theta_0", "theta_1s", "theta_1c", "theta_0t"), True),
    ("v_E [m/s]", "x_e", slice(0, 3), ("u", "v", "w"), False),
    ("omega_E [deg/s]", "x_e", slice(3, 6), ("p", "q", "r"), True),
    ("p_E [m]", "p_E", slice(0, 3), ("x", "y", "z"), False),
    ("lambda_E [deg]", "lambda_E", slice(0, 3), ("phi", "theta", "psi"), True),
)  # (title, SimResult array, columns, labels, shown in degrees); x_e = [v, omega, p, lambda] (Eq. 29)


def time_series(run) -> list[tuple[str, np.ndarray, list[tuple[str, np.ndarray]]]]:
    """The Fig. 6 groups of ``run``: (title, t, [(label, values)]), degrees where labelled."""
    t = np.asarray(run.t, dtype=float)
    out = []
    for title, attr, sl, labels, deg in FIG6_GROUPS:
        a = np.asarray(getattr(run, attr), dtype=float)[:, sl]
        if deg:
            a = np.degrees(a)
        out.append((title, t, [(lab, a[:, i]) for i, lab in enumerate(labels)]))
    return out


def figure_bytes(run, fmt: str, title: str = "", single_run=None) -> bytes:
    """The Fig. 6-8 analog of ``run`` (time histories and the path) as PNG or PDF bytes."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    groups = time_series(run)
    fig = Figure(figsize=(8.5, 11.0), constrained_layout=True)
    axes = fig.subplots(len(groups) + 1, 1)
    for ax, (name, t, series) in zip(axes, groups):
        for lab, y in series:
            ax.plot(t, y, lw=1.0, label=lab)
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=len(series))
    axes[-2].set_xlabel("t [s]")
    ax = axes[-1]
    p = np.asarray(run.x)[:, 6:9]
    ref = np.asarray(run.p_ref)
    ax.plot(ref[:, 0], -ref[:, 2], "k--", lw=1.0, label="reference")
    ax.plot(p[:, 0], -p[:, 2], lw=1.2, label="flown (multi-rate)")
    if single_run is not None:
        ps = np.asarray(single_run.x)[:, 6:9]
        ax.plot(ps[:, 0], -ps[:, 2], lw=1.0, label="flown (single-rate)")
    if len(run.gps_p):
        g = np.asarray(run.gps_p)
        ax.plot(g[:, 0], -g[:, 2], ".", ms=2, label="GPS fixes")
    ax.set_xlabel("north [m]")
    ax.set_ylabel("altitude [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110)
    return buf.getvalue()
