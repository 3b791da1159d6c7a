"""The velocity implementation (Sec. IV.B, Fig. 4(b)) against Eq. 23 in single-rate flight.

The comparison: every controller is flown closed-loop on the truth model by
core.studies.checks.fly_stepped, one loop for all of them (the same reference,
sensors, alpha_k of Eq. 28, bumpless start, actuator clip and RK4 step), so the
flights differ only in the controllers' one-step maps. That loop flown with Eq. 23
is first measured against the project's compiled flight (core.flight.simulate.simulate):
what it flies is what ``mrtrack simulate`` flies. The designs are single-rate
(GPS at the base tick: Gamma_k = Omega_k = I, h = 1), the case Sec. IV.B speaks of.
"""

import json

import numpy as np
import pytest

from core.errors import InputError
from core.flight.mission import load_mission
from core.flight.simulate import simulate
from core.multirate.gain_scheduling import VelocityImplementationController
from core.rotorcraft.design import design_for
from core.rotorcraft.presets import load_weights
from core.studies.checks import VELOCITY_MISSIONS, _relative_mismatch, fly_stepped
from tests.support.paths import ROOT

#: Sec. IV.B's claim, flown: Eq. 23 and Fig. 4(b) at most this far apart [m]
BOUND_M = 1e-9


@pytest.fixture(scope="module")
def flights():
    """Per mission: the single-rate design and the three stepped flights."""
    out = {}
    for name in VELOCITY_MISSIONS:
        m = load_mission(name)
        d = design_for(m, "single", weights=load_weights("default"))  # the preset the deviations below were measured with
        assert d.schedule.h == 1 and np.all(d.schedule.gamma_pattern == 1) and np.all(d.schedule.omega_pattern == 1)
        out[name] = (m, d, {kind: fly_stepped(d, m, kind) for kind in ("eq23", "velocity", "naive")})
    return out


def _distance(a, b):
    return float(np.linalg.norm(a - b, axis=1).max())


@pytest.mark.parametrize("name", VELOCITY_MISSIONS)
def test_the_stepped_loop_flies_what_simulate_flies(flights, name):
    m, d, f = flights[name]
    p, u, status = f["eq23"]
    r = simulate(d, m)
    assert status == r.status == "ok" and len(p) == len(r.t)
    # measured 0.0 m and 0.0 rad: the same operations in the same order
    assert _distance(p, r.x[:, 6:9]) <= BOUND_M
    assert np.abs(u - r.u).max() <= 1e-12


@pytest.mark.parametrize("name", VELOCITY_MISSIONS)
def test_eq23_with_identity_patterns_flies_as_the_velocity_implementation(flights, name):
    _m, _d, f = flights[name]
    (p23, u23, s23), (pv, uv, sv) = f["eq23"], f["velocity"]
    assert s23 == sv == "ok" and len(p23) == len(pv)
    assert _distance(p23, pv) <= BOUND_M  # measured 0.0 m on both missions
    assert np.abs(u23 - uv).max() <= 1e-12
    # not a flight standing still: the path and the inputs move far more than the bound
    assert _distance(p23, p23[:1]) > 10.0 and np.ptp(u23, axis=0).max() > 1e-2


@pytest.mark.parametrize("name, measured", [("paper-ramp", 0.0686), ("paper-helix", 0.285)])
def test_the_naive_scheduler_does_not_fly_the_same(flights, name, measured):
    _m, _d, f = flights[name]
    (p23, _u, _s), (pn, _un, sn) = f["eq23"], f["naive"]
    assert sn == "ok" and len(pn) == len(p23)
    # measured 0.0686 m (paper-ramp), 0.285 m (paper-helix): 7 orders of magnitude above BOUND_M
    d = _distance(p23, pn)
    assert d == pytest.approx(measured, rel=0.02)
    assert d > 1e6 * BOUND_M


def test_the_velocity_implementation_is_single_rate_only():
    d = design_for(load_mission("paper-ramp"), "multi")
    sch = d.schedule
    with pytest.raises(InputError, match="single-rate"):
        VelocityImplementationController(d.fit, sch.gamma_pattern[:, : sch.n_measured],
                                         sch.gamma_pattern[:, sch.n_measured :], sch.omega_pattern,
                                         alpha_of=lambda y, k: 0.0)


def test_the_velocity_implementation_has_the_linearization_property(flights):
    """Theorem IV.1's property for Fig. 4(b): its finite-differenced one-step map at an equilibrium
    is the designed C(alpha_0), and it does not depend on the held outputs."""
    _m, d, _f = flights["paper-ramp"]
    sch = d.schedule
    ctrl = VelocityImplementationController(d.fit, sch.gamma_pattern[:, : sch.n_measured],
                                            sch.gamma_pattern[:, sch.n_measured :], sch.omega_pattern,
                                            alpha_of=lambda y, k: 0.0)
    for a in (0.0, 0.5 * (d.alphas[6] + d.alphas[7])):
        assert _relative_mismatch(ctrl, d, float(a), np.asarray(d.trim_at(float(a)).u_C)) <= 1e-6


@pytest.fixture(scope="module")
def check_json(tmp_path_factory):
    """``mrtrack check --json`` (the CLI's defaults)."""
    from app.cli import main

    js = tmp_path_factory.mktemp("check") / "check.json"
    assert main(["check", "--json", str(js)]) == 0
    return json.loads(js.read_text())


def test_check_reports_the_velocity_implementation(check_json):
    v = check_json["velocity_implementation"]
    assert v["missions"] == list(VELOCITY_MISSIONS) and v["units"] == "m" and v["sensors"] == "single"
    assert v["max_difference_m"] == max(r["difference_m"] for r in v["per_mission"].values()) <= BOUND_M
    assert all(r["status"]["eq23"] == r["status"]["velocity"] == "ok" for r in v["per_mission"].values())


def test_the_reproduction_states_what_the_check_measures(check_json):
    """docs/reproduction (generated; tests/core/report/test_reproduction.py recomputes it) states this check's figures:
    the CLI's `mrtrack check` gives the same ones."""
    v = check_json["velocity_implementation"]
    doc = json.loads((ROOT / "docs" / "reproduction" / "numbers.json").read_text())["checks"]["paper-calibrated"]
    assert v["max_difference_m"] == doc["velocity_max_difference_m"] <= BOUND_M
    assert v["naive_min_difference_m"] == pytest.approx(doc["velocity_naive_min_difference_m"], rel=1e-9)
    assert v["naive_departed"] == doc["velocity_naive_departed"] == ["paper-helix"]
    text = " ".join((ROOT / "docs" / "reproduction" / "README.md").read_text().split())
    assert "Fig. 4(b) fly paper-ramp and paper-helix" in text
