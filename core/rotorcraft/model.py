"""Truth model and design model of the X-Cell 60.

Truth model (Gavrilets 2015, ch. 15): rigid body (Sect. 15.3) with Z-Y-X
Euler angles (paper Eq. 27), first-order tip-path-plane flapping
(Eqs. 15.17-15.18), rotor speed and PI governor (Eqs. 15.28-15.31),
optional servos (Sect. 15.5).

Design model: the paper's Eq. 27 with 12 states; flapping quasi-steady
(a1_dot = b1_dot = 0 solved exactly, they are linear in a1, b1), rotor at
nominal speed with an ideal governor (engine torque = rotor torques).

State layout (indices as constants below; body axes x forward, y right,
z down; inertial x north, y east, z down):

====  =========  ===================================================
idx   name       meaning
====  =========  ===================================================
0-2   U, V, W    body velocity v = [u, v, w] [m/s]
3-5   P, Q, R    body rates omega = [p, q, r] [rad/s]
6-8   X, Y, Z    inertial position p [m]
9-11  PHI..PSI   Euler angles lambda = [phi, theta, psi] [rad]
12    A1         longitudinal flapping a1 [rad] (truth only)
13    B1         lateral flapping b1 [rad] (truth only)
14    OMEGA_MR   main-rotor speed [rad/s] (truth only)
15    OMEGA_I    governor integral of the speed error [rad] (truth only)
16-26 SERVO      servo states (truth with servos only), see ``servo_*``
====  =========  ===================================================

Inputs ``u = [theta_0, theta_1s, theta_1c, theta_0t]`` = [collective,
longitudinal cyclic, lateral cyclic, tail-rotor pitch command] =
``[d_col, d_lon, d_lat, d_r_cmd]`` in rad; the tail blade pitch is
``d_r_cmd + dr_trim`` (Eq. 15.51). The truth model clips commands to the
actuator limits; the design model does not (its Jacobians must be smooth).
"""

from __future__ import annotations

import math

import numpy as np

from core.rotorcraft.aero import loads
from core.rotorcraft.params import DEFAULT_PARAMS, XCellParams

U, V, W = 0, 1, 2
P, Q, R = 3, 4, 5
X, Y, Z = 6, 7, 8
PHI, THETA, PSI = 9, 10, 11
A1, B1 = 12, 13
OMEGA_MR, OMEGA_I = 14, 15
#: servo states: [col_ll, col_y, col_yd, lon_ll, lon_y, lon_yd, lat_ll, lat_y, lat_yd, tr_y, tr_yd]
SERVO0 = 16
N_DESIGN = 12
N_TRUTH = 16
N_SERVO = 11
N_TRUTH_SERVO = N_TRUTH + N_SERVO
COL, LON, LAT, TAIL = 0, 1, 2, 3
N_INPUTS = 4

_ZERO3 = (0.0, 0.0, 0.0)


def _rigid_body(c, x, fx, fy, fz, L, M, N):
    """Newton-Euler (Sect. 15.3) and kinematics (Eq. 27); returns a list of 12 rates."""
    u, v, w, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    phi, th, psi = x[9], x[10], x[11]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(psi), math.sin(psi)
    g, m = c.g, c.m
    ud = v * r - w * q - g * st + fx / m
    vd = w * p - u * r + g * sf * ct + fy / m
    wd = u * q - v * p + g * cf * ct + fz / m
    pd = (q * r * (c.Iyy - c.Izz) + L) / c.Ixx
    qd = (p * r * (c.Izz - c.Ixx) + M) / c.Iyy
    rd = (p * q * (c.Ixx - c.Iyy) + N) / c.Izz
    # p_dot = R(lambda) v
    xd = ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w
    yd = ct * sp * u + (sf * st * sp + cf * cp) * v + (cf * st * sp - sf * cp) * w
    zd = -st * u + sf * ct * v + cf * ct * w
    # lambda_dot = Q(phi, theta) omega
    qr_ = sf * q + cf * r
    phid = p + st / ct * qr_
    thd = cf * q - sf * r
    psid = qr_ / ct
    return [ud, vd, wd, pd, qd, rd, xd, yd, zd, phid, thd, psid]


def _flap_terms(c, ua, va, wa, p, q, Om, lon, lat, da1_dmu, da1_dmuz):
    """tau_e and the steady-state flapping (a1_ss, b1_ss) of Eqs. 15.17-15.18.

    With tau_e the flapping time constant, Eqs. 15.17-15.18 read
    ``a1_dot = (a1_ss - a1)/tau_e``, ``b1_dot = (b1_ss - b1)/tau_e`` where
    ``a1_ss = -tau_e q + da1/dmu mu_x + da1/dmu_z mu_z + A_lon d_lon``,
    ``b1_ss = -tau_e p + db1/dmu_v mu_v + B_lat d_lat``, db1/dmu_v = -da1/dmu
    (Eq. 15.26: the rotor flaps away from the incoming air), gains scaled by
    (Omega/Omega_nom)^2.
    """
    OmR = Om * c.R_mr
    tau = c.tau_num / Om
    sc = (Om / c.Omega_nom) ** 2
    a1ss = -tau * q + (da1_dmu * ua + da1_dmuz * wa) / OmR + c.A_dlon_nom * sc * lon
    b1ss = -tau * p - da1_dmu * va / OmR + c.B_dlat_nom * sc * lat
    return tau, a1ss, b1ss


