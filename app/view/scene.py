"""The 3-D view: paths, GPS fixes and the helicopter, drawn from a SimResult.

Frames: core works in NED (x north, y east, z down). viser's world is z-up;
the view shows a NED point (x, y, z) at (x, -y, -z), i.e. x north, y west,
z up. That map is the rotation T by pi about x, so a body attitude R (NED)
is shown as T R T and the mesh is modelled in the body frame turned the same
way (x forward, y left, z up; app/view/make_mesh.py).

Scale: paths are lines of a fixed pixel width; the GPS fixes are drawn as
segments 1 mm long and :data:`GPS_PX` pixels wide, which three.js' fat lines
render as round dots of that many pixels at any distance (a point cloud's
size is in metres: invisible at mission scale, blobs close up). The grid, its
N / E / Up labels and the camera are sized to each mission (:func:`fit_camera`).
Colours: core.style, the one scheme of the plots and the exported figures.

Deviation: the tracking errors (some 0.2 m) cannot be seen next to a 60 m mission, so by default every
flown path (multi-rate, single-rate, the pinned baseline, the Monte Carlo flights), the GPS fixes and the
helicopter are drawn at the reference position at the same time plus DEVIATION_GAIN (x20) times their
deviation from it (app.view.view_geometry.exaggerated, in the inertial frame); the reference is drawn as it
is. The view says so under its legend (:func:`note_html`); the Playback folder's checkbox
(:data:`EXAGGERATE_LABEL`) returns to true scale (:meth:`SceneView.set_exaggeration`). The camera and
grid fits, and the exports, use what is drawn.
"""

from __future__ import annotations

import functools
import math
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import viser
import viser.transforms as vtf

from app.view.view_geometry import (  # noqa: F401 (app.scene's names)
    DEVIATION_GAIN,
    VIEW_DIR,
    deviation_text,
    exaggerated,
    exaggerated_at,
    mission_path,
    project,
    reference_at,
    to_view,
)
from core import style

if TYPE_CHECKING:
    from core.flight.simulate import SimResult


def static_asset(name: str) -> Path:
    """A web asset: installed as package data in app/static, or in a source checkout the top-level
    static/ (the design card's layout; pyproject.toml maps one onto the other)."""
    installed = Path(__file__).resolve().parents[1] / "static" / name
    return installed if installed.is_file() else Path(__file__).resolve().parents[2] / "static" / name


MESH = static_asset("helicopter.glb")
_T = vtf.SO3.from_x_radians(np.pi)

#: scene handle key -> core.style role
ROLES = {"reference": "reference", "flown": "multirate", "single": "single", "baseline": "baseline", "gps": "gps"}
COLORS = {key: style.RGB[role] for key, role in ROLES.items()}
GPS_PX = 4.0  # the fixes' dot diameter [px]: seen at mission scale, not hiding the flown line at 0.4 s
HELI_PAD = 3.0  # the helicopter mesh drawn at 3x: rotor tips some 2.5 m from its centre
PANEL_PX = 420  # the GUI panel covers about this much of the right of the browser window
#: scene handle key -> its node in the scene tree
PATH_NODES = {"reference": "/paths/reference", "flown": "/paths/flown", "gps": "/paths/gps",
              "single": "/paths/single_rate", "baseline": "/paths/baseline", "montecarlo": "/paths/montecarlo"}


def nice_step(x: float) -> float:
    """The smallest of 1, 2, 5 x 10^k not below ``x`` (> 0): grid spacings a reader can count."""
    k = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10**k >= x * (1 - 1e-12):
            return m * 10**k
    return 10.0 ** (k + 1)


