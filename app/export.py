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
    ("v [m/s]", "x", slice(0, 3), ("u", "v", "w"), False),
    ("omega [deg/s]", "x", slice(3, 6), ("p", "q", "r"), True),
    ("p_E [m]", "p_E", slice(0, 3), ("x", "y", "z"), False),
    ("lambda_E [deg]", "lambda_E", slice(0, 3), ("phi", "theta", "psi"), True),
)  # (title, SimResult array, columns, labels, shown in degrees); truth state x: v at 0-2, omega at 3-5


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
    """The Fig. 6-8 analogs of ``run`` as PNG or PDF bytes: the time histories (actuation, v,
    omega, p_E, lambda_E; dashed: the single-rate run if given) and the 3-D path with the fixes."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    groups = time_series(run)
    fig = Figure(figsize=(8.5, 14.0), constrained_layout=True)
    grid = fig.add_gridspec(len(groups) + 2, 1)
    axes = [fig.add_subplot(grid[i, 0]) for i in range(len(groups))]
    for ax, (name, t, series) in zip(axes, groups):  # Fig. 6-7 analog
        for lab, y in series:
            ax.plot(t, y, lw=1.0, label=lab)
        if single_run is not None:
            for (_, t2, series2) in [g for g in time_series(single_run) if g[0] == name]:
                for j, (lab, y) in enumerate(series2):
                    ax.plot(t2, y, "--", lw=0.8, color=f"C{j}")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=len(series))
    axes[-1].set_xlabel("t [s]" + ("  (dashed: single-rate)" if single_run is not None else ""))
    ax = fig.add_subplot(grid[len(groups):, 0], projection="3d")  # Fig. 8 analog: north, east, up
    p = np.asarray(run.x)[:, 6:9]
    ref = np.asarray(run.p_ref)
    ax.plot(ref[:, 0], ref[:, 1], -ref[:, 2], "k--", lw=1.0, label="reference")
    ax.plot(p[:, 0], p[:, 1], -p[:, 2], lw=1.2, label="flown (multi-rate)")
    if single_run is not None:
        ps = np.asarray(single_run.x)[:, 6:9]
        ax.plot(ps[:, 0], ps[:, 1], -ps[:, 2], lw=1.0, label="flown (single-rate)")
    if len(run.gps_p):
        g = np.asarray(run.gps_p)
        ax.scatter(g[:, 0], g[:, 1], -g[:, 2], s=2, c="C3", label="position fixes")
    mid, half = 0.5 * (ref.max(0) + ref.min(0)), 0.5 * float((ref.max(0) - ref.min(0)).max()) + 1.0
    ax.set_xlim(mid[0] - half, mid[0] + half)  # equal scales, so the path looks as flown
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(-mid[2] - half, -mid[2] + half)
    ax.set_xlabel("north [m]")
    ax.set_ylabel("east [m]")
    ax.set_zlabel("up [m]")
    ax.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110)
    return buf.getvalue()
