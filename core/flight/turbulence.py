"""Dryden turbulence: the gust velocities a flight meets, sampled at the base tick.

The Dryden model (MIL-F-8785C; Hoblit, *Gust Loads on Aircraft*, Ch. 3) gives the
spatial spectra of a frozen gust field, carried past the vehicle at the speed V:

    Phi_u(Omega) = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)                       longitudinal
    Phi_v(Omega) = sigma_v^2 (L_v / pi) (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2  lateral (w alike)

whose correlation functions at the separation xi = V tau are

    R_u(xi) = sigma_u^2 exp(-xi / L_u)
    R_v(xi) = sigma_v^2 exp(-xi / L_v) (1 - xi / (2 L_v)).

Realization: each component is the output of its shaping filter, with T = L / V,
G_u(s) = K_u / (1 + T_u s) and G_v(s) = K_v (1 + sqrt(3) T_v s) / (1 + T_v s)^2, driven by
unit white noise, K chosen so that the stationary variance is sigma^2 (found from the
continuous Lyapunov equation A X + X A^T + B B^T = 0, not from the pi convention of a
spectrum table). The filter state is sampled *exactly* at the tick dt:
x_{k+1} = expm(A dt) x_k + w_k with cov(w_k) = X - A_d X A_d^T (the stationary covariance
is invariant), starting in the stationary distribution, so the sampled sequence has
exactly the correlation R(k V dt) for every dt (tests check both against the formulas).

Frame: u along the mean wind's horizontal direction (along the inertial x axis when
there is none), v horizontal and to its right, w along the inertial z axis.
Weak points: the field is frozen and carried at a constant V (Taylor's hypothesis),
which fails at hover speeds: V is bounded below by :data:`MIN_SPEED_MPS`; the three
components are independent (no cross-spectra), and the simulation holds each sample
over a tick (ZOH), which cuts the spectrum above 1 / (2 dt) = 25 Hz at the 0.02 s tick.
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_continuous_lyapunov

from core.errors import InputError, fmt
from core.jit import jit

__all__ = ["Dryden", "MODELS", "MIN_SPEED_MPS", "dryden_covariance", "dryden_correlation"]

MODELS = ("dryden",)
#: the smallest speed the frozen field is carried past at [m/s] (Taylor's hypothesis needs motion)
MIN_SPEED_MPS = 0.5
#: bounds of the parameters a spec or a client may choose
MAX_SIGMA_MPS = 10.0
MIN_LENGTH_M, MAX_LENGTH_M = 1.0, 2000.0


@dataclass(frozen=True)
class Dryden:
    """Dryden turbulence: sigma_mps (u, v, w) intensities [m/s], length_m (L_u, L_v, L_w) scales [m],
    speed_mps the speed V the field is carried past at [m/s] (bounded below by MIN_SPEED_MPS)."""

    sigma_mps: tuple[float, float, float] = (1.0, 1.0, 1.0)
    length_m: tuple[float, float, float] = (50.0, 50.0, 25.0)
    speed_mps: float = 1.0

    def __post_init__(self) -> None:
        for name, lo, hi in (("sigma_mps", 0.0, MAX_SIGMA_MPS), ("length_m", MIN_LENGTH_M, MAX_LENGTH_M)):
            v = getattr(self, name)
            if isinstance(v, numbers.Real):
                v = (float(v),) * 3
            v = tuple(v)
            if len(v) != 3 or not all(isinstance(a, numbers.Real) and math.isfinite(a) and lo <= float(a) <= hi for a in v):
                raise InputError(f"Dryden turbulence: {name} = {fmt(v)} must be one number or three, each in "
                                 f"[{lo:g}, {hi:g}]")
            object.__setattr__(self, name, tuple(float(a) for a in v))
        s = self.speed_mps
        if not isinstance(s, numbers.Real) or not math.isfinite(s) or not 0 <= s <= 100:
            raise InputError(f"Dryden turbulence: speed_mps = {fmt(s)} must be in [0, 100] m/s")
        object.__setattr__(self, "speed_mps", max(float(s), MIN_SPEED_MPS))

    def to_dict(self) -> dict:
        return {"model": "dryden", "sigma_mps": list(self.sigma_mps), "length_m": list(self.length_m),
                "speed_mps": self.speed_mps}

    def sample(self, n: int, dt: float, rng: np.random.Generator, heading: float = 0.0) -> np.ndarray:
        """n samples at the tick dt [s] of the gust velocity in the inertial frame (n, 3) [m/s]; u along
        ``heading`` [rad] (the mean wind's direction from the x axis), v to its right, w along z."""
        out = np.zeros((n, 3))
        for axis in range(3):
            sigma, L = self.sigma_mps[axis], self.length_m[axis]
            if sigma == 0.0:
                continue
            Ad, C, Lx, Lq, cxc = _discrete(axis, L / self.speed_mps, dt)
            K = sigma / math.sqrt(cxc)
            z = Lx @ rng.standard_normal(len(Ad))  # stationary start
            w = rng.standard_normal((n, len(Ad))) @ Lq.T
            col = np.empty(n)
            _propagate(Ad, np.ascontiguousarray(K * C[0]), z, np.ascontiguousarray(w), col)
            out[:, axis] = col
        ch, sh = math.cos(heading), math.sin(heading)
        rot = np.array([[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]])
        return out @ rot.T


@jit
def _propagate(Ad, c, z, w, out):
    """out[k] = c z_k with z_{k+1} = Ad z_k + w_k (z is overwritten)."""
    m = z.size
    nz = np.empty(m)
    for k in range(out.size):
        acc = 0.0
        for i in range(m):
            acc += c[i] * z[i]
        out[k] = acc
        for i in range(m):
            s = w[k, i]
            for j in range(m):
                s += Ad[i, j] * z[j]
            nz[i] = s
        for i in range(m):
            z[i] = nz[i]


@functools.lru_cache(maxsize=64)
def _discrete(axis: int, T: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The axis's filter at the tick ``dt``, computed once per (axis, T, dt) and shared read-only by every flight:
    (A_d = e^{A dt}, C, chol(X), chol(Q_d), C X C') with X the stationary covariance (A X + X A' + B B' = 0) and
    Q_d = X - A_d X A_d' the per-tick process noise. A Monte Carlo's flights then make no matrix call of their
    own here (each was some 0.2 ms, and BLAS calls from the flights' threads contend)."""
    A, B, C = _filter(axis, T)
    X = solve_continuous_lyapunov(A, -B @ B.T)
    Ad = expm(A * dt)
    Qd = X - Ad @ X @ Ad.T
    Lq = np.linalg.cholesky(Qd + 1e-300 * np.eye(len(A)))
    out = (np.ascontiguousarray(Ad), C, np.linalg.cholesky(X), Lq)
    for a in out:
        a.flags.writeable = False
    return out + ((C @ X @ C.T).item(),)


def _filter(axis: int, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The unit-gain shaping filter (A, B, C) of an axis with T = L / V [s]: 1 / (1 + T s) for u,
    (1 + sqrt(3) T s) / (1 + T s)^2 for v and w (controllable canonical form of the latter)."""
    if axis == 0:
        return np.array([[-1.0 / T]]), np.array([[1.0 / T]]), np.array([[1.0]])
    # (1 + sqrt3 T s) / (T^2 s^2 + 2 T s + 1) = (sqrt3 s / T + 1 / T^2) / (s^2 + 2 s / T + 1 / T^2)
    A = np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0 / T**2, math.sqrt(3.0) / T]])
    return A, B, C


def dryden_covariance(turb: Dryden, axis: int, dt: float, lags: int) -> np.ndarray:
    """The exact covariance E[g_k g_{k+m}], m = 0..lags-1, of :meth:`Dryden.sample`'s axis (the filter's
    own propagation: C A_d^m X C^T K^2), to set against :func:`dryden_correlation`."""
    A, B, C = _filter(axis, turb.length_m[axis] / turb.speed_mps)
    X = solve_continuous_lyapunov(A, -B @ B.T)
    K2 = turb.sigma_mps[axis] ** 2 / (C @ X @ C.T).item()
    Ad = expm(A * dt)
    out, P = np.empty(lags), X.copy()
    for m in range(lags):
        out[m] = K2 * (C @ P @ C.T).item()
        P = Ad @ P
    return out


def dryden_correlation(turb: Dryden, axis: int, tau: np.ndarray) -> np.ndarray:
    """The Dryden correlation functions at the time lags tau [s] (module docstring), from the formulas."""
    xi = turb.speed_mps * np.abs(np.asarray(tau, dtype=float))
    s2, L = turb.sigma_mps[axis] ** 2, turb.length_m[axis]
    if axis == 0:
        return s2 * np.exp(-xi / L)
    return s2 * np.exp(-xi / L) * (1.0 - xi / (2.0 * L))