def quasi_steady_flapping(x, u, params: XCellParams = DEFAULT_PARAMS, wind=None,
                          Omega: float | None = None) -> tuple[float, float]:
    """(a1, b1) solving a1_dot = b1_dot = 0 of Eqs. 15.17-15.18 at state x, input u."""
    c = params.consts
    uw, vw, ww = _ZERO3 if wind is None else (float(wind[0]), float(wind[1]), float(wind[2]))
    ua, va, wa = float(x[0]) - uw, float(x[1]) - vw, float(x[2]) - ww
    Om = c.Omega_nom if Omega is None else float(Omega)
    out = loads(c, ua, va, wa, float(x[3]), float(x[4]), float(x[5]), Om, float(u[0]), float(u[3]))
    _, a1, b1 = _flap_terms(c, ua, va, wa, float(x[3]), float(x[4]), Om, float(u[1]), float(u[2]),
                            out[4], out[5])
    return a1, b1


def design_rhs(x, u, params: XCellParams = DEFAULT_PARAMS, wind=None) -> np.ndarray:
    """Design model, paper Eq. 27: 12 states, quasi-steady flapping, nominal rotor speed.

    ``x`` has the layout of indices 0..11, ``u = [d_col, d_lon, d_lat, d_r_cmd]``
    (not clipped); ``wind`` an optional body-frame wind vector [m/s].
    """
    c = params.consts
    xs = x.tolist() if isinstance(x, np.ndarray) else list(x)
    uu = u.tolist() if isinstance(u, np.ndarray) else list(u)
    uw, vw, ww = _ZERO3 if wind is None else (float(wind[0]), float(wind[1]), float(wind[2]))
    ua, va, wa = xs[0] - uw, xs[1] - vw, xs[2] - ww
    p, q, r = xs[3], xs[4], xs[5]
    Om = c.Omega_nom
    T, lam0, Q_mr, Q_tr, d1, d2, fx, fy, fz, L, M, N, _ = loads(c, ua, va, wa, p, q, r, Om, uu[0], uu[3])
    _, a1, b1 = _flap_terms(c, ua, va, wa, p, q, Om, uu[1], uu[2], d1, d2)
    Kh = c.K_beta + T * c.h_mr
    Q_e = Q_mr + c.n_tr * Q_tr  # ideal governor at nominal speed
    out = _rigid_body(c, xs, fx - T * a1, fy + T * b1, fz, L + Kh * b1, M + Kh * a1, N - Q_e)
    return np.array(out)


def _servo_rates(c, s, cmd):
    """Servo dynamics of Sect. 15.5; returns (rates list, actual deflections)."""
    Tz, Tp, wn, ze = c.servo_Tz, c.servo_Tp, c.servo_wn, c.servo_zeta
    rates = []
    act = []
    for k in range(3):
        xl, y, yd = s[3 * k], s[3 * k + 1], s[3 * k + 2]
        # (s/Tz + 1)/(s/Tp + 1) = (Tp/Tz) [1 + (Tz - Tp)/(s + Tp)]
        lead = (Tp / Tz) * (cmd[k] + (Tz - Tp) * xl)
        rates += [-Tp * xl + cmd[k], yd, wn * wn * (lead - y) - 2.0 * ze * wn * yd]
        act.append(y)
    y, yd = s[9], s[10]
    wt, zt = c.servo_tr_wn, c.servo_tr_zeta
    rates += [yd, wt * wt * (cmd[3] - y) - 2.0 * zt * wt * yd]
    act.append(y)
    return rates, act


def servo_steady_state(u, params: XCellParams = DEFAULT_PARAMS) -> np.ndarray:
    """Servo states at rest with constant command u (11 values)."""
    c = params.consts
    s = []
    for k in range(3):
        s += [float(u[k]) / c.servo_Tp, float(u[k]), 0.0]
    s += [float(u[3]), 0.0]
    return np.array(s)


def clip_inputs(u, params: XCellParams = DEFAULT_PARAMS) -> list[float]:
    """Clip [d_col, d_lon, d_lat, d_r_cmd] to the actuator limits of Sect. 15.5."""
    c = params.consts
    out = []
    for val, lim in zip(u.tolist() if isinstance(u, np.ndarray) else u,
                        (c.d_col_max, c.d_lon_max, c.d_lat_max, c.d_r_cmd_max)):
        val = float(val)
        out.append(lim if val > lim else (-lim if val < -lim else val))
    return out


