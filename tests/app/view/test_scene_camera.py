"""The camera that frames a mission (app.view.scene.fit_camera), checked through the view's pinhole model
(app.view.view_geometry.project): every point seen inside the free part of the image, less the margin,
and no camera nearer along the view direction would see them all."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.view.scene import fit_camera
from app.view.view_geometry import VIEW_DIR, project

FOV, ASPECT, MARGIN = math.radians(50), 1.45, 1.15


def clouds():
    rng = np.random.default_rng(7)
    t = np.linspace(0, 60, 3001)
    yield "climbing ramp", np.column_stack([5 * t, 0 * t, 0.6 * t])  # a flat path: a line in 3-D
    yield "helix", np.column_stack([30 * np.cos(t / 5), 30 * np.sin(t / 5), 0.4 * t])
    yield "ball", rng.normal(size=(500, 3)) * [40, 10, 5] + [100, -20, 30]
    yield "far and few", np.array([[1000.0, 2000.0, 50.0], [1010.0, 1990.0, 55.0], [995.0, 2005.0, 52.0]])


def inside(points, pos, look, panel):
    uv = project(points, pos, look, FOV, ASPECT)
    x, y = uv[:, 0] + panel, uv[:, 1]
    lim_x, lim_y = (1 - panel) / MARGIN, 1 / MARGIN
    return np.isfinite(uv).all(axis=1) & (np.abs(x) <= lim_x * (1 + 1e-9)) & (np.abs(y) <= lim_y * (1 + 1e-9))


@pytest.mark.parametrize("panel", [0.0, 0.35])
@pytest.mark.parametrize("name,points", list(clouds()))
def test_the_camera_frames_every_point_and_is_the_closest_that_does(name, points, panel):
    pos, look = fit_camera(points, FOV, ASPECT, panel, MARGIN)
    d = float(np.linalg.norm(pos - look))
    np.testing.assert_allclose((pos - look) / d, VIEW_DIR, atol=1e-12)  # seen from the view's side
    assert inside(points, pos, look, panel).all(), name
    # the bounding box's centre is seen at the centre of the free part of the image
    c = (points.min(axis=0) + points.max(axis=0)) / 2
    np.testing.assert_allclose(project(c[None], pos, look, FOV, ASPECT)[0], [-panel, 0.0], atol=1e-9)
    # 1 % nearer along the view direction (the look-at point moved with it, as fit_camera places it):
    # some point leaves the free part, unless the 0.05 floor of the distance was reached
    closer_look = c + (look - c) * 0.99
    closer = closer_look + VIEW_DIR * 0.99 * d
    r = max(float(np.max(np.linalg.norm(points - c, axis=1))), 2.0)
    floor = 0.05 * MARGIN * r / math.sin(min(math.atan(math.tan(FOV / 2)),
                                             math.atan(math.tan(FOV / 2) * ASPECT * (1 - panel))))
    assert d <= floor * (1 + 1e-9) or not inside(points, closer, closer_look, panel).all(), name
