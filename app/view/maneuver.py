"""The maneuver GIF, drawn in the export process with matplotlib (no browser render).

What it shows: the 3-D view's own data (app.view.scene.maneuver_spec: the paths as drawn, with the
deviation from the reference exaggerated as the view does, the helicopter's drawn positions and attitudes
at the frames' times, the mesh, the ground grid), seen by a camera that follows the helicopter: it looks
at the helicopter from the view's side (app.view.view_geometry.VIEW_DIR) at a distance that frames a ball of
:data:`FOLLOW_RADIUS_M` around it. The reference is drawn whole, the flown paths and the GPS fixes up to
the frame's time, the helicopter mesh at :data:`HELI_SCALE` times its size (flat shaded, painter's order).
Each frame is titled with the run, its time and the drawn scales; the legend names the runs in
core.style's colours and labels.

Why here: the browser's renders cost a WebGL frame and a round trip each (some 1.5 s a frame in a
software-rendered headless chromium: 60 s for 40 frames); drawn here, 40 frames of 640 x 360 take a
second or two, whatever the browser, off the server's threads (app.runtime.export_runner).

The projection is the pinhole model of three.js' PerspectiveCamera (app.view.view_geometry.project); segments
that cross the camera's near plane (the ground grid) are cut at it, path points behind it are left out.
"""

from __future__ import annotations

import math

import numpy as np

from app.view.view_geometry import VIEW_DIR

#: the helicopter is drawn this many times its size in the GIF (rotor radius 0.775 m -> 3.9 m)
HELI_SCALE = 5.0
#: the GIF's camera frames a ball of this radius around the helicopter [m]
FOLLOW_RADIUS_M = 15.0
FOV = math.radians(50.0)  # vertical field of view, as the browser's camera
NEAR_M = 0.3
ROTOR_DISC_RGB = (90, 90, 90)  # the rotor discs' colour in app/view/make_mesh.py


class Camera:
    """A perspective camera at ``position`` looking at ``look_at`` (z up), image ``aspect`` = w / h."""

    def __init__(self, position, look_at, fov: float, aspect: float) -> None:
        self.pos = np.asarray(position, dtype=float)
        fwd = np.asarray(look_at, dtype=float) - self.pos
        self.fwd = fwd / np.linalg.norm(fwd)
        right = np.cross(self.fwd, [0.0, 0.0, 1.0])
        self.right = right / np.linalg.norm(right)
        self.up = np.cross(self.right, self.fwd)
        self.sx, self.sy = 1.0 / (math.tan(fov / 2) * aspect), 1.0 / math.tan(fov / 2)

    def depth(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points, dtype=float) - self.pos) @ self.fwd

    def project(self, points: np.ndarray) -> np.ndarray:
        """Normalized image coordinates (..., 2), x right and y up in [-1, 1] on the image; NaN for a point
        nearer than NEAR_M or behind the camera."""
        rel = np.asarray(points, dtype=float) - self.pos
        z = rel @ self.fwd
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.sx * (rel @ self.right) / z, self.sy * (rel @ self.up) / z], axis=-1)
        uv[~(z > NEAR_M)] = np.nan
        return uv

    def segments(self, segs: np.ndarray) -> np.ndarray:
        """Segments (S, 2, 3) in the image (S', 2, 2), each cut at the near plane (wholly behind: left out)."""
        segs = np.asarray(segs, dtype=float).reshape(-1, 2, 3)
        z = self.depth(segs)
        keep = (z > NEAR_M).any(axis=1)
        segs, z = segs[keep].copy(), z[keep]
        for a, b in ((0, 1), (1, 0)):  # an end behind the plane moves along the segment to it
            cut = z[:, a] <= NEAR_M
            f = (NEAR_M + 1e-6 - z[cut, a]) / (z[cut, b] - z[cut, a])
            segs[cut, a] = segs[cut, a] + f[:, None] * (segs[cut, b] - segs[cut, a])
        return self.project(segs)


def _faces_artist():
    """A matplotlib artist drawing flat-shaded triangles in the given order, in one call to the renderer
    (Agg's Gouraud triangles with one colour per face): a tenth of the cost of a PolyCollection's path
    per triangle. ``tris`` (T, 3, 2) in data coordinates, ``colors`` (T, 4) RGBA in [0, 1]."""
    from matplotlib.artist import Artist

    class Faces(Artist):
        def __init__(self) -> None:
            super().__init__()
            self.tris, self.colors = np.zeros((0, 3, 2)), np.zeros((0, 4))

        def draw(self, renderer) -> None:
            if not self.get_visible() or not len(self.tris):
                return
            assert self.axes is not None  # drawn as an artist of its axes (ax.add_artist)
            gc = renderer.new_gc()
            renderer.draw_gouraud_triangles(gc, self.tris, np.repeat(self.colors[:, None], 3, axis=1),
                                            self.axes.transData.frozen())
            gc.restore()
            self.stale = False

    return Faces()