def truth_rhs(x, u, params: XCellParams = DEFAULT_PARAMS, wind=None) -> np.ndarray:
    """Truth model: 16 states (27 with servos, chosen by ``len(x)``).

    Flapping Eqs. 15.17-15.18, rotor speed Eq. 15.28 with
    ``Omega_dot = -r_dot + (Q_e - Q_mr - n_tr Q_tr)/I_rot`` (Omega is the rotor
    speed relative to the fuselage, both turning about +z), engine
    ``Q_e = P_max d_t / Omega`` (Eqs. 15.29-15.30), PI governor with anti-windup
    (Eq. 15.31, command Omega_nom). Commands are clipped to the actuator limits.
    """
    return np.array(truth_field(u, params, wind)(x.tolist() if isinstance(x, np.ndarray) else list(x)))


def truth_field(u, params: XCellParams = DEFAULT_PARAMS, wind=None):
    """The truth model's vector field for an input held over a sampling interval (ZOH, Eq. 5):
    a function from the state as a list of floats to its rate as a list, equal to
    ``truth_rhs(x, u, params, wind)``. The clipping and the constants are done once, not at
    every Runge-Kutta stage, and lists avoid numpy's per-call cost on 16-vectors."""
    c = params.consts
    cmd = clip_inputs(u, params)
    uw, vw, ww = _ZERO3 if wind is None else (float(wind[0]), float(wind[1]), float(wind[2]))
    Om_nom, K_p, K_i = c.Omega_nom, c.K_p, c.K_i
    P_idle, dP = c.P_idle, c.P_max - c.P_idle
    K_beta, h_mr, n_tr, I_rot = c.K_beta, c.h_mr, c.n_tr, c.I_rot

    def f(xs: list) -> list:
        servo = len(xs) == N_TRUTH_SERVO
        if servo:
            srates, act = _servo_rates(c, xs[SERVO0:], cmd)
        else:
            act = cmd
        ua, va, wa = xs[0] - uw, xs[1] - vw, xs[2] - ww
        p, q, r = xs[3], xs[4], xs[5]
        a1, b1, Om, wi = xs[12], xs[13], xs[14], xs[15]
        T, lam0, Q_mr, Q_tr, d1, d2, fx, fy, fz, L, M, N, _ = loads(c, ua, va, wa, p, q, r, Om, act[0], act[3])
        tau, a1ss, b1ss = _flap_terms(c, ua, va, wa, p, q, Om, act[1], act[2], d1, d2)
        # governor (Eq. 15.31) with anti-windup by conditional integration
        err = Om_nom - Om
        dt_raw = K_p * err + K_i * wi
        if dt_raw > 1.0:
            d_t, wid = 1.0, (err if err < 0.0 else 0.0)
        elif dt_raw < 0.0:
            d_t, wid = 0.0, (err if err > 0.0 else 0.0)
        else:
            d_t, wid = dt_raw, err
        Q_e = (P_idle + dP * d_t) / Om
        Kh = K_beta + T * h_mr
        out = _rigid_body(c, xs, fx - T * a1, fy + T * b1, fz, L + Kh * b1, M + Kh * a1, N - Q_e)
        Omd = -out[5] + (Q_e - Q_mr - n_tr * Q_tr) / I_rot
        out += [(a1ss - a1) / tau, (b1ss - b1) / tau, Omd, wid]
        if servo:
            out += srates
        return out

    return f


def rotor_outputs(x, u, params: XCellParams = DEFAULT_PARAMS, wind=None,
                  Omega: float | None = None) -> dict[str, float | bool]:
    """Diagnostics at (x, u): thrust, inflow, torques, induced velocities, convergence."""
    c = params.consts
    uw, vw, ww = _ZERO3 if wind is None else (float(wind[0]), float(wind[1]), float(wind[2]))
    ua, va, wa = float(x[0]) - uw, float(x[1]) - vw, float(x[2]) - ww
    Om = c.Omega_nom if Omega is None else float(Omega)
    T, lam0, Q_mr, Q_tr, d1, d2, *_rest, conv = loads(
        c, ua, va, wa, float(x[3]), float(x[4]), float(x[5]), Om, float(u[0]), float(u[3]))
    return {
        "thrust_N": T,
        "lambda0": lam0,
        "induced_velocity_mps": lam0 * Om * c.R_mr,
        "main_rotor_torque_Nm": Q_mr,
        "tail_rotor_torque_Nm": Q_tr,
        "engine_torque_Nm": Q_mr + c.n_tr * Q_tr,
        "advance_ratio": math.hypot(ua, va) / (Om * c.R_mr),
        "inflow_converged": bool(conv),
    }
