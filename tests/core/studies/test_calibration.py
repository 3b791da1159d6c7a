"""Weight calibration (core.studies.calibration): it improves a deliberately bad start, and what it
reports is what an independent recomputation gives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.errors import InputError
from core.flight.mission import Mission, Segment
from core.flight.simulate import simulate
from core.rotorcraft.design import DesignConfig, design_family
from core.rotorcraft.paper import PAPER_TABLE1
from core.rotorcraft.presets import load_weights
from core.studies.calibration import CalibrationTarget, apply_factors, calibrate

SHORT = Mission("short-climb", (Segment("line", 8.0, 2.0), Segment("line", 8.0, 2.0, gamma=math.radians(20))),
                design_speed=2.0)
GRID = (-30.0, 0.0, 30.0)
PAPER_PERIODS = (0.02, 0.04, 0.1, 0.2, 0.4)  # Table 1's t_sp [s]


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
    from core.multirate.structure import h2_plant, zoh
    from core.rotorcraft.design import frozen_closed_loops
    from core.rotorcraft.error_space import error_jacobians, regulated_output_matrix
    from core.rotorcraft.paper import paper_schedule
    from core.rotorcraft.trim import trim
    from tests.support.references import lifted_dare_design

    r = bad_start
    w = r.weights
    assert w == apply_factors(load_weights("default"), r.best.factors)
    # Table 1 by another route: the same problem (trim, error Jacobians, ZOH, the H2 plant of each schedule), its
    # controller from scipy's DAREs of the lifted problem at every phase, the closed loop written out and its norm
    # from scipy's Lyapunov solver on the lift (tests.support.references); neither core.periodic.h2 nor
    # core.periodic.systems's norm
    Ad, Bd = zoh(*error_jacobians(trim(1.0, 0.0, 0.0, 0.0)), 0.02)
    norms = []
    for T in PAPER_PERIODS:
        sch = paper_schedule(position_period=T, base_period=0.02)
        norm, radius, _, _ = lifted_dare_design(h2_plant(Ad, Bd, np.eye(12), regulated_output_matrix(), sch, w),
                                                sch.n_outputs, sch.n_inputs)
        assert radius < 1
        norms.append(norm)
    n = np.asarray(norms)
    # agreement of the two syntheses: measured 1.5e-12 relative
    np.testing.assert_allclose(n / n[0], r.best.normalized, rtol=1e-9)
    # the truth radius: the frozen loops (core's assembly), their monodromy multiplied out and its eigenvalues here
    fam = design_family(DesignConfig(speed=SHORT.design_speed, alpha_grid_deg=GRID, weights=w), cache=False)
    radii = []
    for loop in frozen_closed_loops(fam, np.radians(np.linspace(GRID[0], GRID[-1], 3)), "truth"):
        Phi = np.linalg.multi_dot([loop.A[k] for k in reversed(range(loop.h))])
        radii.append(np.abs(np.linalg.eigvals(Phi)).max())
    assert max(radii) == pytest.approx(r.best.truth_radius, rel=1e-9)
    # the steady errors: mean |p_e| over the last 2 s of each segment, written out on the flown run
    run = simulate(fam, SHORT)
    assert run.status == "ok"
    ends = np.cumsum([seg.duration for seg in SHORT.segments])
    steady = [np.linalg.norm(run.x_e[(run.t > e - 2.0 - 1e-9) & (run.t <= e + 1e-9) & (run.segment == i), 6:9],
                             axis=1).mean() for i, e in enumerate(ends)]
    np.testing.assert_allclose(steady, r.best.steady_m, rtol=1e-8, atol=1e-12)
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
                        ("periods = [0.02, 0.2]\n", "lacks 'h2'"),
                        ("periods = [0.02, 0.2]\nh2 = [1.0, 2.0]\nnorms = 1\n", "unknown key 'norms'"),
                        ("periods = [0.02, 0.2]\nh2 = ['a', 'b']\n", r"h2 = \['a', 'b'\] must be an array of numbers")]:
        f.write_text(text)
        with pytest.raises(InputError, match=words):
            CalibrationTarget.load(str(f))
    with pytest.raises(InputError, match="neither 'paper'"):
        CalibrationTarget.load(str(tmp_path / "missing.toml"))
