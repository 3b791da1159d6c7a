"""Trims of the Hummingbird along lines and helices, with its drag (core.quadrotor.model).

A trimming trajectory xi_0 = [V_C, gamma_C, psidot_C, psi_CT] (core.vehicles.trim_state, paper Sec. V.B)
fixes the body velocity and rates for a roll phi and a pitch theta. At trim the rigid body does not
accelerate in body axes (v_dot = omega_dot = 0) and every motor holds its speed (its command). The six
unknowns are phi, theta and the four rotor speeds; the six equations are v_dot = omega_dot = 0 of the
truth model, drag and translational lift included. scipy's ``hybr`` solves them, a Newton step on a
central-difference Jacobian polishes the result, and the trim is accepted when every residual of the
equations of motion (the rates of v and omega, and the kinematic rates against the path's) is below
:data:`RESIDUAL_TOL`.

The envelope: every rotor speed within the motors' range (core.quadrotor.params); a trim that needs more
is an InputError naming the rotor, the speed and the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import root

from core.errors import InputError, TrimError
from core.quadrotor import model as mdl
from core.quadrotor.params import DEFAULT_PARAMS, N_ROTORS, HummingbirdParams
from core.vehicles.trim_state import design_state_into, finite_argument, kinematic_residual

__all__ = ["QuadTrim", "trim", "RESIDUAL_TOL", "ROTOR_NAMES"]

#: a trim is accepted when every equation-of-motion residual is below this
RESIDUAL_TOL = 1e-10
ROTOR_NAMES = ("front-left rotor", "front-right rotor", "rear-right rotor", "rear-left rotor")


@dataclass(frozen=True)
class QuadTrim:
    """A trim on the trajectory ``(speed, gamma, yaw_rate, psi_ct)`` (SI units, rad): roll and pitch, the body
    velocity ``v_C`` and rates ``omega_C``, the rotor speeds ``w_C`` [rad/s] (= the motor commands), and the
    largest residual of the equations of motion at it."""

    speed: float
    gamma: float
    yaw_rate: float
    psi_ct: float
    phi: float
    theta: float
    v_C: np.ndarray
    omega_C: np.ndarray
    w_C: np.ndarray
    residual: float
    params: HummingbirdParams = field(default=DEFAULT_PARAMS, repr=False)

    @property
    def state(self) -> np.ndarray:
        """The truth model's state at the trim, at the origin (16)."""
        x = np.zeros(mdl.N_TRUTH)
        x[0:3], x[3:6], x[9:12], x[mdl.W1:] = self.v_C, self.omega_C, (self.phi, self.theta, self.psi_ct), self.w_C
        return x

    @property
    def u_C(self) -> np.ndarray:
        """The trim input: the rotor speeds' commands w_C [rad/s] (each motor at its command)."""
        return self.w_C

    def truth_tail(self, servos: bool = False) -> np.ndarray:
        """The truth model's states past the rigid body at this trim: the rotor speeds w_C
        (core.vehicles.trajectory.TrimmingTrajectory.state). The quadrotor has no servo model."""
        if servos:
            raise InputError("servos: the Hummingbird's truth model has motors (first-order lag), no servo model")
        return self.w_C

    def margins(self) -> dict[str, float]:
        """Each rotor's distance to the top of the motors' range [rad/s]."""
        return {name: self.params.rotor_speed_max - float(w) for name, w in zip(ROTOR_NAMES, self.w_C)}


def _state(speed: float, gamma: float, yaw_rate: float, psi_ct: float, z: np.ndarray) -> np.ndarray:
    x = np.zeros(mdl.N_TRUTH)
    design_state_into(speed, gamma, yaw_rate, psi_ct, float(z[0]), float(z[1]), x)
    x[mdl.W1:] = z[2:]
    return x


def _resid_at(c: np.ndarray, out: np.ndarray, speed: float, gamma: float, yaw_rate: float, psi_ct: float,
              z: np.ndarray) -> np.ndarray:
    """v_dot and omega_dot (6) of the truth model at the unknowns z = [phi, theta, w1..w4], each motor at its
    command (w' = 0)."""
    x = _state(speed, gamma, yaw_rate, psi_ct, z)
    mdl.truth_rates(c, x, x[mdl.W1:], mdl.NO_WIND, out)
    return out[0:6].copy()