def follow_camera(target, aspect: float, radius: float = FOLLOW_RADIUS_M, fov: float = FOV) -> Camera:
    """The camera that looks at ``target`` from VIEW_DIR, as far as frames a ball of ``radius`` there."""
    half = min(fov / 2, math.atan(math.tan(fov / 2) * aspect))
    t = np.asarray(target, dtype=float)
    return Camera(t + VIEW_DIR * (radius / math.sin(half)), t, fov, aspect)


def grid_segments(center, size: float, section: float) -> tuple[np.ndarray, np.ndarray]:
    """The ground grid's lines as segments (S, 2, 3): (cell lines, section lines), as viser draws it
    (cells of section / 5) on z = center[2]."""
    c = np.asarray(center, dtype=float)
    half = size / 2
    out = []
    for step in (section / 5, section):
        n = int(round(size / step))
        offs = -half + step * np.arange(n + 1)
        a = np.stack([np.column_stack([c[0] + offs, np.full(n + 1, c[1] - half)]),
                      np.column_stack([c[0] + offs, np.full(n + 1, c[1] + half)])], axis=1)
        b = np.stack([np.column_stack([np.full(n + 1, c[0] - half), c[1] + offs]),
                      np.column_stack([np.full(n + 1, c[0] + half), c[1] + offs])], axis=1)
        segs = np.concatenate([a, b])
        out.append(np.concatenate([segs, np.full(segs.shape[:2] + (1,), c[2])], axis=-1))
    return out[0], out[1]


def trail(points: np.ndarray, times: np.ndarray | None, t: float, interpolate: bool = True) -> np.ndarray:
    """The points of a path flown up to ``t`` (every point when ``times`` is None), ending at its
    position at ``t`` (linear between samples) with ``interpolate``."""
    if times is None:
        return points
    k = int(np.searchsorted(times, t, side="right"))
    head = points[:k]
    if interpolate and 0 < k < len(times) and times[k] > times[k - 1]:
        f = (t - times[k - 1]) / (times[k] - times[k - 1])
        head = np.vstack([head, points[k - 1] + f * (points[k] - points[k - 1])])
    return head


def _nan_joined(paths: list[np.ndarray]) -> np.ndarray:
    """Polylines (N_i, 2) as one with NaN rows between them (one matplotlib line)."""
    if not paths:
        return np.zeros((0, 2))
    gap = np.full((1, 2), np.nan)
    return np.concatenate([x for p in paths for x in (p, gap)])[:-1]


def frame_title(title: str, k: float) -> str:
    """A frame's title: the run's ``title``, then the drawn scales (the helicopter's, and the deviation's
    when it is exaggerated by ``k``); the frame's time is written beside it (:func:`time_text`)."""
    from app.view.view_geometry import deviation_text

    note = deviation_text(k)
    return f"{title}\nhelicopter drawn x{HELI_SCALE:g}" + (f", {note}" if note else "")


def time_text(t: float) -> str:
    return f"t = {float(t):.1f} s"


