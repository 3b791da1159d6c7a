"""Weight calibration (core.rotorcraft.calibration): it improves a deliberately bad start, and what it
reports is what an independent recomputation gives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.errors import InputError
from core.mission import Mission, Segment
from core.rotorcraft.calibration import (PAPER_TABLE1, CalibrationTarget, apply_factors, calibrate,
                                         steady_errors)
from core.rotorcraft.design import DesignConfig, dense_check, design_family, table1
from core.rotorcraft.presets import load_weights
from core.simulate import simulate

SHORT = Mission("short-climb", (Segment("line", 8.0, 2.0), Segment("line", 8.0, 2.0, gamma=math.radians(20))),
                design_speed=2.0)
GRID = (-30.0, 0.0, 30.0)


@pytest.fixture(scope="module")
def bad_start():
    # a position weight 3x the default's with the other factors in the paper-like range: far too steep a trend
    return calibrate(start="default", missions=(SHORT,), grid_deg=GRID, x0=np.log([3.0, 0.1, 0.01]),
                     max_evaluations=24)


def test_calibration_improves_a_deliberately_bad_start(bad_start):
    r = bad_start
    assert r.shape_error(r.first) > 0.1  # the start misses the paper's trend by more than 10 %
    assert r.shape_error() < 0.5 * r.shape_error(r.first)
    assert r.best.feasible
    assert r.evaluations <= 24


def test_the_reported_point_is_what_an_independent_recomputation_gives(bad_start):
    r = bad_start
    w = r.weights
    assert w == apply_factors(load_weights("default"), r.best.factors)
    s = table1(DesignConfig(speed=1.0, weights=w))
    n = np.asarray(s.norms)
    assert np.allclose(n / n[0], r.best.normalized, rtol=1e-10)
    fam = design_family(DesignConfig(speed=SHORT.design_speed, alpha_grid_deg=GRID, weights=w), cache=False)
    assert dense_check(fam, 3, model="truth")[1].max() == pytest.approx(r.best.truth_radius, rel=1e-10)
    run = simulate(fam, SHORT)
    assert run.status == "ok"
    assert np.allclose(steady_errors(run), r.best.steady_m, rtol=1e-8, atol=1e-12)
    rep = r.report()
    assert rep["achieved"]["feasible"] and rep["target"]["h2"] == list(PAPER_TABLE1)
    assert rep["evaluations"] == r.evaluations and rep["seconds"] > 0


def test_targets_from_files_and_their_errors(tmp_path):
    f = tmp_path / "t.toml"
    f.write_text("periods = [0.02, 0.2]\nh2 = [2.0, 3.0]\n")
    t = CalibrationTarget.load(str(f))
    assert t.normalized.tolist() == [1.0, 1.5]
    for text, words in [("periods = [0.02]\nh2 = [1.0]\n", "at least 2 periods"),
                        ("periods = [0.2, 0.02]\nh2 = [1.0, 2.0]\n", "strictly increasing"),
                        ("periods = [0.02, 0.2]\nh2 = [1.0, -2.0]\n", "positive"),
                        ("periods = [0.02, 0.2]\n", "exactly the keys"),
                        ("periods = [0.02, 0.2]\nh2 = ['a', 'b']\n", "arrays of numbers")]:
        f.write_text(text)
        with pytest.raises(InputError, match=words):
            CalibrationTarget.load(str(f))
    with pytest.raises(InputError, match="neither 'paper'"):
        CalibrationTarget.load(str(tmp_path / "missing.toml"))
