"""Gain scheduling of periodic controllers (paper Sec. IV and V.D, Eq. 23-26).

Plant-independent: the helicopter enters only through the callables the
caller passes (a linearization at alpha_0, a scheduling function).

- :func:`fit_quadratic` fits every entry of the stacked controller matrix
  M_k = [[A^K_k, B^K_k], [C^K_k, D^K_k]], tick by tick, by least squares in
  alpha: M_k(alpha) = M_k1 + alpha M_k2 + alpha^2 M_k3 (Sec. V.D). The
  controllers must share coordinates (h2syn's observer form does: its state
  estimates G_a's state); nothing is balanced or reduced.
- :class:`GainScheduledController` is the implementation of Eq. 23: C_K
  scheduled on alpha_k, the differentiator C_D on y_m (23.2), the
  integrator C_I at the plant input (23.3), and alpha_k from the held
  outputs (23.4-23.5). Its one-step map :meth:`GainScheduledController.step_map`
  is a pure function, used both to run it and to linearize it.
- :func:`linearization_jacobian` finite-differences that map at an
  equilibrium (Eq. 26) for the linearization property (Theorem IV.1).
- :class:`TrimFeedforwardController` is the contrast: the same family
  applied to deviations from scheduled trims, u = u_0(alpha_k) + delta u,
  with the integrator on the error side of the loop. Its linearization
  carries the hidden coupling terms d u_0/d alpha * d alpha/d y.
- :class:`VelocityImplementationController` is the velocity implementation
  of Sec. IV.B, Fig. 4(b), single-rate only: C_K on the differenced
  measurements, the integrator at its output. With Gamma_k = Omega_k = I
  Eq. 23 takes this structure (Sec. IV.B); core.studies.checks flies
  both and compares.

The tick of Eq. 23 is compiled (core.jit): :func:`eq23_hold` (Eq. 23.5) and
:func:`eq23_update` (Eq. 23.1-23.3 at a given alpha_k) are the one
implementation, called by :class:`GainScheduledController` (alpha_k from a
Python callable) and by the compiled flight loop (core.flight, alpha_k from the
compiled Eq. 28).

The method in prose: docs/theory.md, sections 4-5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from core.errors import InputError
from core.jit import jit
from core.periodic.systems import PeriodicSS

__all__ = [
    "QuadraticFamily",
    "fit_quadratic",
    "ControllerState",
    "GainScheduledController",
    "TrimFeedforwardController",
    "VelocityImplementationController",
    "linearization_jacobian",
    "eq23_hold",
    "eq23_update",
    "velocity_update",
]


@dataclass(frozen=True)
class QuadraticFamily:
    """M_k(alpha) = coeffs[0, k] + alpha coeffs[1, k] + alpha^2 coeffs[2, k].

    M_k is the stacked C_K matrix [[A^K_k, B^K_k], [C^K_k, D^K_k]] of size
    (nK + nu, nK + ny). ``alpha_range`` is the fitted grid's span; evaluating
    outside it is extrapolation and is refused by :meth:`matrices` unless
    ``clip`` is set (the running controller clips, a design query does not).
    ``fit_residual`` is the largest entry-wise least-squares residual on the grid,
    relative to the largest entry.
    """

    coeffs: np.ndarray
    nK: int
    ny: int
    nu: int
    alpha_grid: np.ndarray
    fit_residual: float

    @property
    def h(self) -> int:
        return self.coeffs.shape[1]

    @property
    def alpha_range(self) -> tuple[float, float]:
        return float(self.alpha_grid.min()), float(self.alpha_grid.max())

    def matrices(self, alpha: float, clip: bool = False) -> np.ndarray:
        """All h stacked matrices at alpha, shape (h, nK + nu, nK + ny)."""
        lo, hi = self.alpha_range
        if not np.isfinite(alpha):
            raise InputError(f"scheduling variable alpha = {alpha} is not finite")
        if clip:
            alpha = min(max(alpha, lo), hi)
        elif not lo - 1e-12 <= alpha <= hi + 1e-12:
            raise InputError(f"alpha = {alpha:.6g} rad is outside the designed range [{lo:.6g}, {hi:.6g}] rad")
        c = self.coeffs
        return c[0] + alpha * (c[1] + alpha * c[2])

    def clip_alpha(self, alpha: float) -> float:
        """alpha clipped to the designed range, as the running controller does (never extrapolates)."""
        if not math.isfinite(alpha):
            raise InputError(f"scheduling variable alpha = {alpha} is not finite")
        lo, hi = float(self.alpha_grid[0]), float(self.alpha_grid[-1])
        return min(max(alpha, lo), hi)

    def stacked(self) -> np.ndarray:
        """The coefficients per tick, transposed for the compiled product, shape (h, nK + ny, 3 (nK + nu)):
        ``stacked()[k].T`` is [M_k1; M_k2; M_k3] stacked by rows, so that one pass over z gives
        M_k1 z, M_k2 z and M_k3 z (see :meth:`apply`)."""
        c = self.coeffs
        return np.ascontiguousarray(c.transpose(1, 0, 2, 3).reshape(c.shape[1], 3 * c.shape[2], c.shape[3])
                                    .transpose(0, 2, 1))

    @staticmethod
    def apply(stacked_k: np.ndarray, alpha: float, z: np.ndarray) -> np.ndarray:
        """M_k(alpha) z = M_k1 z + alpha M_k2 z + alpha^2 M_k3 z from ``stacked()[k]``, without forming
        M_k(alpha); ``alpha`` must already be clipped (:meth:`clip_alpha`)."""
        out = np.empty(stacked_k.shape[1] // 3)
        quadratic_apply(stacked_k, float(alpha), np.array(z, dtype=np.float64), out)
        return out

    def controller(self, alpha: float) -> PeriodicSS:
        """The frozen-alpha interpolated C_K as a PeriodicSS."""
        M = self.matrices(alpha)
        n = self.nK
        return PeriodicSS(M[:, :n, :n], M[:, :n, n:], M[:, n:, :n], M[:, n:, n:])


def fit_quadratic(alphas: np.ndarray, controllers: list[PeriodicSS]) -> QuadraticFamily:
    """Least-squares quadratic fit in alpha of every entry of every C_K, per tick (Sec. V.D).

    Needs at least 3 grid points. With exactly 3 the fit interpolates. The
    controllers must have the same sizes and period (same coordinates).
    """
    alphas = np.asarray(alphas, dtype=float)
    if alphas.ndim != 1 or alphas.size != len(controllers):
        raise InputError(f"fit_quadratic: {alphas.size} alpha values for {len(controllers)} controllers")
    if alphas.size < 3:
        raise InputError(f"fit_quadratic: needs at least 3 grid points, got {alphas.size}")
    if not np.all(np.isfinite(alphas)):
        raise InputError(f"fit_quadratic: the alpha grid holds non-finite values: {alphas}")
    if np.unique(alphas).size != alphas.size:
        raise InputError("fit_quadratic: the alpha grid has repeated values")
    K0 = controllers[0]
    for i, K in enumerate(controllers):
        if (K.h, K.n, K.ninputs, K.noutputs) != (K0.h, K0.n, K0.ninputs, K0.noutputs):
            raise InputError(
                f"fit_quadratic: controller {i} is {K!r}, controller 0 is {K0!r}: they must share sizes and period"
            )
    stacked = np.stack(
        [np.concatenate([np.concatenate([K.A, K.B], axis=2), np.concatenate([K.C, K.D], axis=2)], axis=1) for K in controllers]
    )  # (N, h, r, c)
    V = np.vander(alphas, 3, increasing=True)  # columns 1, alpha, alpha^2
    flat = stacked.reshape(alphas.size, -1)
    # least squares through the pseudo-inverse of the 3-column Vandermonde matrix (its SVD, as lstsq),
    # applied to every entry at once: one (3 x N) (N x entries) product instead of lstsq's per-column solve
    coef = np.linalg.pinv(V) @ flat
    resid = np.abs(V @ coef - flat).max() / max(np.abs(flat).max(), 1e-300)
    return QuadraticFamily(
        coeffs=coef.reshape((3,) + stacked.shape[1:]),
        nK=K0.n,
        ny=K0.ninputs,
        nu=K0.noutputs,
        alpha_grid=np.sort(alphas),
        fit_residual=float(resid),
    )


@jit
def quadratic_apply(stacked_k, alpha, z, out):
    """out = M_k(alpha) z (:meth:`QuadraticFamily.apply`) from ``stacked_k`` = QuadraticFamily.stacked()[k].

    Column by column over the nonzero entries of z (the unsampled channels are zero at most ticks),
    each column an independent update of the 3 (nK + nu) partial sums, which the compiler vectorizes
    without reordering any sum: every output is summed in the order of z."""
    r3 = stacked_k.shape[1]
    r = r3 // 3
    acc = np.zeros(r3)
    for j in range(z.size):
        zj = z[j]
        if zj != 0.0:
            col = stacked_k[j]
            for i in range(r3):
                acc[i] += col[i] * zj
    a2 = alpha * alpha
    for i in range(r):
        out[i] = acc[i] + alpha * acc[r + i] + a2 * acc[2 * r + i]


@jit
def eq23_hold(g_k, y_m, e, xY, held):
    """Eq. 23.5 into ``held``: each of [y_m; e] where sampled at this tick (mask g_k), else its last sample xY."""
    nym = y_m.size
    for i in range(nym):
        held[i] = y_m[i] if g_k[i] else xY[i]
    for i in range(e.size):
        held[nym + i] = e[i] if g_k[nym + i] else xY[nym + i]


@jit
def eq23_update(stacked_k, alpha, gz_k, gm_k, om_k, omega_k, xK, xD, xI, y, e, u_lo, u_hi, clip, xK1, xD1, xI1, u):
    """One tick of Eq. 23.1-23.3 at the (clipped) scheduling value alpha_k, into xK1, xD1, xI1, u.

    z = [x^K; y^D; Gamma_r e] with y^D = Gamma_m (y - x^D) (Eq. 23.2, the masks gz_k),
    [x^K_{k+1}; y^K_k] = M_k(alpha_k) z (Eq. 23.1), x^D_{k+1} = x^D or y where sampled,
    u_k = x^I + Omega_k y^K_k (Eq. 23.3), clipped to [u_lo, u_hi] when ``clip``,
    x^I_{k+1} = u_k on the updated channels (anti-windup, Sec. V.D i)."""
    nK, nym, ne, nu = xK.size, y.size, e.size, xI.size
    z = np.empty(nK + nym + ne)
    for i in range(nK):
        z[i] = xK[i] * gz_k[i]
    for i in range(nym):
        z[nK + i] = (y[i] - xD[i]) * gz_k[nK + i]
    for i in range(ne):
        z[nK + nym + i] = e[i] * gz_k[nK + nym + i]
    out = np.empty(nK + nu)
    quadratic_apply(stacked_k, alpha, z, out)
    for i in range(nK):
        xK1[i] = out[i]
    for i in range(nym):
        xD1[i] = y[i] if gm_k[i] else xD[i]
    for i in range(nu):
        v = xI[i] + omega_k[i] * out[nK + i]
        if clip:
            v = min(max(v, u_lo[i]), u_hi[i])
        u[i] = v
        xI1[i] = v if om_k[i] else xI[i]


@jit
def velocity_update(stacked_k, alpha, xK, xD, xI, y, e, u_lo, u_hi, clip, xK1, xD1, xI1, u):
    """One tick of the velocity implementation (Sec. IV.B, Fig. 4(b)) at the (clipped) alpha_k, into
    xK1, xD1, xI1, u:

        dy_k           = y_k - x^D_k                       (the differenced measurements; x^D_k = y_{k-1})
        [x^K_{k+1}; du_k] = M(alpha_k) [x^K_k; dy_k; e_k]  (C_K, the same family as Eq. 23.1)
        u_k            = x^I_k + du_k                      (the integrator at C_K's output)
        x^I_{k+1} = u_k,  x^D_{k+1} = y_k

    u_k clipped to [u_lo, u_hi] when ``clip``, and the integrator holds the clipped value (the
    anti-windup of Sec. V.D i, as in :func:`eq23_update`). The error e enters undifferenced: the
    integrator of the design (C_d(alpha_0) of Sec. IV.B, on e) moved past the differencer cancels
    it. No sampling patterns: a single-rate law (there is no last sample to difference against
    when a channel is not sampled; that is what Eq. 23.2's Gamma_mk handles)."""
    nK, nym, ne, nu = xK.size, y.size, e.size, xI.size
    z = np.empty(nK + nym + ne)
    for i in range(nK):
        z[i] = xK[i]
    for i in range(nym):
        z[nK + i] = y[i] - xD[i]
    for i in range(ne):
        z[nK + nym + i] = e[i]
    out = np.empty(nK + nu)
    quadratic_apply(stacked_k, alpha, z, out)
    for i in range(nK):
        xK1[i] = out[i]
    for i in range(nym):
        xD1[i] = y[i]
    for i in range(nu):
        v = xI[i] + out[nK + i]
        if clip:
            v = min(max(v, u_lo[i]), u_hi[i])
        u[i] = v
        xI1[i] = v


@dataclass
class ControllerState:
    """State of the Eq. 23 controller: x^K, x^D (differentiator), x^I (integrator), x^Y (output hold), tick."""

    xK: np.ndarray
    xD: np.ndarray
    xI: np.ndarray
    xY: np.ndarray
    k: int = 0

    def copy(self) -> ControllerState:
        return ControllerState(self.xK.copy(), self.xD.copy(), self.xI.copy(), self.xY.copy(), self.k)

    def vector(self) -> np.ndarray:
        """[x^K; x^D; x^I] (the ordering of C(alpha_0)'s state, Eq. 21) followed by x^Y."""
        return np.concatenate([self.xK, self.xD, self.xI, self.xY])


@dataclass
class GainScheduledController:
    """The gain-scheduled multi-rate controller of Eq. 23.

    family: the quadratic C_K family, whose inputs are [y^D; e] (ny = nym + ne)
        and whose outputs are y^K (nu).
    gamma_m: (h, nym) 0/1, the measured outputs sampled at each tick.
    gamma_r: (h, ne) 0/1, the regulated errors sampled at each tick.
    omega: (h, nu) 0/1, the inputs updated at each tick.
    alpha_of: alpha_k = v(y~_k, k) (Eq. 23.4) from the held outputs y~
        (Eq. 23.5); y~ holds [y_m; e]. None for a controller read only through
        ``tick_arrays`` (the compiled flight loop computes alpha_k itself);
        stepping it then raises InputError.
    u_min, u_max: actuator limits. Anti-windup: the integrator state is
        kept inside them, u_k = clip(x^I + Omega y^K) and x^I_{k+1} = u_k on the
        updated channels, so the integrator never winds up (Sec. V.D, i).

    ``step_map`` is pure; ``step`` advances ``self.state``.
    """

    family: QuadraticFamily
    gamma_m: np.ndarray
    gamma_r: np.ndarray
    omega: np.ndarray
    alpha_of: Callable[[np.ndarray, int], float] | None
    u_min: np.ndarray | None = None
    u_max: np.ndarray | None = None
    state: ControllerState = field(init=False)

    def __post_init__(self) -> None:
        self.gamma_m = np.asarray(self.gamma_m, dtype=float)
        self.gamma_r = np.asarray(self.gamma_r, dtype=float)
        self.omega = np.asarray(self.omega, dtype=float)
        h = self.family.h
        nym, ne = self.gamma_m.shape[1], self.gamma_r.shape[1]
        if self.gamma_m.shape[0] != h or self.gamma_r.shape[0] != h or self.omega.shape[0] != h:
            raise InputError(f"GainScheduledController: the sampling patterns must have h = {h} rows")
        if nym + ne != self.family.ny or self.omega.shape[1] != self.family.nu:
            raise InputError(
                f"GainScheduledController: C_K takes {self.family.ny} inputs and gives {self.family.nu}; the patterns give "
                f"{nym} + {ne} measured/regulated channels and {self.omega.shape[1]} inputs"
            )
        self.nym, self.ne = nym, ne
        self._g = np.concatenate([self.gamma_m, self.gamma_r], axis=1) != 0  # masks of Gamma_k and Omega_k
        self._gm = self.gamma_m != 0
        self._om = self.omega != 0
        self._gz = np.concatenate([np.ones((h, self.family.nK)), self.gamma_m, self.gamma_r], axis=1)
        self._stacked = self.family.stacked()  # one pass over z per tick (QuadraticFamily.apply)
        nu = self.family.nu
        self._clip = self.u_min is not None
        self._lo = np.array(self.u_min if self._clip else np.full(nu, -np.inf), dtype=np.float64)
        self._hi = np.array(self.u_max if self._clip else np.full(nu, np.inf), dtype=np.float64)
        self.reset(np.zeros(self.family.nu), np.zeros(nym))

    def tick_arrays(self) -> tuple:
        """What :func:`eq23_update` and :func:`eq23_hold` take, per tick, for a compiled loop (core.flight):
        (stacked, gz, g, gm, om, omega, u_lo, u_hi, alpha_lo, alpha_hi) with the masks of Gamma_k, Omega_k
        and the clipping bounds of the actuators and of alpha (:meth:`QuadraticFamily.clip_alpha`)."""
        grid = self.family.alpha_grid
        return (self._stacked, self._gz, self._g, self._gm, self._om, self.omega, self._lo, self._hi,
                float(grid[0]), float(grid[-1]))

    def reset(self, u0: np.ndarray, ym0: np.ndarray, k0: int = 0) -> None:
        """Bumpless start: x^I = u0 (the trim), x^D = x^Y = the first measurement, x^K = 0 (Eq. 26)."""
        ym0 = np.asarray(ym0, dtype=float)
        self.state = ControllerState(
            xK=np.zeros(self.family.nK),
            xD=ym0.copy(),
            xI=np.asarray(u0, dtype=float).copy(),
            xY=np.concatenate([ym0, np.zeros(self.ne)]),
            k=k0,
        )

    def _held_alpha(self, s: ControllerState, y_m: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, float]:
        """Eq. 23.5 (hold each channel's last sample) and Eq. 23.4 (alpha_k from the held outputs)."""
        held = np.empty(self.nym + self.ne)
        eq23_hold(self._g[s.k % self.family.h], np.array(y_m, dtype=np.float64), np.array(e, dtype=np.float64),
                  np.array(s.xY, dtype=np.float64), held)
        return held, self._alpha(held, s.k)

    def _alpha(self, held: np.ndarray, k: int) -> float:
        """alpha_k = alpha_of(held, k) (Eq. 23.4)."""
        if self.alpha_of is None:
            raise InputError(f"{type(self).__name__}: alpha_of is None; a controller that steps needs it (Eq. 23.4)")
        return float(self.alpha_of(held, k))

    def _update(self, s: ControllerState, y: np.ndarray, e: np.ndarray, alpha: float, clip: bool):
        """Eq. 23.1-23.3 (:func:`eq23_update`): (x^K_{k+1}, x^D_{k+1}, x^I_{k+1}, u_k)."""
        j = s.k % self.family.h
        xK1, xD1, xI1, u = np.empty(self.family.nK), np.empty(self.nym), np.empty(self.family.nu), np.empty(self.family.nu)
        f = np.float64
        eq23_update(self._stacked[j], self.family.clip_alpha(alpha), self._gz[j], self._gm[j], self._om[j], self.omega[j],
                    np.array(s.xK, dtype=f), np.array(s.xD, dtype=f), np.array(s.xI, dtype=f), np.array(y, dtype=f),
                    np.array(e, dtype=f), self._lo, self._hi, clip, xK1, xD1, xI1, u)
        return xK1, xD1, xI1, u

    def step_map(self, s: ControllerState, y_m: np.ndarray, e: np.ndarray) -> tuple[ControllerState, np.ndarray, float]:
        """One tick of Eq. 23: returns (next state, u_k, alpha_k). y_m, e are the unsampled signals;
        the sampling patterns of tick k are applied here (S = Gamma_d S_ts, Eq. 5)."""
        y_held, alpha = self._held_alpha(s, y_m, e)
        xK_next, xD_next, xI_next, u = self._update(s, y_m, e, alpha, self._clip)
        return ControllerState(xK_next, xD_next, xI_next, y_held, s.k + 1), u, alpha

    def step(self, y_m: np.ndarray, e: np.ndarray) -> np.ndarray:
        self.state, u, self.alpha = self.step_map(self.state, y_m, e)
        return u


@dataclass
class TrimFeedforwardController(GainScheduledController):
    """A naive scheduled implementation, for contrast with Eq. 23 (Sec. IV.B).

    The same C(alpha) family acts on deviations from scheduled trim values,
    u_k = u_0(alpha_k) + delta u_k, with y_m measured against y_m0(alpha_k) and
    the integrator holding the input deviation. At an equilibrium its frozen
    linearization is C(alpha_0), but the scheduled trims add the hidden
    coupling d u_0/d alpha * d alpha/d y to the true linearization.
    """

    u0_of: Callable[[float], np.ndarray] | None = None
    ym0_of: Callable[[float], np.ndarray] | None = None

    def step_map(self, s: ControllerState, y_m: np.ndarray, e: np.ndarray):
        if self.u0_of is None or self.ym0_of is None:
            raise InputError("TrimFeedforwardController: u0_of and ym0_of (the scheduled trim values) are required")
        y_held, alpha = self._held_alpha(s, y_m, e)
        # the same C_K / differentiator / integrator tick on deviations, unclipped: x^I holds delta u
        xK_next, xD_next, xI_next, du = self._update(s, np.asarray(y_m) - self.ym0_of(alpha), e, alpha, False)
        return ControllerState(xK_next, xD_next, xI_next, y_held, s.k + 1), self.u0_of(alpha) + du, alpha


@dataclass
class VelocityImplementationController(GainScheduledController):
    """The velocity implementation of a gain-scheduled controller (Sec. IV.B, Fig. 4(b); Refs. 14, 15).

    Single-rate: C_K(alpha_k) acts on the differenced measurements y_k - y_{k-1} and on the
    error e_k, and an integrator at its output accumulates the increments into u_k
    (:func:`velocity_update`); alpha_k = v(y_k, k) from the current outputs (Eq. 23.4 with no
    hold: every output is sampled at every tick). The constructor is that of
    :class:`GainScheduledController`, and the patterns must be the single-rate ones, Gamma_k =
    Omega_k = I for every k (InputError otherwise): Sec. IV.B states that Eq. 23 then takes
    this structure, which core.studies.checks.velocity_implementation_check measures in flight.

    State: x^K, x^D = y_{k-1} (the differencer's delay), x^I = u_{k-1}; x^Y keeps [y_m; e] of
    the last tick only so that the state has Eq. 23's shape (:func:`linearization_jacobian`).

    Numerically weak where differencing is: measurement noise reaches C_K as the difference of two
    draws (twice its variance, white), and the position channels' differences are small
    differences of large numbers when the error coordinates are large; the integrator sums
    increments, so round-off accumulates in u_k over a flight (no restoring term, as in any
    integrator). Not defined for multi-rate sampling (see :func:`velocity_update`).
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (np.all(self.gamma_m == 1) and np.all(self.gamma_r == 1) and np.all(self.omega == 1)):
            raise InputError("VelocityImplementationController: the velocity implementation is single-rate "
                             "(Sec. IV.B): every output must be sampled and every input updated at every tick "
                             "(Gamma_k = Omega_k = I)")

    def step_map(self, s: ControllerState, y_m: np.ndarray, e: np.ndarray) -> tuple[ControllerState, np.ndarray, float]:
        """One tick of Fig. 4(b): returns (next state, u_k, alpha_k)."""
        f = np.float64
        y_m, e = np.array(y_m, dtype=f), np.array(e, dtype=f)
        y = np.concatenate([y_m, e])
        alpha = self._alpha(y, s.k)
        j = s.k % self.family.h
        xK1, xD1, xI1, u = np.empty(self.family.nK), np.empty(self.nym), np.empty(self.family.nu), np.empty(self.family.nu)
        velocity_update(self._stacked[j], self.family.clip_alpha(alpha), np.array(s.xK, dtype=f),
                        np.array(s.xD, dtype=f), np.array(s.xI, dtype=f), y_m, e, self._lo, self._hi, self._clip,
                        xK1, xD1, xI1, u)
        return ControllerState(xK1, xD1, xI1, y, s.k + 1), u, alpha


def linearization_jacobian(
    ctrl: GainScheduledController, s0: ControllerState, ym0: np.ndarray, step: float = 1e-6
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Central-difference linearization of the one-step map at an equilibrium (Theorem IV.1).

    Perturbs the controller state [x^K; x^D; x^I; x^Y] and the inputs
    [y_m; e] about (s0, y_m0, e = 0). Returns (Ac, Bc, Cc, Dc) in the
    ordering of Eq. 21 (state [x^K; x^D; x^I], inputs [y_m; e]) plus, in
    Ac and Cc, the columns of x^Y appended last: for a correct
    implementation these last columns are zero (the hidden coupling terms
    cancel, Eq. 26). The map is affine in the state for frozen alpha and
    quadratic in alpha, so the central difference is exact up to round-off
    of order eps / step ~ 1e-10.
    """
    x0 = s0.vector()
    nK, nym, nu = ctrl.family.nK, len(s0.xD), len(s0.xI)
    ne = ctrl.ne
    sizes = np.cumsum([nK, nym, nu])

    def unpack(v: np.ndarray) -> ControllerState:
        return ControllerState(v[: sizes[0]], v[sizes[0] : sizes[1]], v[sizes[1] : sizes[2]], v[sizes[2] :], s0.k)

    def f(z: np.ndarray) -> np.ndarray:
        x, y_m, e = z[: x0.size], z[x0.size : x0.size + nym], z[x0.size + nym :]
        s1, u, _ = ctrl.step_map(unpack(x), y_m, e)
        return np.concatenate([s1.vector(), u])

    z0 = np.concatenate([x0, ym0, np.zeros(ne)])
    scale = np.maximum(1.0, np.abs(z0))
    J = np.empty((x0.size + nu, z0.size))
    for i in range(z0.size):
        dz = np.zeros_like(z0)
        dz[i] = step * scale[i]
        J[:, i] = (f(z0 + dz) - f(z0 - dz)) / (2 * dz[i])
    nc = sizes[2]  # rows/cols of [x^K; x^D; x^I]
    nx = x0.size
    Ac = np.hstack([J[:nc, :nc], J[:nc, nc:nx]])
    Bc = J[:nc, nx:]
    Cc = np.hstack([J[nx:, :nc], J[nx:, nc:nx]])
    Dc = J[nx:, nx:]
    return Ac, Bc, Cc, Dc
