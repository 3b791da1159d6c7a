"""The maneuver GIF drawn in the export process: the follow camera, the clipping, the
trails, and frames that follow the helicopter and say what they show."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from app.view import maneuver
from app.view.view_geometry import VIEW_DIR, project


def test_the_camera_is_the_views_pinhole_model():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(50, 3)) * 10
    pos, look = np.array([30.0, -40.0, 25.0]), np.array([1.0, 2.0, 3.0])
    cam = maneuver.Camera(pos, look, math.radians(50), 16 / 9)
    want = project(pts, pos, look, math.radians(50), 16 / 9)
    got = cam.project(pts)
    near = cam.depth(pts) <= maneuver.NEAR_M
    np.testing.assert_allclose(got[~near], want[~near], rtol=1e-12, atol=1e-12)
    assert np.all(np.isnan(got[near]))


def test_the_follow_camera_frames_a_ball_around_the_helicopter():
    target = np.array([12.0, -3.0, 8.0])
    cam = maneuver.follow_camera(target, 16 / 9)
    np.testing.assert_allclose(cam.project(target[None])[0], [0.0, 0.0], atol=1e-12)  # at the centre
    np.testing.assert_allclose((cam.pos - target) / np.linalg.norm(cam.pos - target), VIEW_DIR)
    # every point of the ball of FOLLOW_RADIUS_M is in the image, and a point twice as far is not all
    rng = np.random.default_rng(2)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    uv = cam.project(target + maneuver.FOLLOW_RADIUS_M * d)
    assert np.all(np.abs(uv) <= 1.0 + 1e-9)
    assert np.any(np.abs(cam.project(target + 2.2 * maneuver.FOLLOW_RADIUS_M * d)) > 1.0)


def test_segments_crossing_the_near_plane_are_cut_there():
    cam = maneuver.Camera([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], math.radians(50), 1.0)  # looks along +x
    segs = np.array([[[5.0, 1.0, 0.0], [-5.0, 1.0, 0.0]],  # crosses: cut at x = NEAR_M
                     [[-1.0, 0.0, 0.0], [-2.0, 0.0, 0.0]],  # behind: left out
                     [[4.0, 0.0, 1.0], [8.0, 0.0, 1.0]]])  # in front: as it is
    out = cam.segments(segs)
    assert out.shape == (2, 2, 2) and np.all(np.isfinite(out))
    np.testing.assert_allclose(out[1], cam.project(segs[2]))
    # the cut end is on the segment, just in front of the near plane
    y_cut = cam.project(np.array([[maneuver.NEAR_M + 1e-6, 1.0, 0.0]]))[0]
    np.testing.assert_allclose(out[0, 1], y_cut, rtol=1e-4)


def test_trail_ends_at_the_position_at_t():
    t = np.arange(11.0)
    p = np.column_stack([t, 2 * t, np.zeros(11)])
    tr = maneuver.trail(p, t, 3.5)
    assert len(tr) == 5 and np.allclose(tr[-1], [3.5, 7.0, 0.0]) and np.array_equal(tr[:4], p[:4])
    assert len(maneuver.trail(p, t, 3.5, interpolate=False)) == 4
    assert maneuver.trail(p, None, 3.5) is p
    assert len(maneuver.trail(p, t, 20.0)) == 11 and len(maneuver.trail(p, t, -1.0)) == 0


def fake_spec(n_frames=6, size=(320, 180), k=20.0):
    from app.view.scene import mesh_triangles, rotation

    t = np.linspace(0, 20, 401)
    ref = np.column_stack([2 * t, np.zeros_like(t), 0.5 * t])
    flown = ref + np.column_stack([np.sin(t), np.cos(t), 0 * t])
    frames_t = np.linspace(0, 20, n_frames)
    heli = np.column_stack([np.interp(frames_t, t, flown[:, i]) for i in range(3)])
    R = np.array([rotation([0.0, 0.0, 0.0]) for _ in frames_t])
    paths = [{"role": "reference", "points": ref.astype(np.float32), "t": None},
             {"role": "single", "points": (ref + 0.5 * (flown - ref)).astype(np.float32), "t": t},
             {"role": "multirate", "points": flown.astype(np.float32), "t": t},
             {"role": "gps", "points": flown[::20].astype(np.float32), "t": t[::20]}]
    return {"size": size, "t": frames_t, "heli": heli, "R": R, "paths": paths, "grid": ((20.0, 0.0, 0.0), 60.0, 10.0),
            "mesh": mesh_triangles(), "k": k}


def test_frames_follow_the_helicopter_and_say_what_they_show():
    from core import style

    spec = fake_spec()
    frames = maneuver.render_frames(spec, "hop: GPS every 0.4 s")
    w, h = spec["size"]
    assert len(frames) == 6 and all(f.shape == (h, w, 3) and f.dtype == np.uint8 for f in frames)
    for a, b in zip(frames, frames[1:]):
        assert np.any(a != b)
    # the helicopter (its body's colour, shaded) is drawn at the centre of every frame
    body = np.array(style.RGB["multirate"], dtype=float)
    for f in frames:
        patch = f[h // 2 - 12:h // 2 + 12, w // 2 - 20:w // 2 + 20].astype(float)
        reddish = (patch[..., 0] > patch[..., 2] + 40) & (patch[..., 0] > 0.35 * body[0])
        assert reddish.mean() > 0.1
    # the title band has text, the legend its colours (bottom left)
    assert np.mean(np.all(frames[0][:25, 40:280] < 90, axis=-1)) > 0.01
    legend = frames[0][h // 2:, : w // 2].astype(int)
    for role in ("reference", "multirate", "single", "gps"):
        assert np.sum(np.all(np.abs(legend - np.array(style.RGB[role])) < 30, axis=-1)) > 5, role


def test_the_frames_say_the_scales():
    """The title names the helicopter's scale and the deviation's; at true scale the latter is gone."""
    assert maneuver.frame_title("hop", 20.0) == "hop\nhelicopter drawn x5, deviation from the reference x20"
    assert maneuver.frame_title("hop", 1.0) == "hop\nhelicopter drawn x5"
    assert maneuver.time_text(12.345) == "t = 12.3 s"


def test_maneuver_gif_is_a_looping_gif_of_every_frame():
    from PIL import Image


    data = maneuver.maneuver_gif(fake_spec(5), "hop", 10.0)
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "GIF" and im.n_frames == 5 and im.size == (320, 180)
        assert im.info["duration"] == 100 and im.info["loop"] == 0


def test_gif_bytes_keeps_the_colours():
    """One palette for the animation: the frames come back within a few levels of what was drawn."""
    from PIL import Image

    from app.view import files

    frames = maneuver.render_frames(fake_spec(3), "hop")
    with Image.open(io.BytesIO(files.gif_bytes(frames, 10.0))) as im:
        for k, f in enumerate(frames):
            im.seek(k)
            back = np.asarray(im.convert("RGB"), dtype=int)
            assert np.median(np.abs(back - f).max(axis=-1)) <= 8
            assert np.mean(np.abs(back - f).max(axis=-1) < 40) > 0.97


def test_glb_triangles_reads_the_shipped_mesh():
    import trimesh

    from app.view.scene import MESH, glb_triangles

    tris, colors = glb_triangles(MESH.read_bytes())
    mesh = trimesh.load(MESH, force="mesh")
    assert tris.shape == (len(mesh.faces), 3, 3) and colors.shape == (len(mesh.faces), 3)
    np.testing.assert_allclose(tris, mesh.vertices[mesh.faces], atol=1e-6)
    np.testing.assert_array_equal(colors, mesh.visual.vertex_colors[mesh.faces[:, 0], :3])
    with pytest.raises(ValueError, match="glTF"):
        glb_triangles(b"not a mesh")
