"""Flight metrics (core.flight.metrics) on runs whose answers are known in closed form, and on a real flight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.flight.metrics import SETTLE_BAND_M, flight_metrics
from core.flight.simulate import SimResult

U_MAX = (0.2, 0.1, 0.1, 0.4)


def _run(t, p_E, psi, u, segment, status="ok"):
    N = t.size
    lam = np.zeros((N, 3))
    lam[:, 2] = psi
    z = np.zeros((N, 3))
    return SimResult(t=t, x=np.zeros((N, 16)), u=u, p_ref=z, x_e=np.zeros((N, 12)), p_E=p_E, lambda_E=lam,
                     alpha=np.zeros(N), segment=segment, gps_t=np.zeros(0), gps_p=np.zeros((0, 3)), status=status)


def test_known_decay_gives_its_settle_time_peak_and_rms():
    ts = 0.02
    t = np.arange(0, 20.0 + ts / 2, ts)
    seg = (t >= 10.0).astype(int)
    tau = np.where(seg == 0, t, t - 10.0)
    amp = np.where(seg == 0, 0.2, 0.4)
    err = amp * np.exp(-tau)  # |p_E| = a e^{-tau}: inside 5 cm from tau = ln(a / 0.05)
    p_E = np.stack([err * 0.6, err * 0.8, 0 * err], axis=1)
    psi = np.radians(2.0) * np.sin(2 * np.pi * t)
    u = np.tile(np.array([0.1, -0.05, 0.02, 0.2]), (t.size, 1))
    u[5, 1] = -0.08
    m = flight_metrics(_run(t, p_E, psi, u, seg), U_MAX, mission_duration=20.0)
    assert m.status == "ok" and m.failure_t_s is None
    assert m.peak_p_E_m == pytest.approx(0.4)
    assert m.rms_p_E_m == pytest.approx(math.sqrt(np.mean(err**2)))
    assert m.rms_psi_E_deg == pytest.approx(2.0 / math.sqrt(2), rel=1e-3)
    assert m.peak_actuator_pct == pytest.approx((50.0, 80.0, 20.0, 50.0))
    s1, s2 = m.segments
    assert (s1.index, s2.index) == (1, 2)
    assert s1.settle_s == pytest.approx(math.log(0.2 / SETTLE_BAND_M), abs=ts)
    assert s2.settle_s == pytest.approx(math.log(0.4 / SETTLE_BAND_M), abs=ts)
    last2 = (seg == 0) & (t >= t[seg == 0].max() - 2.0)  # the segment's last sample and the 2 s before it
    assert s1.steady_p_e_m == pytest.approx(err[last2].mean())
    assert s2.peak_p_E_m == pytest.approx(0.4) and s1.peak_p_E_m == pytest.approx(0.2)


def test_a_run_that_stops_early_reports_the_failure_time_and_no_settle_for_its_last_segment():
    t = np.arange(0, 5.0, 0.02)
    p_E = np.zeros((t.size, 3))
    p_E[:, 0] = 0.01 * t
    m = flight_metrics(_run(t, p_E, 0 * t, np.zeros((t.size, 4)), np.zeros(t.size, int), "diverged"), U_MAX, 30.0)
    assert m.status == "diverged"
    assert m.failure_t_s == pytest.approx(t[-1])
    assert m.segments[0].settle_s is None


def test_an_error_outside_the_band_at_the_end_never_settles():
    t = np.arange(0, 10.0, 0.02)
    p_E = np.zeros((t.size, 3))
    p_E[-1, 2] = 2 * SETTLE_BAND_M
    m = flight_metrics(_run(t, p_E, 0 * t, np.zeros((t.size, 4)), np.zeros(t.size, int)), U_MAX)
    assert m.segments[0].settle_s is None


def test_real_flight_metrics_agree_with_the_arrays(ramp_run_default):
    run, u_max = ramp_run_default
    m = flight_metrics(run, u_max, 60.0)
    pe = np.linalg.norm(run.x[:, 6:9] - run.p_ref, axis=1)  # the flown position against the reference
    assert m.peak_p_E_m == pytest.approx(pe.max())
    assert len(m.segments) == 3 and all(s.settle_s is not None for s in m.segments)
    d = m.to_dict()
    assert d["segments"][0]["index"] == 1


@pytest.fixture(scope="module")
def ramp_run_default():
    from core.flight.mission import load_mission
    from core.flight.simulate import simulate
    from core.rotorcraft.design import design_for

    mission = load_mission("paper-ramp")
    design = design_for(mission)
    return simulate(design, mission), design.trims[0].params.u_max