def trim(speed: float, gamma: float, yaw_rate: float = 0.0, psi_ct: float = 0.0,
         params: HummingbirdParams = DEFAULT_PARAMS) -> QuadTrim:
    """The Hummingbird's trim on xi_0 = [speed [m/s], gamma [rad], yaw_rate [rad/s], psi_ct [rad]] (module
    docstring). InputError for a non-finite or out-of-range argument and for a trim past the motors' range
    (naming the rotor and the limit); TrimError when the solver does not reach :data:`RESIDUAL_TOL`."""
    speed, gamma = finite_argument("speed", speed), finite_argument("gamma", gamma)
    yaw_rate, psi_ct = finite_argument("yaw_rate", yaw_rate), finite_argument("psi_ct", psi_ct)
    if speed < 0.0:
        raise InputError(f"speed = {speed} m/s must be >= 0")
    if abs(gamma) >= 0.5 * math.pi:
        raise InputError(f"gamma = {gamma} rad must be inside (-pi/2, pi/2)")
    c = params.packed
    out = np.empty(mdl.N_TRUTH)

    def resid(z: np.ndarray) -> np.ndarray:
        return _resid_at(c, out, speed, gamma, yaw_rate, psi_ct, z)

    z = np.array([0.0, 0.0] + [params.hover_speed] * N_ROTORS)
    sol = root(resid, z, method="hybr", options={"xtol": 1e-14})
    # far from hover the solver may stop short, or reach the spurious root of negative rotor speeds (the thrust
    # is even in w_i, the drag odd): then continuation in the speed from hover, each trim the next one's guess.
    # Judged by the residual, not hybr's flag: at round-off it reports "xtol too small" or "not making good
    # progress" on a root it has found
    if not np.max(np.abs(sol.fun)) <= 1e-8 or np.any(sol.x[2:] < params.rotor_speed_min):
        for s in np.linspace(0.0, speed, 41)[1:]:
            sol = root(lambda z, s=s: _resid_at(c, out, s, gamma, yaw_rate, psi_ct, z), z, method="hybr",
                       options={"xtol": 1e-14})
            z = sol.x
    z = sol.x
    for _ in range(4):  # Newton polish: hybr stops on its step, the residual goes to round-off here
        f = resid(z)
        if np.max(np.abs(f)) < 1e-13:
            break
        J = np.empty((6, 6))
        for j in range(6):
            h = 1e-7 * max(1.0, abs(z[j]))
            e = np.zeros(6)
            e[j] = h
            J[:, j] = (resid(z + e) - resid(z - e)) / (2 * h)
        try:
            z = z - np.linalg.solve(J, f)
        except np.linalg.LinAlgError:
            break
    x = _state(speed, gamma, yaw_rate, psi_ct, z)
    xdot = np.empty(mdl.N_TRUTH)
    # the rates with each motor at its own speed, unclipped: a trim past the motors' range is named below
    mdl.truth_rates(c, x, x[mdl.W1:].copy(), mdl.NO_WIND, xdot)
    res = max(float(np.max(np.abs(xdot[0:6]))), kinematic_residual(x, xdot, speed, gamma, yaw_rate, psi_ct))
    where = f"V = {speed:g} m/s, gamma = {math.degrees(gamma):.4g} deg, yaw rate = {math.degrees(yaw_rate):.4g} deg/s"
    if not np.all(np.isfinite(z)) or res > RESIDUAL_TOL:
        raise TrimError(f"Hummingbird trim at {where}: no trim found (the residual stays at {res:.3e}, above "
                        f"{RESIDUAL_TOL:.0e}): the speed, climb or turn may be past what the vehicle can hold")
    for name, w in zip(ROTOR_NAMES, z[2:]):
        if not params.rotor_speed_min <= w <= params.rotor_speed_max:
            raise InputError(f"Hummingbird trim at {where} needs the {name} at {w:.0f} rad/s, outside the motors' "
                             f"range [{params.rotor_speed_min:g}, {params.rotor_speed_max:g}] rad/s")
    return QuadTrim(speed, gamma, yaw_rate, psi_ct, float(z[0]), float(z[1]), x[0:3].copy(), x[3:6].copy(),
                    z[2:].copy(), res, params)
