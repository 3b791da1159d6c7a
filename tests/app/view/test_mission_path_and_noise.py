"""What the first view shows before and beside its numbers: the mission's reference path drawn and framed
before any flight (app.view.view_geometry.mission_path, from the mission's geometry alone), and the words
that say whether a number was flown with sensor noise (app.view.text.noise_state)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from app.view.text import noise_state
from app.view.view_geometry import mission_path
from core.flight.mission import Segment, load_mission
from core.flight.simulate import MissionReference


def missions():
    yield load_mission("paper-ramp")
    yield load_mission("paper-helix")
    helix = load_mission("paper-helix")
    # a turn, a climb on a new heading and a descending helix the other way, off the origin
    yield dataclasses.replace(helix, name="mixed", start_position=(5.0, -3.0, -2.0), segments=(
        Segment("helix", 7.3, 2.0, 0.1, math.radians(20)), Segment("line", 4.1, 3.0, 0.3),
        Segment("helix", 5.0, 1.5, -0.2, math.radians(-15), math.radians(10))))


@pytest.mark.parametrize("mission", list(missions()), ids=lambda m: m.name)
def test_the_path_drawn_before_the_first_flight_is_the_reference_the_flight_follows(mission):
    t, p = mission_path(mission, 0.1)
    assert t[0] == 0.0 and t[-1] == pytest.approx(mission.duration) and np.all(np.diff(t) > 0)
    assert np.all(np.diff(t) <= 0.1 + 1e-12) and p.shape == (len(t), 3)
    _seg, _tau, p_ref, _lam = MissionReference(mission).at(t)  # core's reference, through the trims
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-9)


def test_the_noise_state_says_noise_free_or_with_noise_and_the_seeds():
    assert noise_state(False) == noise_state(False, seeds=3) == "noise-free"
    assert noise_state(True, seeds=3) == "with sensor noise, 3 seeds"
    assert noise_state(True, seeds=1) == "with sensor noise, 1 seed"
    assert noise_state(True, seed=7) == "with sensor noise, seed 7"
    assert noise_state(True) == "with sensor noise"