def _overlay(size_px: tuple[int, int], title: str, roles: tuple[str, ...], note: str,
             fontsize: float) -> list[tuple[slice, slice, np.ndarray]]:
    """What every frame shows alike, drawn once on a transparent figure of the frames' size: the title
    along the top (as app.view.files.titled_view) and the legend of ``roles`` headed by ``note`` at the bottom
    left. Returned as the (rows, cols, RGBA float patch) of each part, to lay over each frame."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from app.view.files import view_legend_handles

    w, h = size_px
    dpi = 100.0
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    fig.patch.set_alpha(0.0)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.patch.set_alpha(0.0)
    heading = fig.text(0.5, 1.0 - 3.0 / h, title, ha="center", va="top", fontsize=fontsize, linespacing=1.25,
                       bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 3})
    parts = [heading,
             ax.legend(handles=view_legend_handles(roles), loc="lower left", fontsize=fontsize * 0.8, framealpha=0.9,
                       title=note or None, title_fontsize=fontsize * 0.8)]
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba(), dtype=np.float32) / 255.0
    out = []
    renderer = canvas.get_renderer()
    for part in parts:
        bb = part.get_window_extent(renderer)
        if part is heading:
            box = heading.get_bbox_patch()
            assert box is not None  # drawn with a bbox
            bb = box.get_window_extent(renderer)
        r0, r1 = max(0, int(h - bb.y1) - 2), min(h, int(math.ceil(h - bb.y0)) + 2)
        c0, c1 = max(0, int(bb.x0) - 2), min(w, int(math.ceil(bb.x1)) + 2)
        out.append((slice(r0, r1), slice(c0, c1), rgba[r0:r1, c0:c1].copy()))
    return out


def render_frames(spec: dict, title: str) -> list[np.ndarray]:
    """The frames (H, W, 3) uint8 of ``spec`` (module docstring; app.view.scene.maneuver_spec), each
    titled with ``title`` and the drawn scales (:func:`frame_title`) and its time."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from app.view.view_geometry import deviation_text
    from core import style
    from core.text import plain_title

    w, h = (int(v) for v in spec["size"])
    aspect = w / h
    dpi = 100.0
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_axis_off()
    cells, sections = grid_segments(*spec["grid"])
    grid_lines = [LineCollection([], colors="#e4e4e4", linewidths=0.6, zorder=1),
                  LineCollection([], colors="#c4c4c4", linewidths=0.9, zorder=1)]
    for g in grid_lines:
        ax.add_collection(g)
    widths = {"reference": 1.6, "montecarlo": 0.7, "baseline": 1.8, "single": 1.8, "multirate": 2.4}
    lines = []
    for z, p in enumerate(spec["paths"]):
        c = style.hex_color(p["role"])
        if p["role"] == "gps":
            line = Line2D([], [], ls="none", marker="o", ms=2.6, mew=0, color=c, zorder=3 + z)
        else:
            line = Line2D([], [], color=c, lw=widths.get(p["role"], 1.8), ls="--" if p["role"] == "baseline" else "-",
                          solid_capstyle="round", zorder=3 + z)
        ax.add_line(line)
        lines.append(line)
    body = _faces_artist()
    body.set_zorder(50)
    ax.add_artist(body)
    discs = PolyCollection([], zorder=51, linewidths=0.0)  # translucent: over the body (seen from above)
    ax.add_collection(discs)
    size = float(np.clip(h / 40.0, 7.0, 18.0))
    clock = fig.text(6.0 / w, 1.0 - 6.0 / h, "", ha="left", va="top", fontsize=size, family="monospace",
                     bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 3})
    roles = tuple(dict.fromkeys(p["role"] for p in spec["paths"]))
    overlay = _overlay((w, h), frame_title(plain_title(title), spec["k"]), roles, deviation_text(spec["k"]), size)

    tris, colors = spec["mesh"]
    tris = np.asarray(tris, dtype=float) * HELI_SCALE
    base = np.asarray(colors, dtype=float) / 255.0
    # the rotor discs (app/view/make_mesh.py's (90, 90, 90) faces) translucent, as a turning rotor is seen
    alpha = np.where(np.all(np.asarray(colors) == ROTOR_DISC_RGB, axis=1), 0.35, 1.0)
    frames = []
    for t, pos, R in zip(spec["t"], spec["heli"], spec["R"]):
        cam = follow_camera(pos, aspect)
        grid_lines[0].set_segments(cam.segments(cells))  # type: ignore[arg-type]  # stub wants a Sequence; takes an array
        grid_lines[1].set_segments(cam.segments(sections))  # type: ignore[arg-type]  # stub wants a Sequence; takes an array
        for line, p in zip(lines, spec["paths"]):
            if p["role"] == "montecarlo":
                uv = _nan_joined([cam.project(q) for q in p["points"]])
            else:
                uv = cam.project(trail(p["points"], p["t"], float(t), interpolate=p["role"] != "gps"))
            line.set_data(uv[:, 0], uv[:, 1])
        v = pos + tris @ np.asarray(R).T  # (T, 3, 3) in the view frame
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        centre = v.mean(axis=1)
        front = np.einsum("ij,ij->i", n, centre - cam.pos) < 0  # outward normals: the faces seen
        uv = cam.project(v)
        ok = front & np.all(np.isfinite(uv), axis=(1, 2))
        n = n[ok] / np.maximum(np.linalg.norm(n[ok], axis=1, keepdims=True), 1e-12)
        light = -cam.fwd + 0.6 * cam.up
        shade = 0.5 + 0.5 * np.abs(n @ (light / np.linalg.norm(light)))
        order = np.argsort(-cam.depth(centre[ok]))  # far first (painter's order)
        face = np.column_stack([np.clip(base[ok] * shade[:, None], 0, 1), alpha[ok]])[order]
        solid = face[:, 3] == 1.0
        body.tris, body.colors = uv[ok][order][solid], face[solid]
        discs.set_verts(uv[ok][order][~solid])
        discs.set_facecolor(face[~solid])
        clock.set_text(time_text(t))
        canvas.draw()
        img = np.asarray(canvas.buffer_rgba())[..., :3].copy()
        for rows, cols, patch in overlay:  # the title and the legend laid over
            a = patch[..., 3:4]
            img[rows, cols] = (img[rows, cols] * (1 - a) + 255.0 * patch[..., :3] * a + 0.5).astype(np.uint8)
        frames.append(img)
    return frames


def maneuver_gif(spec: dict, title: str, fps: float) -> bytes:
    """The maneuver export's bytes: :func:`render_frames` as a looping GIF at ``fps`` (app.view.files.gif_bytes)."""
    from app.view.files import gif_bytes

    return gif_bytes(render_frames(spec, title), fps)