def fit_camera(points: np.ndarray, fov: float, aspect: float, panel_fraction: float = 0.0,
               margin: float = 1.15) -> tuple[np.ndarray, np.ndarray]:
    """(position, look_at) of a perspective camera (vertical field of view ``fov`` [rad], width/height
    ``aspect``) along VIEW_DIR, as close as it can be while every point of ``points`` (N, 3) is seen within
    the part of the image left of a panel covering ``panel_fraction`` p of its width, less a 1/``margin``
    border (x within (1 - p)/margin of the free part's centre, y within 1/margin).

    The camera is at look + d VIEW_DIR, looking along f = -VIEW_DIR; the look-at point is c + p tan(h) d r
    (c the points' bounding-box centre, r the camera's right, tan(h) = tan(fov/2) aspect), so that c is seen
    at the centre of the free part (normalized x = -p). The orientation does not depend on d, so each point
    q, at depth z = (q - c).f + d, is seen at x + p = [(q - c).r + p tan(h) (q - c).f] / (z tan(h)) and
    y = (q - c).u / (z tan(fov/2)) (u the camera's up): both bounds are linear in d, and the closest d is
    the largest of the points' own, in closed form. It is at least 0.05 times the distance at which the
    points' bounding sphere (radius r, at least 2 m) fills the narrower half-angle a, margin r / sin(a): a
    single point or a tiny cloud is not seen from a few centimetres."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    c = (lo + hi) / 2
    r = max(float(np.max(np.linalg.norm(p - c, axis=1))), 2.0)
    pf = float(np.clip(panel_fraction, 0.0, 0.6))
    tan_v = math.tan(fov / 2)
    tan_h = tan_v * aspect
    half = min(math.atan(tan_v), math.atan(tan_h * (1 - pf)))
    fwd = -VIEW_DIR
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    rel = p - c
    depth = rel @ fwd
    need_x = np.abs(rel @ right + pf * tan_h * depth) * margin / (tan_h * (1.0 - pf))
    need_y = np.abs(rel @ up) * margin / tan_v
    d = max(float(np.max(np.maximum(need_x, need_y) - depth)), 0.05 * margin * r / math.sin(half))
    look = c + right * (pf * tan_h * d)
    return look + VIEW_DIR * d, look


POSITION = slice(6, 9)  # truth state: p (NED) at indices 6-8, Euler angles at 9-11 (core.rotorcraft.model)
EULER = slice(9, 12)


def _mesh_bytes(name: str = "helicopter") -> bytes:
    """The shipped mesh ``name`` (a vehicle's, core.fleet.registry.Vehicle.mesh); built in memory
    (app/view/make_mesh.py) if the package was installed without it."""
    path = static_asset(f"{name}.glb")
    if path.is_file():
        return path.read_bytes()
    from app.view.make_mesh import glb_of

    return glb_of(name)


def frame_client(client, pts: np.ndarray) -> None:
    """Point ``client``'s camera at ``pts`` (view frame) with its own field of view, aspect and width."""
    cam = client.camera
    width = float(getattr(cam, "image_width", 0) or 0)
    aspect = float(cam.aspect) if cam.aspect and math.isfinite(cam.aspect) else 1.45
    panel = PANEL_PX / width if width > 2 * PANEL_PX else 0.35
    pos, look = fit_camera(pts, float(cam.fov), aspect, panel)
    with client.atomic():  # position first: viser's position setter carries look_at along
        cam.up_direction = (0.0, 0.0, 1.0)
        cam.position = tuple(pos)
        cam.look_at = tuple(look)


def attitude_wxyz(euler: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles [phi, theta, psi] (NED) -> the view's quaternion T R T."""
    R = vtf.SO3.from_rpy_radians(float(euler[0]), float(euler[1]), float(euler[2]))
    return (_T @ R @ _T).wxyz


def _dots(points: np.ndarray) -> np.ndarray:
    """Points as segments 1 mm long (N, 2, 3): screen-width fat lines draw them as round dots."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    return np.stack([p, p + np.float32(1e-3) * np.array([1.0, 0.0, 0.0], dtype=np.float32)], axis=1)


def _segments(points: np.ndarray, max_points: int = 1500) -> np.ndarray:
    """A polyline as viser line segments (N-1, 2, 3), thinned to at most ``max_points`` vertices."""
    step = max(1, int(np.ceil(len(points) / max_points)))
    p = points[::step]
    if len(points) and not np.array_equal(p[-1], points[-1]):
        p = np.vstack([p, points[-1:]])
    if len(p) < 2:
        p = np.vstack([p, p])
    return np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)


DASH_UNIT_M = 0.2  # core.style.DASH's unit along a 3-D path [m], at least two thinned segments long


def dashed(segs: np.ndarray, role: str) -> np.ndarray:
    """The segments of ``segs`` (N, 2, 3) that draw ``role``'s dash (core.style.DASH: on, off lengths in
    units of DASH_UNIT_M, or of two segment lengths where the path is thinned coarser): those whose
    middle lies in an "on" stretch of the arc length. A solid role, or a path of a few segments, whole."""
    dash = style.DASH.get(role)
    if dash is None or len(segs) <= 4:
        return segs
    lengths = np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1)
    unit = max(DASH_UNIT_M, 2.0 * float(np.mean(lengths)))
    mid = np.cumsum(lengths) - 0.5 * lengths
    on, off = dash
    return segs[(mid % ((on + off) * unit)) < on * unit]


#: the Playback folder's checkbox that turns the exaggeration on and off
EXAGGERATE_LABEL = f"exaggerate deviation x{DEVIATION_GAIN:g}"
EXAGGERATE_HINT = ("draw every flown path, the GPS fixes and the helicopter at the reference position plus "
                   f"{DEVIATION_GAIN:g} times their deviation from it; off: true scale")


def note_html(k: float) -> str:
    """The view's scale note, fixed under the legend (app.session.status_panel.legend_html, whose bottom is
    LEGEND_BOTTOM_PX above the window's) and above viser's axes gizmo, in the legend's style; empty at
    true scale."""
    text = deviation_text(k)
    if not text:
        return ""
    return ("<div id='scale3d' style='position:fixed;left:12px;bottom:88px;z-index:5;padding:4px 10px;"
            "background:rgba(255,255,255,0.88);border-radius:6px;font-size:12px;line-height:18px;color:#222;"
            f"white-space:nowrap'><b>{text}</b> <span style='color:#666'>(Playback: true scale)</span></div>")


def glb_triangles(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """The triangles (T, 3, 3) float32 and their colours (T, 3) uint8 of a binary glTF holding one mesh
    of indexed triangles with positions and optional RGBA vertex colours (app/view/make_mesh.py's file):
    what the GIF export draws. A face's colour is its first vertex's."""
    import json
    import struct

    if data[:4] != b"glTF":
        raise ValueError("not a binary glTF file")
    n_json = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n_json])
    bin_at = 20 + n_json
    n_bin = struct.unpack_from("<I", data, bin_at)[0]
    blob = memoryview(data)[bin_at + 8: bin_at + 8 + n_bin]
    kinds = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
    widths = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}

    def accessor(i: int) -> np.ndarray:
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        dtype, width = np.dtype(kinds[a["componentType"]]), widths[a["type"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        return np.frombuffer(blob, dtype, a["count"] * width, start).reshape(a["count"], width)

    prim = doc["meshes"][0]["primitives"][0]
    pos = accessor(prim["attributes"]["POSITION"]).astype(np.float32)
    idx = accessor(prim["indices"]).reshape(-1, 3)
    if "COLOR_0" in prim["attributes"]:
        col = accessor(prim["attributes"]["COLOR_0"])[:, :3]
        if col.dtype == np.uint16:  # normalized integers: 65535 is 1
            col = col / 257.0
        elif col.dtype == np.float32:
            col = np.clip(col * 255.0, 0, 255)
    else:
        col = np.full((len(pos), 3), style.RGB["multirate"])
    return pos[idx], np.asarray(col, dtype=np.uint8)[idx[:, 0]]


@functools.lru_cache(maxsize=4)
def mesh_triangles(name: str = "helicopter") -> tuple[np.ndarray, np.ndarray]:
    """Mesh ``name``'s triangles and colours (:func:`glb_triangles`), read once."""
    return glb_triangles(_mesh_bytes(name))


def rotation(euler: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles [phi, theta, psi] (NED) -> the view's rotation matrix T R T (3, 3)."""
    R = vtf.SO3.from_rpy_radians(float(euler[0]), float(euler[1]), float(euler[2]))
    return (_T @ R @ _T).as_matrix()


def _thin_index(n: int, max_points: int = 1500) -> np.ndarray:
    """Every k-th of ``n`` indices, at most ``max_points`` of them and the last one kept."""
    idx = np.arange(0, n, max(1, int(np.ceil(n / max_points))))
    return idx if not n or idx[-1] == n - 1 else np.append(idx, n - 1)


class SceneView:
    """Owns the scene nodes; :meth:`show_run` replaces the paths, :meth:`set_time` moves the helicopter.

    Every path, GPS fix and the helicopter are drawn with their deviation from the reference scaled by
    ``k`` (app.view.view_geometry.exaggerated, DEVIATION_GAIN by default; 1: true scale), against the reference
    of their own run at the same ticks; :meth:`set_exaggeration` redraws all at another ``k``. ``view``
    holds what is drawn (view frame), ``times`` the times of its points: the camera and grid fits and
    the GIF export use those."""

    EXAGGERATE_LABEL, EXAGGERATE_HINT = EXAGGERATE_LABEL, EXAGGERATE_HINT  # the session's checkbox

    def __init__(self, owner: viser.ClientHandle | viser.ViserServer, k: float = DEVIATION_GAIN) -> None:
        """``owner``: whose scene this draws in (a browser's ClientHandle: that browser alone)."""
        self.owner = owner
        self.k = float(k)
        self.run: SimResult | None = None
        self.single_run: SimResult | None = None
        self.t_now = 0.0
        self.view: dict = {}
        self.times: dict = {}
        self._baseline: tuple[SimResult, bool] | None = None  # (run, visible) of show_baseline
        self._flights: tuple[np.ndarray, np.ndarray | None] | None = None  # (paths, times) of show_flights
        self.flights_view: np.ndarray | None = None  # the flights as drawn (S, M, 3), NaN where not drawn
        self._lock = threading.RLock()  # a redraw at a new k and a publish never interleave
        owner.scene.set_up_direction("+z")
        self.grid = owner.scene.add_grid("/grid", width=120.0, height=120.0, cell_size=2.0, section_size=10.0,
                                          plane="xy", position=(0.0, 0.0, 0.0), fade_distance=2000.0)
        self.axes: dict = {}
        self._axes_pts = np.zeros((1, 3))
        # drawn at 3x its size (rotor radius 0.775 m) to be seen next to a 60 m path
        self.mesh = "helicopter"
        self.heli = owner.scene.add_glb("/helicopter", _mesh_bytes(), scale=HELI_PAD)
        self.handles: dict = {}

    def set_vehicle(self, mesh: str) -> None:
        """Draw the vehicle as mesh ``mesh`` (core.fleet.registry.Vehicle.mesh), at HELI_PAD times its own
        size, where the one drawn before was; nothing when it is drawn already."""
        with self._lock:
            if mesh != self.mesh:
                old, self.mesh = self.heli, mesh
                self.heli = self.owner.scene.add_glb("/vehicle/" + mesh, _mesh_bytes(mesh), scale=HELI_PAD,
                                                     position=tuple(old.position), wxyz=tuple(old.wxyz))
                old.remove()

    # -- what is drawn: each run against its own reference, at the same ticks -------------------
    def drawn_path(self, run: SimResult) -> np.ndarray:
        """``run``'s flown positions as drawn (view frame): exaggerated by k against its p_ref."""
        return to_view(exaggerated(run.p_ref, np.asarray(run.x)[:, POSITION], self.k))

    def drawn_gps(self, run: SimResult) -> np.ndarray:
        """``run``'s GPS fixes as drawn (view frame): against its reference at the fixes' times."""
        return to_view(exaggerated_at(run.t, run.p_ref, run.gps_t, run.gps_p, self.k))

    def drawn_position(self, t: float) -> np.ndarray:
        """The helicopter's drawn position (view frame) at the tick :meth:`set_time` shows for ``t``."""
        run = self.run
        assert run is not None  # called with a run on screen (set_time, maneuver_spec check)
        i = int(np.clip(np.searchsorted(run.t, t), 0, len(run.t) - 1))
        return to_view(exaggerated(run.p_ref[i], np.asarray(run.x)[i, POSITION], self.k))

    def show_run(self, run: SimResult, single_run: SimResult | None = None) -> None:
        """Draw ``run`` (a core.flight.simulate.SimResult); call inside ``owner.atomic()``."""
        with self._lock:
            self.run, self.single_run = run, single_run
            self._draw_runs()
            self.set_time(0.0)

    def show_mission(self, mission, client=None) -> None:
        """Before its first flight (:meth:`show_run` replaces it): ``mission``'s reference path drawn
        (app.view.view_geometry.mission_path), the grid under it, the helicopter at its start and, given a
        ``client``, its camera fitted to it (:meth:`fit_client`): the mission framed, not the helicopter."""
        with self._lock:
            if self.run is not None:
                return
            t, p = mission_path(mission)
            ref = to_view(p)
            self.view, self.times = {"reference": ref}, {"reference": t}
            self._lines("reference", _segments(ref), COLORS["reference"], 2.0)
            self.heli.position = tuple(ref[0])
            self.fit_grid(self.path_points())
        if client is not None:
            self.fit_client(client)

    def _draw_runs(self, keep_visibility: bool = False) -> None:
        run, single_run = self.run, self.single_run
        assert run is not None  # drawn after show_run, or by set_exaggeration with a run
        h = self.handles
        gps_shown = h["gps"].visible if keep_visibility and "gps" in h else True
        ref = to_view(run.p_ref)
        flown = self.drawn_path(run)
        gps = self.drawn_gps(run) if len(run.gps_p) else np.zeros((1, 3))
        self.view = {"reference": ref, "flown": flown, "gps": gps}
        self.times = {"reference": np.asarray(run.t), "flown": np.asarray(run.t),
                      "gps": np.asarray(run.gps_t) if len(run.gps_p) else np.zeros(1)}
        if self._baseline is not None and self._baseline[0] is not None:  # kept across runs (show_baseline)
            self.view["baseline"] = self.drawn_path(self._baseline[0])
            self.times["baseline"] = np.asarray(self._baseline[0].t)
        self._lines("reference", _segments(ref), COLORS["reference"], 2.0)
        self._lines("flown", _segments(flown), COLORS["flown"], 3.0)
        self._lines("gps", _dots(gps), COLORS["gps"], GPS_PX, visible=len(run.gps_p) > 0 and gps_shown)
        if single_run is not None:
            single = self.drawn_path(single_run)
            self.view["single"], self.times["single"] = single, np.asarray(single_run.t)
            self._lines("single", dashed(_segments(single), "single"), COLORS["single"], 2.0)
        elif "single" in h:
            h.pop("single").remove()
            self.view.pop("single", None)

    def _lines(self, key: str, segs: np.ndarray, color, thickness: float, visible: bool = True) -> None:
        """The path ``key`` (PATH_NODES) drawn as ``segs`` (N, 2, 3): its line moved to them when it is drawn
        already (one colour, so only the points change; cheaper for the server and the page than a new node),
        a new one otherwise."""
        h = self.handles.get(key)
        segs = np.asarray(segs, dtype=np.float32)
        if h is not None:
            h.points = segs
            h.visible = visible
            return
        self.handles[key] = self.owner.scene.add_line_segments(PATH_NODES[key], segs, color, thickness=thickness,
                                                               thickness_units="screen", visible=visible)

    def forget(self) -> None:
        """Drop every run, path and flight this view holds (its session ended): whoever still holds the
        view then holds no arrays of size."""
        with self._lock:
            self.run = self.single_run = self._baseline = self._flights = self.flights_view = None
            self.view, self.times = {}, {}

    def set_time(self, t: float) -> None:
        with self._lock:
            run = self.run
            if run is None or not len(run.t):
                return
            self.t_now = float(t)
            i = int(np.clip(np.searchsorted(run.t, t), 0, len(run.t) - 1))
            self.heli.position = tuple(self.drawn_position(t))
            self.heli.wxyz = tuple(attitude_wxyz(np.asarray(run.x)[i, EULER]))

    def set_exaggeration(self, k: float, note=None) -> None:
        """Draw every path, fix and the helicopter again with the deviation scaled by ``k`` (1: true
        scale), the grid fitted to what is drawn (the camera stays where the user put it); ``note``: the
        GUI html handle that shows :func:`note_html` (hidden at true scale)."""
        with self.owner.atomic(), self._lock:
            self.k = float(k)
            if note is not None:
                note.content = note_html(self.k)
                note.visible = self.k != 1.0
            if self.run is None:
                return
            self._draw_runs(keep_visibility=True)
            if self._baseline is not None:
                self.show_baseline(*self._baseline)
            if self._flights is not None:
                self.show_flights(*self._flights)
            self.set_time(self.t_now)
            self.fit_grid(self.path_points())

    def exaggerate(self, on: bool, note=None, follow=None) -> None:
        """The Playback checkbox: :meth:`set_exaggeration` at DEVIATION_GAIN (``on``) or 1; ``follow``: a
        client whose camera follows the helicopter (:meth:`follow`) afterwards."""
        self.set_exaggeration(DEVIATION_GAIN if on else 1.0, note)
        if follow is not None:
            self.follow(follow)

    def note_html(self) -> str:
        """:func:`note_html` of the scale drawn now."""
        return note_html(self.k)

    def deviation_text(self) -> str:
        """:func:`deviation_text` of the scale drawn now (the exports' legend)."""
        return deviation_text(self.k)

    def path_points(self) -> np.ndarray:
        """Every drawn path point (view frame), thinned to some 1500 per path, each path's end kept."""
        views = [v[np.all(np.isfinite(v), axis=1)] for v in self.view.values()]
        paths = [v[:: max(1, len(v) // 1500)] for v in views] + [v[-1:] for v in views]
        return np.vstack(paths)

    def points(self) -> np.ndarray:
        """Every drawn path point and the axes' tips (view frame), padded by the helicopter's drawn size,
        for framing."""
        p = np.vstack([self.path_points(), self._axes_pts])
        lo, hi = p.min(axis=0) - HELI_PAD, p.max(axis=0) + HELI_PAD
        return np.vstack([p, lo, hi])

    def fit_client(self, client, points: np.ndarray | None = None) -> None:
        """Point ``client``'s camera at the whole mission (:func:`frame_client`)."""
        frame_client(client, self.points() if points is None else points)

    def follow(self, client) -> None:
        """Keep ``client``'s view offset and move its look-at point to the helicopter."""
        cam = client.camera
        offset = np.asarray(cam.position) - np.asarray(cam.look_at)
        target = np.asarray(self.heli.position, dtype=float)
        with client.atomic():  # position first: viser's position setter carries look_at along
            cam.position = tuple(target + offset)
            cam.look_at = tuple(target)

    def fit_grid(self, points: np.ndarray) -> None:
        """A grid under the whole path, on the ground plane z = 0 (NED altitude 0), in 1-2-5 spacings,
        with N / E / Up axes and labels at its south-east corner."""
        lo, hi = points.min(axis=0), points.max(axis=0)
        c = (lo + hi) / 2
        extent = max(float(np.max(hi[:2] - lo[:2])), 10.0)
        section = nice_step(extent / 8)
        size = section * math.ceil(1.25 * extent / section)
        ground = min(0.0, float(lo[2]))
        g = self.grid
        g.width = g.height = size
        g.section_size, g.cell_size = section, section / 5
        g.fade_distance = 20.0 * size
        g.position = (float(c[0]), float(c[1]), ground)
        # the axes just outside the path's south-east corner, the one nearest the camera (VIEW_DIR)
        self._axes((float(lo[0]) - section / 2, float(lo[1]) - section / 2, ground), section)

    def _axes(self, corner: tuple[float, float, float], length: float) -> None:
        """N (x), E (-y in the view) and Up (z) arrows of ``length`` m from ``corner``, labelled; the nodes
        drawn once and moved after (nothing sent when they stay where they are)."""
        s = self.owner.scene
        o = np.asarray(corner, dtype=float)
        tips = {"N": o + [length, 0, 0], "E": o + [0, -length, 0], "Up": o + [0, 0, length]}
        self._axes_pts = np.vstack([o] + list(tips.values()))
        segs = np.stack([np.stack([o, t]) for t in tips.values()]).astype(np.float32)
        texts = {name: f"{name} ({length:g} m)" if name == "N" else name for name in tips}
        if not self.axes:
            self.axes["lines"] = s.add_line_segments("/axes/lines", segs, (60, 60, 60), thickness=2.0,
                                                     thickness_units="screen")
            for name, tip in tips.items():
                self.axes[name] = s.add_label(f"/axes/{name}", texts[name], position=tuple(tip), anchor="bottom-center")
            return
        self.axes["lines"].points = segs
        for name, tip in tips.items():
            label = self.axes[name]
            label.text = texts[name]
            label.position = tuple(tip)

    # -- the pinned baseline (app.session.compare) -------------------------------------------------
    def show_baseline(self, run: SimResult | None, visible: bool = True) -> None:
        """Draw ``run``'s flown path in the baseline's colour and dash (core.style, :func:`dashed`), or
        remove it (None); call inside ``owner.atomic()``. Drawn
        exaggerated as the current run (against the baseline's own reference)."""
        with self._lock:
            h = self.handles
            if run is None:
                self._baseline = None
                if "baseline" in h:
                    h.pop("baseline").remove()
                self.view.pop("baseline", None)
                self.times.pop("baseline", None)
                return
            self._baseline = (run, visible)
            path = self.drawn_path(run)
            self.view["baseline"], self.times["baseline"] = path, np.asarray(run.t)
            self._lines("baseline", dashed(_segments(path), "baseline"), style.RGB["baseline"], 2.5, visible)

    # -- the flights of a Monte Carlo (app.session.robustness) ---------------------------------------
    def flight_times(self, n_samples: int) -> np.ndarray | None:
        """The times of the Monte Carlo flights' samples when ``show_flights`` is given none: app.session.robustness
        keeps every STRIDE-th tick from t = 0 (core.studies.campaign.seed_envelope), and draws its flights only for
        the design and mission on screen, whose ticks the run on screen has; None without a run."""
        from app.model.state import STRIDE

        run = self.run
        if run is None or len(run.t) < 2:
            return None
        tick = float(run.t[1] - run.t[0]) / int(run.meta.get("thinned_every", 1))
        return float(run.t[0]) + np.arange(int(n_samples)) * STRIDE * tick

    def show_flights(self, paths: np.ndarray | None, t: np.ndarray | None = None) -> None:
        """Draw every flight of ``paths`` ((S, M, 3) NED, NaN after a flight ended) thin, in the
        montecarlo colour (core.style), under the other paths; None removes them. ``t`` (M,): the
        samples' times (default :meth:`flight_times`), to draw them exaggerated against the reference of
        the run on screen at those times; a sample past that reference is not drawn then."""
        with self._lock:
            h = self.handles
            if paths is None:
                self._flights = self.flights_view = None
                if "montecarlo" in h:
                    h.pop("montecarlo").remove()
                return
            self._flights = (paths, t)
            p = np.asarray(paths, dtype=float)
            if self.k != 1.0 and len(p):
                times = self.flight_times(p.shape[1]) if t is None else np.asarray(t, dtype=float)
                run = self.run
                ref = (reference_at(run.t, run.p_ref, times) if run is not None and times is not None
                       else np.full(p.shape[1:], np.nan))
                p = exaggerated(np.broadcast_to(ref, p.shape), p, self.k)
            p = to_view(p)
            self.flights_view = p
            segs = np.concatenate([np.stack([q[:-1], q[1:]], axis=1) for q in p]) if len(p) else np.zeros((0, 2, 3))
            segs = segs[np.all(np.isfinite(segs), axis=(1, 2))]
            if not len(segs):
                if "montecarlo" in h:
                    h.pop("montecarlo").remove()
                return
            self._lines("montecarlo", segs, style.RGB["montecarlo"], 1.0)


def maneuver_spec(view: SceneView, n_frames: int, width: int, height: int) -> dict:
    """What the GIF export (app.view.maneuver.render_frames) draws of ``view``, as drawn now: ``n_frames``
    times evenly from 0 to the run's end, the helicopter's drawn position and view-frame attitude at each, the
    visible paths (view frame, thinned to some 1500 points, with their times; the reference and the
    Monte Carlo flights whole), the ground grid, the mesh and the exaggeration k."""
    with view._lock:
        run = view.run
        if run is None or not len(run.t):
            raise ValueError("no run to animate")
        t_end = float(run.t[-1])
        times = np.linspace(0.0, t_end, int(n_frames))
        ticks = np.clip(np.searchsorted(run.t, times), 0, len(run.t) - 1)
        heli = np.array([view.drawn_position(t) for t in times])
        R = np.array([rotation(np.asarray(run.x)[i, EULER]) for i in ticks])
        h, paths = view.handles, []
        if view.flights_view is not None and "montecarlo" in h and h["montecarlo"].visible:
            paths.append({"role": "montecarlo", "points": view.flights_view.astype(np.float32), "t": None})
        for key in ("reference", "baseline", "single", "flown", "gps"):
            if key in view.view and key in h and h[key].visible:
                v, tv = view.view[key], view.times.get(key)
                idx = _thin_index(len(v))
                paths.append({"role": ROLES[key], "points": np.asarray(v[idx], dtype=np.float32),
                              "t": None if key == "reference" or tv is None else np.asarray(tv)[idx]})
        g = view.grid
        grid = (tuple(float(c) for c in g.position), float(g.width), float(g.section_size))
        return {"size": (int(width), int(height)), "t": times, "heli": heli, "R": R, "paths": paths,
                "grid": grid, "mesh": mesh_triangles(view.mesh), "k": view.k}
