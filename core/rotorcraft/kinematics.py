"""Rigid-body kinematics with Z-Y-X Euler angles (paper Eq. 27).

``R(lambda) = R_Z(psi) R_Y(theta) R_X(phi)`` maps body to inertial (x north,
y east, z down); ``Q(phi, theta)`` maps body rates to Euler-angle rates,
``lambda_dot = Q omega``.
"""

from __future__ import annotations

import math

import numpy as np


def rot_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-inertial rotation R = R_Z(psi) R_Y(theta) R_X(phi) (paper, Sec. V.A)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ]
    )


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """Q(phi, theta) with lambda_dot = Q omega (paper Eq. 27)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def euler_rate_matrix_inv(phi: float, theta: float) -> np.ndarray:
    """Q^-1(phi, theta), omega = Q^-1 lambda_dot."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, sf * ct], [0.0, -sf, cf * ct]])


def euler_rate_matrix_inv_dot(phi: float, theta: float, phi_dot: float, theta_dot: float) -> np.ndarray:
    """d/dt Q^-1(phi, theta) for given angle rates (used in Eq. 30)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array(
        [
            [0.0, 0.0, -ct * theta_dot],
            [0.0, -sf * phi_dot, cf * ct * phi_dot - sf * st * theta_dot],
            [0.0, -cf * phi_dot, -sf * ct * phi_dot - cf * st * theta_dot],
        ]
    )


def skew(w: np.ndarray) -> np.ndarray:
    """S(w) = [w x] (paper Eq. 30)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def wrap_pi(angle: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    a = math.fmod(angle + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi
