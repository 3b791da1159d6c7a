"""Generalized error space (paper Sec. V.B, Eqs. 28-31).

Error state (Eq. 29), for a trimming trajectory C::

    x_e = [v - v_C; omega - omega_C; R^-1(lambda) (p - p_C(t)); Q^-1(phi, theta) (lambda - lambda_C(t))]

with Q evaluated at the vehicle's roll and pitch and the yaw difference
wrapped to (-pi, pi] before the product. Error dynamics (Eq. 30)::

    v_e_dot      = v_dot
    omega_e_dot  = omega_dot
    p_e_dot      = v - R^-1 R_C v_C - S(omega) p_e
    lambda_e_dot = omega - Q^-1 Q_C omega_C + (d/dt Q^-1) Q lambda_e

The last sign is "+": it follows from differentiating Eq. 29,
``d/dt (Q^-1 (lambda - lambda_C)) = (d/dt Q^-1)(lambda - lambda_C) + Q^-1
(Q omega - Q_C omega_C)``; the paper prints "-" (a typo or another sign
convention for the derivative; tests check this module against a numerical
derivative of Eq. 29 along a simulated trajectory). States past the first 12
(truth-model flapping, rotor, servo states) pass through unchanged.

The linearization about (x_e = 0, u = u_C) is time-invariant along the
trajectory (Eq. 31); ``error_jacobians`` computes it by central differences.
"""

from __future__ import annotations

import math

import numpy as np

from core.errors import InputError
from core.rotorcraft import model as mdl
from core.rotorcraft.kinematics import (euler_rate_matrix, euler_rate_matrix_inv,
                                        euler_rate_matrix_inv_dot, rot_zyx, skew, wrap_pi)
from core.rotorcraft.trajectory import TrimmingTrajectory
from core.rotorcraft.trim import Trim

#: Central-difference steps for A_e (states) and B_e (inputs): about
#: (3 eps)^(1/3) times the variables' scale (1 for m/s, rad/s, m, rad; 0.1 rad
#: for inputs), which balances truncation (h^2) against round-off (eps/h).
STEP_X = 1e-5
STEP_U = 1e-6
_FIXED_POINT_TOL = 1e-15
_FIXED_POINT_MAX = 500


def error_state(x: np.ndarray, t: float, traj: TrimmingTrajectory) -> np.ndarray:
    """x_e = T(x, t), paper Eq. 29; extra states after index 11 are copied."""
    return error_coordinates(x, traj.p_C(t).tolist(), traj.lambda_C(t).tolist(), traj.trim)


def error_coordinates(x, p_C: list, lambda_C: list, trim: Trim) -> np.ndarray:
    """Eq. 29 with the reference point given: p_C and lambda_C (floats) of the trajectory of
    ``trim`` at the current time (:func:`error_state` looks them up; a simulation has them for
    the whole run). Written out in scalars (R^T and Q^-1 of core.rotorcraft.kinematics): it
    runs at every simulation tick, where numpy's per-call cost on 3-vectors would dominate."""
    xs = x.tolist() if isinstance(x, np.ndarray) else list(x)
    phi, th, psi = xs[9], xs[10], xs[11]
    d1, d2, d3 = phi - lambda_C[0], th - lambda_C[1], wrap_pi(psi - lambda_C[2])
    dx, dy, dz = xs[6] - p_C[0], xs[7] - p_C[1], xs[8] - p_C[2]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(psi), math.sin(psi)
    vC, wC = trim.v_C, trim.omega_C
    out = np.array(xs, dtype=float)
    out[0:6] = (xs[0] - vC[0], xs[1] - vC[1], xs[2] - vC[2], xs[3] - wC[0], xs[4] - wC[1], xs[5] - wC[2])
    # R(lambda)^T (p - p_C)
    out[6] = ct * cp * dx + ct * sp * dy - st * dz
    out[7] = (sf * st * cp - cf * sp) * dx + (sf * st * sp + cf * cp) * dy + sf * ct * dz
    out[8] = (cf * st * cp + sf * sp) * dx + (cf * st * sp - sf * cp) * dy + cf * ct * dz
    # Q^-1(phi, theta) (lambda - lambda_C)
    out[9] = d1 - st * d3
    out[10] = cf * d2 + sf * ct * d3
    out[11] = -sf * d2 + cf * ct * d3
    return out


def _roll_pitch(phi_C: float, theta_C: float, x_e: np.ndarray) -> tuple[float, float]:
    """Roll and pitch from lambda - lambda_C = Q(phi, theta) lambda_e (Eq. 29) by fixed-point
    iteration (a contraction for |lambda_e| < ~1 rad)."""
    le1, le2, le3 = float(x_e[9]), float(x_e[10]), float(x_e[11])
    phi, th = phi_C + le1, theta_C + le2
    for _ in range(_FIXED_POINT_MAX):
        sf, cf, tt = math.sin(phi), math.cos(phi), math.tan(th)
        phi_n = phi_C + le1 + tt * (sf * le2 + cf * le3)
        th_n = theta_C + cf * le2 - sf * le3
        done = abs(phi_n - phi) < _FIXED_POINT_TOL and abs(th_n - th) < _FIXED_POINT_TOL
        phi, th = phi_n, th_n
        if done:
            return phi, th
    raise InputError(f"error state lambda_e = {x_e[9:12]} too large to invert Eq. 29")


def state_from_error(x_e: np.ndarray, t: float, traj: TrimmingTrajectory) -> np.ndarray:
    """x = T^-1(x_e, t): solves lambda - lambda_C = Q(phi, theta) lambda_e for the
    angles (fixed point, a contraction for |lambda_e| < ~1 rad), then p."""
    x_e = np.asarray(x_e, dtype=float)
    lam_C = traj.lambda_C(t)
    le2, le3 = float(x_e[10]), float(x_e[11])
    phi, th = _roll_pitch(lam_C[0], lam_C[1], x_e)
    psi = lam_C[2] + (math.sin(phi) * le2 + math.cos(phi) * le3) / math.cos(th)
    x = x_e.copy()
    x[0:3] = x_e[0:3] + traj.trim.v_C
    x[3:6] = x_e[3:6] + traj.trim.omega_C
    x[6:9] = traj.p_C(t) + rot_zyx(phi, th, psi) @ x_e[6:9]
    x[9], x[10], x[11] = phi, th, psi
    return x


def error_rhs_from_state(x: np.ndarray, xdot: np.ndarray, x_e: np.ndarray, t: float,
                         traj: TrimmingTrajectory) -> np.ndarray:
    """Eq. 30 given the state x, its rate xdot and x_e = T(x, t)."""
    phi, th, psi = float(x[9]), float(x[10]), float(x[11])
    tr = traj.trim
    omega = x[3:6]
    R_B = rot_zyx(phi, th, psi)
    R_C = rot_zyx(tr.phi, tr.theta, traj.lambda_C(t)[2])
    out = xdot.copy()
    out[6:9] = x[0:3] - R_B.T @ (R_C @ tr.v_C) - skew(omega) @ x_e[6:9]
    Qi = euler_rate_matrix_inv(phi, th)
    Qi_dot = euler_rate_matrix_inv_dot(phi, th, xdot[9], xdot[10])
    QC_wC = np.array([0.0, 0.0, tr.yaw_rate])  # Q_C omega_C = [0, 0, psidot_C]
    out[9:12] = omega - Qi @ QC_wC + Qi_dot @ (euler_rate_matrix(phi, th) @ x_e[9:12])
    return out


def error_rhs(x_e: np.ndarray, u: np.ndarray, t: float, traj: TrimmingTrajectory,
              wind=None) -> np.ndarray:
    """Error dynamics G of Eq. 30: design model for len(x_e) == 12, truth model for 16 / 27."""
    x = state_from_error(x_e, t, traj)
    params = traj.trim.params
    xdot = mdl.design_rhs(x, u, params, wind) if x.size == mdl.N_DESIGN else mdl.truth_rhs(x, u, params, wind)
    return error_rhs_from_state(x, xdot, np.asarray(x_e, float), t, traj)


def error_jacobians(trim: Trim, t: float = 0.0, psi0: float = 0.0, model: str = "design",
                    step_x: float = STEP_X, step_u: float = STEP_U) -> tuple[np.ndarray, np.ndarray]:
    """A_e, B_e of Eq. 31: the linearization of Eq. 30 about x_e = 0, u = u_C at time t.

    Central differences with steps ``step_x`` (states) and ``step_u`` (inputs).
    ``model="design"`` gives the 12-state matrices the paper designs on;
    ``"truth"`` the 16-state ones (flapping, rotor speed, governor).
    """
    traj = TrimmingTrajectory(trim, psi0)
    n = mdl.N_DESIGN if model == "design" else mdl.N_TRUTH
    xe0 = np.zeros(n)
    if model == "truth":
        xe0[12:16] = trim.flap_rotor
    elif model != "design":
        raise InputError(f"model = {model!r} must be 'design' or 'truth'")
    u0 = np.asarray(trim.u_C, float)
    A = np.empty((n, n))
    B = np.empty((n, mdl.N_INPUTS))
    for j in range(n):
        h = step_x * max(1.0, abs(xe0[j]))
        e = np.zeros(n)
        e[j] = h
        A[:, j] = (error_rhs(xe0 + e, u0, t, traj) - error_rhs(xe0 - e, u0, t, traj)) / (2.0 * h)
    for j in range(mdl.N_INPUTS):
        e = np.zeros(mdl.N_INPUTS)
        e[j] = step_u
        B[:, j] = (error_rhs(xe0, u0 + e, t, traj) - error_rhs(xe0, u0 - e, t, traj)) / (2.0 * step_u)
    return A, B


def regulated_output_matrix() -> np.ndarray:
    """C_er of Eq. 31: y_er = [p_e; psi_e] = C_er x_e (4 x 12)."""
    C = np.zeros((4, mdl.N_DESIGN))
    C[0:3, 6:9] = np.eye(3)
    C[3, 11] = 1.0
    return C


def scheduling_variables(x: np.ndarray, psi0: float = 0.0) -> tuple[float, float, float, float]:
    """xi = (V, gamma, psidot, psi) of Eq. 28 from a state.

    gamma = atan2(-w', sqrt(u'^2 + v'^2)) with [u', v', w'] = R v the inertial
    velocity: Eq. 28's arctan(-w'/u') for paths along +x (the paper's
    maneuvers), made independent of the heading.
    """
    x = np.asarray(x, dtype=float)
    phi, th, psi = x[9], x[10], x[11]
    vi = rot_zyx(phi, th, psi) @ x[0:3]
    V = float(np.linalg.norm(x[0:3]))
    gamma = math.atan2(-vi[2], math.hypot(vi[0], vi[1]))
    psid = float((euler_rate_matrix(phi, th) @ x[3:6])[2])
    return V, gamma, psid, float(psi - psi0)


def scheduling_gamma_from_error(x_e: np.ndarray, t: float, traj: TrimmingTrajectory) -> float:
    """gamma of Eq. 28 straight from an error state: the same value as
    ``scheduling_gamma(state_from_error(x_e, t, traj))``, cheaper.

    The vertical inertial speed -w' = sin(theta) u - sin(phi) cos(theta) v - cos(phi) cos(theta) w
    and the horizontal speed sqrt(|v|^2 - w'^2) depend on roll and pitch only, so
    neither the yaw nor the position has to be rebuilt; roll and pitch come from the
    fixed point of Eq. 29's attitude map, as in :func:`state_from_error`.
    """
    phi, th = _roll_pitch(traj.trim.phi, traj.trim.theta, x_e)
    vC = traj.trim.v_C
    u, v, w = float(x_e[0]) + vC[0], float(x_e[1]) + vC[1], float(x_e[2]) + vC[2]
    sth, cth, sph, cph = math.sin(th), math.cos(th), math.sin(phi), math.cos(phi)
    climb = sth * u - sph * cth * v - cph * cth * w
    horiz = math.sqrt(max(u * u + v * v + w * w - climb * climb, 0.0))
    return math.atan2(climb, horiz)


def scheduling_gamma(x: np.ndarray) -> float:
    """The scheduling variable alpha = gamma of Eq. 28 (see ``scheduling_variables``)."""
    return scheduling_variables(x)[1]
