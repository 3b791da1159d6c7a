"""Exports: file names, the 3-D view as PNG (titled, with its legend and its scale), the maneuver as a GIF
(app.view.maneuver draws it from the view's data), Fig. 6-8 analogs, the run as .npz + JSON.

Plots only: every number comes from the SimResult arrays that core computed.
"""

from __future__ import annotations

import io
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from core.cache_dir import megabytes_from_env
from core.text import plain_title

_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


def sanitize(name: str, default: str = "export") -> str:
    """A file-name stem safe anywhere: [A-Za-z0-9._-] only, no "..", no leading dot, at most 80 characters."""
    stem = re.sub(r"\.{2,}", "_", _SAFE.sub("_", str(name))).strip("._-")[:80]
    return stem or default


#: the export folder's size limit (every session writes there): $MRTRACK_EXPORT_MB, default 200 MB
DEFAULT_EXPORT_MB = 200.0


def export_limit_bytes() -> float:
    """The export folder's limit in bytes, from $MRTRACK_EXPORT_MB (a bad value: the default)."""
    return megabytes_from_env("MRTRACK_EXPORT_MB", DEFAULT_EXPORT_MB)


def prune(export_dir: Path, keep: tuple[Path, ...] = (), limit_bytes: float | None = None) -> list[Path]:
    """Remove the oldest files of ``export_dir`` (by modification time, this folder's regular files only)
    until the folder is within ``limit_bytes`` (default :func:`export_limit_bytes`); never a file of
    ``keep`` (the export just written). Returns the removed files. A visitor choosing ever new file
    names thus cannot fill the disk."""
    limit = export_limit_bytes() if limit_bytes is None else float(limit_bytes)
    kept = {Path(k).resolve() for k in keep}
    files = []
    for p in Path(export_dir).iterdir():
        try:
            st = p.lstat()
        except OSError:
            continue
        if p.is_file() and not p.is_symlink():
            files.append((st.st_mtime, st.st_size, p))
    total = sum(size for _, size, _ in files)
    removed = []
    for _, size, p in sorted(files, key=lambda f: f[0]):
        if total <= limit:
            break
        if p.resolve() in kept:
            continue
        try:
            p.unlink()
        except OSError:
            continue
        total -= size
        removed.append(p)
    return removed


