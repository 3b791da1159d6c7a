"""Truth-model parameter errors: the text form, its named errors, the changed parameters."""

from __future__ import annotations

import pytest

from core.errors import InputError
from core.rotorcraft.model_error import ModelError
from core.rotorcraft.params import DEFAULT_PARAMS


def test_parse_apply_and_print():
    e = ModelError.parse("mass=+10%, Ixx=-15%,S_x=+0.02,cg_z=0.01")
    p = e.apply(DEFAULT_PARAMS)
    assert p.m == pytest.approx(8.2 * 1.10)
    assert p.Ixx == pytest.approx(0.18 * 0.85)
    assert p.S_x == pytest.approx(0.12)
    assert (p.h_mr, p.h_tr) == pytest.approx((0.245, 0.09))
    assert (p.Iyy, p.Izz, p.S_y) == (DEFAULT_PARAMS.Iyy, DEFAULT_PARAMS.Izz, DEFAULT_PARAMS.S_y)
    assert str(e) == "mass=+10%,Ixx=-15%,S_x=+0.02,cg_z=+0.01"
    assert ModelError.parse(str(e)) == e
    assert not ModelError.parse("") and ModelError.parse("") .apply(DEFAULT_PARAMS) == DEFAULT_PARAMS


@pytest.mark.parametrize("text, words", [
    ("mas=+10%", ["unknown parameter 'mas'", "did you mean mass?"]),
    ("mass", ["'mass' is not NAME=CHANGE"]),
    ("mass=ten", ["is not NAME=CHANGE"]),
    ("mass=+10%,mass=+5%", ["mass is given twice"]),
    ("cg_z=+5%", ["cg_z takes an absolute change in m"]),
    ("Ixx=-80%", ["Ixx -80% is beyond the +-50% accepted"]),
    ("S_x=-0.5", ["S_x = 0.1 becomes -0.4", "must stay positive"]),
    ("mass=1e999", ["must be finite"]),
])
def test_bad_model_errors_are_named(text, words):
    with pytest.raises(InputError) as exc:
        ModelError.parse(text).apply(DEFAULT_PARAMS)
    for w in words:
        assert w in str(exc.value), str(exc.value)


def test_auto_trim_acquires_the_perturbed_truth_models_trim():
    """A helicopter 10 % heavier, with other inertias, drag areas and c.g. than designed for: the
    integrators start at the design model's trim and acquire the perturbed truth model's trim
    (recomputed independently by trim()), with zero steady-state |p_e| and |psi_e| per segment."""
    import numpy as np

    from core.flight.metrics import flight_metrics
    from core.flight.mission import load_mission
    from core.flight.simulate import SimSettings, simulate
    from core.rotorcraft.design import design_for
    from core.rotorcraft.presets import load_weights
    from core.rotorcraft.trim import trim

    err = ModelError.parse("mass=+10%,Ixx=-15%,Iyy=+15%,Izz=-10%,S_x=+30%,S_z=-20%,cg_z=+0.02")
    truth = err.apply(DEFAULT_PARAMS)
    mission = load_mission("paper-ramp")
    design = design_for(mission, weights=load_weights("paper-calibrated"))
    run = simulate(design, mission, SimSettings(truth_params=truth))
    assert run.status == "ok" and run.meta["model_error"]["m"] == [8.2, pytest.approx(9.02)]
    span = 2 * np.asarray(DEFAULT_PARAMS.u_max)  # each actuator's range, -u_max..u_max
    m = flight_metrics(run, DEFAULT_PARAMS.u_max, mission.duration)
    for i, seg in enumerate(mission.segments):
        assert m.segments[i].steady_p_e_m < 1e-3 and m.segments[i].steady_psi_e_deg < 0.01
        sel = run.segment == i
        acquired = run.u[sel & (run.t >= run.t[sel].max() - 2.0)].mean(axis=0)
        true = np.asarray(trim(seg.speed, seg.gamma, seg.yaw_rate, seg.psi_ct, model="truth", params=truth).u_C)
        designed = np.asarray(trim(seg.speed, seg.gamma, seg.yaw_rate, seg.psi_ct, model="design").u_C)
        assert np.all(np.abs(acquired - true) / span < 0.01)  # within 1 % of each range
        assert np.all(np.abs(acquired - true) / span < 1e-4)  # as flown: far closer
        assert (np.abs(designed - true) / span).max() > 0.01  # the design's own trim was off by more
    # it started from the design trim, not the true one: per actuator, within a tenth of the gap between the two
    # trims (the gap is 6e-6 rad on the longitudinal cyclic, up to 9.3e-3 rad on the tail; measured start 2e-7 rad)
    s0 = mission.segments[0]
    designed0 = np.asarray(trim(s0.speed, s0.gamma, s0.yaw_rate, s0.psi_ct, model="design").u_C)
    true0 = np.asarray(trim(s0.speed, s0.gamma, s0.yaw_rate, s0.psi_ct, model="truth", params=truth).u_C)
    assert np.all(np.abs(run.u[0] - designed0) < 0.1 * np.abs(designed0 - true0)), (run.u[0], designed0, true0)
