"""Trims of the X-Cell 60 along helices and lines, against the reference sheet."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from core.errors import InputError, TrimError
from core.rotorcraft import model as mdl
from core.rotorcraft.params import DEFAULT_PARAMS as PAR
from core.rotorcraft.trim import trim

# trims from an independent trim of the chapter's equations (not from the chapter itself), approximate:
# collective, tail blade pitch, roll, pitch [deg]
REFERENCE = {
    0.0: (5.5, 14.0, 5.0, 0.0),
    1.0: (5.5, 14.0, 5.0, -0.2),
    5.0: (4.8, 13.0, 4.6, -1.2),
}
TOL_DEG = (0.5, 1.0, 0.5, 0.3)  # "a few tenths of a degree"; the tail sheet value is "~14"


@pytest.mark.parametrize("speed", sorted(REFERENCE))
def test_level_trims_within_reference_ranges(speed):
    tr = trim(speed, 0.0, 0.0)
    tail_pitch = tr.u_C[3] + PAR.dr_trim  # Eq. 15.51: blade pitch = command + trim offset
    got = (math.degrees(tr.u_C[0]), math.degrees(tail_pitch), math.degrees(tr.phi), math.degrees(tr.theta))
    for g, ref, tol in zip(got, REFERENCE[speed], TOL_DEG):
        assert abs(g - ref) <= tol, (speed, got)


def test_hover_torque_and_induced_velocity():
    tr = trim(0.0, 0.0, 0.0)
    assert abs(tr.main_rotor_torque - 6.3) <= 0.5
    assert abs(tr.induced_velocity - 4.2) <= 0.3
    # momentum theory with the trim thrust, independently (Eq. 15.2 with wake contraction eta_w)
    T = mdl.rotor_outputs(np.r_[tr.v_C, tr.omega_C, 0, 0, 0, tr.phi, tr.theta, 0], tr.u_C)["thrust_N"]
    vi = math.sqrt(T / (2 * PAR.eta_w * PAR.rho * math.pi * PAR.R_mr**2))
    assert tr.induced_velocity == pytest.approx(vi, rel=1e-9)
    assert PAR.m * PAR.g < T < 1.05 * PAR.m * PAR.g  # fuselage download adds a little


def _independent_residual(tr, psi0, model):
    """Rebuild the trim state from its definition with scipy's rotation and evaluate
    the equations of motion: body accelerations and the kinematics of the path."""
    psi = psi0 + tr.psi_ct
    Rm = Rotation.from_euler("ZYX", [psi, tr.theta, tr.phi]).as_matrix()
    path_vel = tr.speed * np.array([math.cos(tr.gamma) * math.cos(psi0),
                                    math.cos(tr.gamma) * math.sin(psi0), -math.sin(tr.gamma)])
    v = Rm.T @ path_vel
    # body rates of a pure yaw rate about inertial z: omega = R^T [0, 0, psidot]
    omega = Rm.T @ np.array([0.0, 0.0, tr.yaw_rate])
    x = np.r_[v, omega, 1.0, -2.0, 3.0, tr.phi, tr.theta, psi]
    if model == "truth":
        x = np.r_[x, tr.flap_rotor]
        xd = mdl.truth_rhs(x, tr.u_C, PAR)
        dyn = xd[[0, 1, 2, 3, 4, 5, 12, 13, 14, 15]]
    else:
        xd = mdl.design_rhs(x, tr.u_C, PAR)
        dyn = xd[0:6]
    kin = np.r_[xd[6:9] - path_vel, xd[9], xd[10], xd[11] - tr.yaw_rate]
    return max(np.abs(dyn).max(), np.abs(kin).max()), v, omega


@pytest.mark.parametrize("model", ["design", "truth"])
@pytest.mark.parametrize("case", [(0.0, 0.0, 0.0, 0.0), (5.0, 0.29, 0.26, 0.0), (3.0, -0.2, -0.3, 0.4)])
def test_trim_residual_by_equations_of_motion(model, case):
    tr = trim(*case, model=model)
    res, v, omega = _independent_residual(tr, psi0=0.7, model=model)
    assert res < 1e-9
    assert np.allclose(tr.v_C, v, atol=1e-12) and np.allclose(tr.omega_C, omega, atol=1e-12)
    assert np.linalg.norm(tr.v_C) == pytest.approx(case[0], abs=1e-12)


def test_truth_trim_holds_nominal_rotor_speed():
    tr = trim(5.0, 0.0, 0.0, model="truth")
    a1, b1, Om, wi = tr.flap_rotor
    assert Om == PAR.Omega_nom
    # the governor's throttle times P_max over Omega is the torque the rotors need
    need = tr.main_rotor_torque + PAR.n_tr * mdl.rotor_outputs(
        np.r_[tr.v_C, tr.omega_C, 0, 0, 0, tr.phi, tr.theta, 0], tr.u_C)["tail_rotor_torque_Nm"]
    assert PAR.P_max * PAR.K_i * wi / Om == pytest.approx(need, rel=1e-12)


def test_design_family_exists_inside_limits():
    cases = [(1.0, math.radians(g), 0.0) for g in range(-50, 51, 10)]
    cases += [(5.0, 0.0, 0.0), (5.0, 0.29, 0.0), (5.0, 0.29, 0.26)]
    for V, g, r in cases:
        tr = trim(V, g, r)
        assert tr.residual < 1e-9
        assert all(abs(u) < lim for u, lim in zip(tr.u_C, PAR.u_max))
        assert all(m > 0 for m in tr.margins().values())
    # climbing needs more collective than descending (independent physical ordering)
    cols = [trim(1.0, math.radians(g), 0.0).u_C[0] for g in (-50, 0, 50)]
    assert cols[0] < cols[1] < cols[2]


def test_bad_input_named_errors():
    with pytest.raises(InputError, match="speed"):
        trim(float("nan"), 0.0, 0.0)
    with pytest.raises(InputError, match="psi_ct"):
        trim(1.0, 0.0, 0.0, psi_ct=float("inf"))
    with pytest.raises(TrimError, match="advance ratio"):
        trim(20.0, 0.0, 0.0)
    with pytest.raises(TrimError, match=r"collective.*0\.183"):
        trim(12.0, math.radians(60.0), 0.0)


def test_solver_failure_reports_residual():
    with pytest.raises(TrimError, match=r"did not converge.*residual"):
        trim(1.0, 0.0, 0.0, guess=np.array([1.5, 1.5, 5.0, 5.0, 5.0, 5.0]))
    with pytest.raises(InputError, match="guess"):
        trim(1.0, 0.0, 0.0, guess=np.zeros(3))
