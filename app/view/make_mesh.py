"""Build the dashboard's vehicle meshes: ``python3 -m app.view.make_mesh`` writes static/helicopter.glb and
static/quadrotor.glb.

A stylized X-Cell 60 (main-rotor radius 0.775 m) and a stylized Hummingbird (rotors at 0.17 m from the centre
in an X, rotor radius 0.10 m: core.quadrotor.params), each made of trimesh primitives,
in the body frame of the 3-D view: x forward, y left, z up, origin at the
centre of mass (the NED body frame x forward, y right, z down turned by pi
about x, the same turn the scene applies to the inertial frame).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import trimesh

STATIC = Path(__file__).resolve().parents[2] / "static"  # the source tree's static/


def _colored(mesh: trimesh.Trimesh, rgb: tuple[int, int, int]) -> trimesh.Trimesh:
    mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=np.array([*rgb, 255], dtype=np.uint8))
    return mesh


def _rod(p0, p1, radius: float) -> trimesh.Trimesh:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    rod = trimesh.creation.cylinder(radius=radius, segment=np.stack([p0, p1]), sections=12)
    return rod


def helicopter() -> trimesh.Trimesh:
    body = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    body.apply_scale((0.42, 0.16, 0.2))
    body.apply_translation((0.05, 0.0, 0.0))
    canopy = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    canopy.apply_scale((0.16, 0.11, 0.1))
    canopy.apply_translation((0.28, 0.0, 0.08))
    boom = _rod((-0.2, 0.0, 0.04), (-1.0, 0.0, 0.08), 0.035)
    fin = trimesh.creation.box(extents=(0.12, 0.01, 0.22))
    fin.apply_translation((-0.98, 0.0, 0.16))
    mast = _rod((0.0, 0.0, 0.15), (0.0, 0.0, 0.32), 0.02)
    rotor = trimesh.creation.cylinder(radius=0.775, height=0.008, sections=48)
    rotor.apply_translation((0.0, 0.0, 0.32))
    blades = trimesh.creation.box(extents=(1.55, 0.06, 0.012))
    blades.apply_translation((0.0, 0.0, 0.33))
    tail_rotor = trimesh.creation.cylinder(radius=0.13, height=0.006, sections=24)
    tail_rotor.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    tail_rotor.apply_translation((-1.02, 0.06, 0.12))
    parts = [
        _colored(body, (214, 64, 40)),
        _colored(canopy, (40, 60, 90)),
        _colored(boom, (120, 120, 120)),
        _colored(fin, (214, 64, 40)),
        _colored(mast, (60, 60, 60)),
        _colored(rotor, (90, 90, 90)),
        _colored(blades, (30, 30, 30)),
        _colored(tail_rotor, (90, 90, 90)),
    ]
    for side in (-1.0, 1.0):
        y = 0.17 * side
        parts.append(_colored(_rod((0.3, y, -0.3), (-0.3, y, -0.3), 0.012), (50, 50, 50)))
        parts.append(_colored(_rod((0.12, 0.6 * y, -0.15), (0.15, y, -0.3), 0.01), (50, 50, 50)))
        parts.append(_colored(_rod((-0.12, 0.6 * y, -0.15), (-0.15, y, -0.3), 0.01), (50, 50, 50)))
    mesh = trimesh.util.concatenate(parts)
    assert isinstance(mesh, trimesh.Trimesh)  # typed Geometry: of Trimesh parts it is one Trimesh
    return mesh


def quadrotor() -> trimesh.Trimesh:
    """The Hummingbird in an X: the arms at 45 deg to the body x axis (front-left, front-right, rear-right,
    rear-left), each rotor a disc at the arm's end; the front rotors red, so that the heading reads."""
    from core.quadrotor.params import DEFAULT_PARAMS

    arm, radius = float(DEFAULT_PARAMS.arm), float(DEFAULT_PARAMS.rotor_radius)
    body = trimesh.creation.box(extents=(0.09, 0.09, 0.04))
    parts = [_colored(body, (40, 60, 90))]
    for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1)):  # view frame: y left
        end = np.array([sx, sy, 0.0]) * arm / math.sqrt(2.0)
        parts.append(_colored(_rod((0.0, 0.0, 0.0), end, 0.008), (60, 60, 60)))
        disc = trimesh.creation.cylinder(radius=radius, height=0.006, sections=32)
        disc.apply_translation(end + (0.0, 0.0, 0.025))
        parts.append(_colored(disc, (214, 64, 40) if sx > 0 else (90, 90, 90)))
    mesh = trimesh.util.concatenate(parts)
    assert isinstance(mesh, trimesh.Trimesh)
    return mesh


#: the meshes by the name core.fleet.registry gives a vehicle's (Vehicle.mesh)
BUILDERS = {"helicopter": helicopter, "quadrotor": quadrotor}


def glb_of(name: str) -> bytes:
    """The binary glTF of mesh ``name`` (:data:`BUILDERS`)."""
    return trimesh.exchange.gltf.export_glb(trimesh.Scene(BUILDERS[name]()))


def main(argv: list[str] | None = None) -> int:
    out_dir = Path(argv[0]) if argv else STATIC
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in BUILDERS:
        out = out_dir / f"{name}.glb"
        out.write_bytes(glb_of(name))
        print(f"wrote {out} ({len(BUILDERS[name]().faces)} faces)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