def save(export_dir: Path, filename: str, content: bytes, within_limit: bool = True) -> Path:
    """Write ``content`` to export_dir/filename (filename sanitized again; never outside export_dir);
    then, with ``within_limit``, keep the folder within its limit (:func:`prune`)."""
    export_dir.mkdir(parents=True, exist_ok=True)
    stem, dot, ext = filename.rpartition(".")
    name = f"{sanitize(stem)}.{sanitize(ext, 'bin')}" if dot else sanitize(filename)
    path = export_dir / name
    # written whole, then renamed into place: two sessions exporting the same name at once leave one
    # complete file (each browser gets its own bytes as a download anyway)
    fd, tmp = tempfile.mkstemp(dir=export_dir, prefix=f".{name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(content)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    if within_limit:
        prune(export_dir, keep=(path,))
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
    """The Fig. 6-8 analogs of ``run`` (core.report.figures.run_figure) as PNG or PDF bytes."""
    import matplotlib

    matplotlib.use("Agg")
    from core.report.figures import run_figure

    buf = io.BytesIO()
    run_figure(run, single_run, title).savefig(buf, format=fmt, dpi=110)
    return buf.getvalue()


def file_stem(export_name: str, mission_name: str) -> str:
    """The stem of every export file: the Export tab's file name when one is given, else the mission's
    name (``paper-ramp`` -> ``paper-ramp-3d.png``, ``paper-ramp-fig6.pdf``, ``paper-ramp-run.npz``)."""
    return sanitize(export_name.strip() or mission_name, "mission")


def view_legend_handles(roles: tuple[str, ...]):
    """Legend entries of the 3-D view's roles (core.style): lines dashed as the view draws them (core.style.DASH:
    the single-rate run and the baseline), GPS fixes as dots."""
    from matplotlib.lines import Line2D

    from core import style

    out = []
    for role in roles:
        c = style.hex_color(role)
        if role == "gps":
            out.append(Line2D([], [], ls="none", marker="o", ms=5, color=c, label=style.LABELS[role]))
        else:
            out.append(Line2D([], [], color=c, lw=2.5, ls=style.mpl_linestyle(role), label=style.LABELS[role]))
    return out


def titled_view(image: np.ndarray, title: str, roles: tuple[str, ...], note: str = "") -> np.ndarray:
    """The rendered 3-D view ``image`` (H, W, 3|4 uint8) with ``title`` along its top and the legend of
    ``roles`` at its bottom left, headed by ``note`` when there is one (the view's scale: "deviation from
    the reference x20", app.view.scene.SceneView.deviation_text), as an (H, W, 3) uint8 image of the same size."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    img = np.asarray(image, dtype=np.uint8)
    if img.shape[-1] == 4:  # viser renders the sky transparent: composite over white, as the page shows it
        # in integers (2 bytes a channel, not 8): round(x / 255) == (x + 127) // 255 for integer x
        a = img[..., 3:4].astype(np.uint16)
        img = (img[..., :3] * a + 255 * (255 - a) + 127) // 255
    img = np.ascontiguousarray(img[..., :3].astype(np.uint8))
    h, w = img.shape[:2]
    dpi = 100.0
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.imshow(img, interpolation="none")
    ax.set_axis_off()
    size = float(np.clip(h / 40.0, 7.0, 18.0))
    fig.text(0.5, 1.0 - 0.6 * size / h * dpi / 72 * 1.4, plain_title(title), ha="center", va="center", fontsize=size,
             bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 3})
    ax.legend(handles=view_legend_handles(roles), loc="lower left", fontsize=size * 0.8, framealpha=0.9,
              title=plain_title(note) if note else None, title_fontsize=size * 0.8)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def view_png(image: np.ndarray, title: str, roles: tuple[str, ...], note: str = "") -> bytes:
    """The 3-D view export: :func:`titled_view` as PNG bytes (run in an export process)."""
    return png_bytes(titled_view(image, title, roles, note))


def run_files(stem: str, settings, run, single_run) -> list[tuple[str, bytes]]:
    """The run export's files (app.model.session_file.save_run) as (name, bytes), written in a temporary
    folder of the export process and read back."""
    from app.model import session_file

    with tempfile.TemporaryDirectory(prefix="mrtrack-run-") as tmp:
        return [(p.name, p.read_bytes()) for p in session_file.save_run(Path(tmp), stem, settings, run, single_run)]


def design_bytes(config: object, suffix: str = ".mat") -> bytes:
    """The design file (core.multirate.design_objects.write_design: MATLAB ``.mat`` or numpy ``.npz``) of the
    family of ``config``, any vehicle's (core.fleet.registry), designed or loaded from the design cache in the
    export process, written in a temporary folder and read back."""
    from core.fleet.registry import vehicle_of
    from core.multirate.design_objects import write_design

    v = vehicle_of(config)
    with tempfile.TemporaryDirectory(prefix="mrtrack-design-") as tmp:
        return write_design(v.family(config, None), Path(tmp) / f"design{suffix}", v.linearize).read_bytes()


def gif_bytes(frames: list[np.ndarray], fps: float = 10.0) -> bytes:
    """An animated GIF of ``frames`` ((H, W, 3) uint8 each) at ``fps``, looping (Pillow, matplotlib's own
    image dependency). One palette of 255 colours for every frame (the fast octree of the first, middle
    and last frames side by side: the colours of the whole animation), no dithering: a tenth of the time
    of a palette per frame, and a smaller file."""
    from PIL import Image

    images = [Image.fromarray(np.ascontiguousarray(f[..., :3])) for f in frames]
    picks = sorted({0, len(images) // 2, len(images) - 1})
    sample = Image.fromarray(np.hstack([np.ascontiguousarray(frames[i][..., :3]) for i in picks]))
    palette = sample.quantize(colors=255, method=Image.Quantize.FASTOCTREE)
    indexed = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    buf = io.BytesIO()
    indexed[0].save(buf, format="GIF", save_all=True, append_images=indexed[1:], duration=int(round(1000 / fps)),
                    loop=0, optimize=False)
    return buf.getvalue()
