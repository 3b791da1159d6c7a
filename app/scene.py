"""The 3-D view: paths, GPS fixes and the helicopter, drawn from a SimResult.

Frames: core works in NED (x north, y east, z down). viser's world is z-up;
the view shows a NED point (x, y, z) at (x, -y, -z), i.e. x north, y west,
z up. That map is the rotation T by pi about x, so a body attitude R (NED)
is shown as T R T and the mesh is modelled in the body frame turned the same
way (x forward, y left, z up; app/make_mesh.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import viser
import viser.transforms as vtf

MESH = Path(__file__).resolve().parent / "static" / "helicopter.glb"
_T = vtf.SO3.from_x_radians(np.pi)

COLORS = {
    "reference": (90, 90, 90),
    "flown": (214, 64, 40),
    "single": (40, 110, 214),
    "gps": (20, 160, 60),
}
POSITION = slice(6, 9)  # truth state: p (NED) at indices 6-8, Euler angles at 9-11 (core.rotorcraft.model)
EULER = slice(9, 12)


def _mesh_bytes() -> bytes:
    """The shipped mesh; built in memory (app/make_mesh.py) if the package was installed without it."""
    if MESH.is_file():
        return MESH.read_bytes()
    import trimesh

    from app.make_mesh import helicopter

    return trimesh.exchange.gltf.export_glb(trimesh.Scene(helicopter()))


def to_view(p_ned: np.ndarray) -> np.ndarray:
    """NED points (..., 3) -> viser world (x, -y, -z)."""
    p = np.asarray(p_ned, dtype=float)
    return np.stack([p[..., 0], -p[..., 1], -p[..., 2]], axis=-1)


def attitude_wxyz(euler: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles [phi, theta, psi] (NED) -> the view's quaternion T R T."""
    R = vtf.SO3.from_rpy_radians(float(euler[0]), float(euler[1]), float(euler[2]))
    return (_T @ R @ _T).wxyz


def _segments(points: np.ndarray, max_points: int = 1500) -> np.ndarray:
    """A polyline as viser line segments (N-1, 2, 3), thinned to at most ``max_points`` vertices."""
    step = max(1, int(np.ceil(len(points) / max_points)))
    p = points[::step]
    if len(points) and not np.array_equal(p[-1], points[-1]):
        p = np.vstack([p, points[-1:]])
    if len(p) < 2:
        p = np.vstack([p, p])
    return np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)


class SceneView:
    """Owns the scene nodes; :meth:`show_run` replaces the paths, :meth:`set_time` moves the helicopter."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self.run = None
        self.view = {}
        server.scene.set_up_direction("+z")
        self.grid = server.scene.add_grid("/grid", width=120.0, height=120.0, cell_size=2.0, section_size=10.0,
                                          plane="xy", position=(0.0, 0.0, 0.0))
        # drawn at 3x its size (rotor radius 0.775 m) to be seen next to a 60 m path
        self.heli = server.scene.add_glb("/helicopter", _mesh_bytes(), scale=3.0)
        self.handles: dict = {}

    def show_run(self, run, single_run=None) -> None:
        """Draw ``run`` (a core.simulate.SimResult); call inside ``server.atomic()``."""
        s = self.server.scene
        ref = to_view(run.p_ref)
        flown = to_view(np.asarray(run.x)[:, POSITION])
        gps = to_view(run.gps_p) if len(run.gps_p) else np.zeros((1, 3))
        self.view = {"reference": ref, "flown": flown, "gps": gps}
        h = self.handles
        h["reference"] = s.add_line_segments("/paths/reference", _segments(ref), COLORS["reference"],
                                             thickness=2.0, thickness_units="screen")
        h["flown"] = s.add_line_segments("/paths/flown", _segments(flown), COLORS["flown"], thickness=3.0,
                                         thickness_units="screen")
        h["gps"] = s.add_point_cloud("/paths/gps", gps.astype(np.float32), COLORS["gps"], point_size=0.15,
                                     point_shape="circle", visible=len(run.gps_p) > 0)
        if single_run is not None:
            single = to_view(np.asarray(single_run.x)[:, POSITION])
            self.view["single"] = single
            h["single"] = s.add_line_segments("/paths/single_rate", _segments(single), COLORS["single"],
                                              thickness=2.0, thickness_units="screen")
        elif "single" in h:
            h.pop("single").remove()
            self.view.pop("single", None)
        self.run = run
        self.set_time(0.0)

    def set_time(self, t: float) -> None:
        run = self.run
        if run is None or not len(run.t):
            return
        i = int(np.clip(np.searchsorted(run.t, t), 0, len(run.t) - 1))
        x = np.asarray(run.x)[i]
        self.heli.position = tuple(to_view(x[POSITION]))
        self.heli.wxyz = tuple(attitude_wxyz(x[EULER]))

    def camera_for(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A camera (position, look_at) that frames ``points`` from the side (east of the path: -y), above."""
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = (lo + hi) / 2
        size = max(float(np.max(hi - lo)), 10.0)
        look = centre + np.array([0.15, 0.0, 0.0]) * size  # the GUI panel covers the right of the view
        return look + np.array([-0.15, -0.75, 0.3]) * size, look

    def fit_grid(self, points: np.ndarray) -> None:
        """Centre the grid under the path, on the ground plane z = 0 (NED altitude 0)."""
        lo, hi = points.min(axis=0), points.max(axis=0)
        c = (lo + hi) / 2
        self.grid.position = (float(c[0]), float(c[1]), min(0.0, float(lo[2])))

    # -- the pinned baseline (app.compare) -------------------------------------------------
    def show_baseline(self, run, visible: bool = True) -> None:
        """Draw ``run``'s flown path dashed in the baseline colour (core.style), or remove it (None);
        call inside ``server.atomic()``. Dashes of about 1 m along the path, whatever the speed."""
        from core import style

        h = self.handles
        if run is None:
            if "baseline" in h:
                h.pop("baseline").remove()
            self.view.pop("baseline", None)
            return
        path = to_view(np.asarray(run.x)[:, POSITION])
        segs = _segments(path)
        mid = np.concatenate([[0.0], np.cumsum(np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1))])[:-1]
        dashed = segs[(mid % 1.6) < 1.0] if len(segs) > 4 else segs
        self.view["baseline"] = path
        h["baseline"] = self.server.scene.add_line_segments(
            "/paths/baseline", dashed.astype(np.float32), style.RGB["baseline"], thickness=2.5,
            thickness_units="screen", visible=visible)
