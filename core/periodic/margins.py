"""Stability margins of a periodic feedback loop, read off its multipliers.

The loop. A plant P, x_{k+1} = A_k x_k + B_k u_k, y_k = C_k x_k (strictly proper: D_k = 0), and a
controller K, xc_{k+1} = Ac_k xc_k + Bc_k y_k, u_k = Cc_k xc_k + Dc_k y_k, both periodic, closed with
positive feedback as written (u = K y, the convention of core.periodic.systems.lft). The common period
is h = lcm(P.h, K.h) ticks of t_s seconds; the loop is stable iff every multiplier (eigenvalue of the
monodromy Phi(h, 0) = A^cl_{h-1} ... A^cl_0, the lifted A, Eq. 13) lies strictly inside the unit circle.

A channel. One plant input u_i ("input" side: the signal between controller and plant) or one
controller input y_j ("sensor" side). Breaking the loop at it gives a periodic system w -> v, w the
signal the far side receives, v what the near side sends; lifted over h ticks it is
(Phi, B_w, C_v, D_v) with w, v in R^h (one entry per tick) and D_v strictly lower triangular (the
plant is strictly proper). The nominal loop is w = v.

The perturbations, each held over time (time-invariant, on every tick of that channel):

- gain k: w = k v. Closed: Phi(k) = Phi + k B_w (I - k D_v)^{-1} C_v (I - k D_v is unit triangular).
  The upper gain margin is the least k > 1, the lower one the largest k < 1 (down to 0, the channel
  opened) at which stability is lost first, moving k away from 1. "inf" upper: stable on the whole
  scan up to ``gain_bound``; 0 lower: stable down to the open channel (or lost only within the tolerance
  of it, as with an integrator left alone by the opened channel: multipliers at 1).
- phase phi: w = e^{j phi} v, a complex gain on every tick (for h = 1 the textbook phase margin, the
  loop's return difference 1 - e^{j phi} G(z)); the margin is the least phi in (0, pi] that
  destabilizes ("inf": none, the loop tolerates any phase). For a real loop +-phi are alike.
- delay d ticks: w_t = v_{t-d}, d delay states augmenting the loop (d + n states, lifted as a shift of
  the stacked samples). The delay margin is the least integer d >= 1 that destabilizes, in seconds
  d t_s ("inf": none up to ``max_delay`` ticks).

Each gain and phase margin is found on the multipliers: a scan of ``scan`` points (geometric in k up to
``gain_bound`` and down to 1/``gain_bound``, then k = 0; uniform in phi), then Brent's method (a bracketing
root finder: bisection safeguarded, so the bracket between the last stable and the first unstable scan point
is never lost) on rho - 1, rho the spectral radius (continuous in k and phi), to the tolerance ``tol``
(relative in k, in log k; absolute in phi [rad]).

Disk margins (Seiler, Packard and Gahinet, "An introduction to disk margins", IEEE CSM 2020; skew
sigma = 0, the balanced disk): with S(z) the lifted sensitivity at the break, S = (I - G)^{-1},
G(z) = C_v (zI - Phi)^{-1} B_w + D_v, the disk margin is alpha = 1 / max_{|z| = 1} sigma_max(S - I/2).
The loop stays stable under every w = (I + alpha/2 Delta)(I - alpha/2 Delta)^{-1} v with Delta any complex
matrix of the lifted size, ||Delta|| < 1: a full block, so in the time domain every linear h-periodic
perturbation of the channel (coupling its ticks) whose lifted gain lies in that disk. This covers the
time-invariant gain-and-phase disk of the channel and more, so alpha is a guaranteed (possibly
conservative) bound for it; for h = 1 it is the SISO disk margin exactly. Gains in
[(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)] and phases up to 2 atan(alpha/2) are then tolerated.
At the plant input, the same on all inputs broken at once (:func:`disk_margin` with every input): a
full complex (m h x m h) block, every simultaneous linear periodic perturbation of the inputs, coupled
or not; a lower bound for the margin to independent per-channel perturbations (which would need mu).

Where the method is weak:

- the scan can step over a stability window narrower than its step (stable at two adjacent scan
  points, unstable in between): raise ``scan``;
- the multipliers are eigenvalues of a product of h matrices: a loop with multipliers near modulus 1
  at the nominal point (a lightly damped mode) decides stability to the eigenvalue's round-off, about
  1e-12 relative here; a margin within that of 1 is not resolved;
- the disk margin's maximum over frequency is taken on a grid of ``frequencies`` points on [0, pi] (the
  lifted frequency theta = omega h t_s) plus the angles of the closed-loop multipliers, then refined
  by golden-section search around the best point to 1e-7 rad: a sharp peak off the grid and away from
  every multiplier's angle can be under-estimated (the margin then over-estimated). The frequency response
  is evaluated in the closed loop's modal form when its eigenvector basis is well conditioned
  (condition number below 1e8), else by one complex solve per frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import gcd
from typing import Callable, Sequence

import numpy as np

from core.errors import InputError
from core.periodic.systems import PeriodicSS

__all__ = ["BrokenLoop", "break_loop", "ChannelMargins", "LoopMargins", "loop_margins", "gain_margins",
           "phase_margin", "delay_margin", "disk_margin", "closed_multipliers", "delayed_multipliers",
           "GAIN_BOUND", "MAX_DELAY", "TOL", "SCAN"]

#: the largest gain factor scanned (and its inverse): beyond it, "inf" (upper) or 0 (lower)
GAIN_BOUND = 100.0
#: the longest delay scanned [ticks]
MAX_DELAY = 25
#: the bisection's relative tolerance
TOL = 1e-4
#: the scan's points per side (gain) and on (0, pi] (phase)
SCAN = 12
SIDES = ("input", "sensor")


@dataclass(frozen=True)
class BrokenLoop:
    """The loop broken at some channels, lifted over its period: x+ = Phi x + Bw w, v = Cv x + Dv w
    (w, v stacked tick by tick, ``q`` channels per tick: lifted size q h)."""

    Phi: np.ndarray
    Bw: np.ndarray
    Cv: np.ndarray
    Dv: np.ndarray
    h: int
    q: int


def _common(plant: PeriodicSS, controller: PeriodicSS) -> tuple[PeriodicSS, PeriodicSS]:
    if not isinstance(plant, PeriodicSS) or not isinstance(controller, PeriodicSS):
        raise InputError("margins: the plant and the controller must be PeriodicSS")
    if controller.ninputs != plant.noutputs or controller.noutputs != plant.ninputs:
        raise InputError(f"margins: the controller maps {controller.ninputs} -> {controller.noutputs}, the plant "
                         f"{plant.ninputs} -> {plant.noutputs}: the controller must map the plant's outputs to its inputs")
    if np.any(plant.D != 0):
        raise InputError("margins: the plant must be strictly proper (D = 0 at every tick)")
    h = plant.h * controller.h // gcd(plant.h, controller.h)
    return (plant if plant.h == h else plant.repeat(h)), (controller if controller.h == h else controller.repeat(h))


def break_loop(plant: PeriodicSS, controller: PeriodicSS, side: str, channels: Sequence[int]) -> BrokenLoop:
    """The loop u = K y around P broken at ``channels`` of ``side`` ("input": plant inputs, "sensor":
    controller inputs), lifted (state [x; xc])."""
    P, K = _common(plant, controller)
    if side not in SIDES:
        raise InputError(f"margins: side = {side!r}; it must be one of {', '.join(SIDES)}")
    J = [int(c) for c in channels]
    size = P.ninputs if side == "input" else P.noutputs
    if not J or any(not 0 <= c < size for c in J) or len(set(J)) != len(J):
        raise InputError(f"margins: channels {J} of the {side} side must be distinct, in 0..{size - 1}")
    A, B, C = P.A, P.B, P.C
    Ac, Bc, Cc, Dc = K.A, K.B, K.C, K.D
    h, n, nc = P.h, P.n, K.n
    keep = np.ones(size)
    keep[J] = 0.0
    Abr = np.zeros((h, n + nc, n + nc))
    if side == "input":
        BP = B * keep  # B (I - E_J)
        Abr[:, :n, :n] = A + BP @ Dc @ C
        Abr[:, :n, n:] = BP @ Cc
        Abr[:, n:, :n] = Bc @ C
        Abr[:, n:, n:] = Ac
        Bbr = np.concatenate([B[:, :, J], np.zeros((h, nc, len(J)))], axis=1)
        Cbr = np.concatenate([Dc[:, J] @ C, Cc[:, J]], axis=2)
    else:
        PC = C * keep[:, None]  # (I - E_J) C
        Abr[:, :n, :n] = A + B @ Dc @ PC
        Abr[:, :n, n:] = B @ Cc
        Abr[:, n:, :n] = Bc @ PC
        Abr[:, n:, n:] = Ac
        Bbr = np.concatenate([B @ Dc[:, :, J], Bc[:, :, J]], axis=1)
        Cbr = np.concatenate([C[:, J], np.zeros((h, len(J), nc))], axis=2)
    Phi, Bw, Cv, Dv = PeriodicSS(Abr, Bbr, Cbr, np.zeros((h, len(J), len(J)))).lift()
    return BrokenLoop(Phi, Bw, Cv, Dv, h, len(J))


def closed_multipliers(loop: BrokenLoop, gain: complex) -> np.ndarray:
    """The multipliers with w = gain v: eig(Phi + k Bw (I - k Dv)^{-1} Cv)."""
    k = gain
    M = np.eye(loop.Dv.shape[0]) - k * loop.Dv
    return np.linalg.eigvals(loop.Phi + k * loop.Bw @ np.linalg.solve(M, loop.Cv))


def delayed_multipliers(loop: BrokenLoop, d: int) -> np.ndarray:
    """The multipliers with w_t = v_{t-d} on a loop broken at one channel (q = 1): the state gains the
    last d samples s, S = [s; v_block], w_block = S[:h], s+ = S[h:]."""
    if loop.q != 1:
        raise InputError(f"delayed_multipliers: the loop must be broken at one channel, it is at {loop.q}")
    d, h, N = int(d), loop.h, loop.Phi.shape[0]
    if d < 0:
        raise InputError(f"delayed_multipliers: d = {d} must be >= 0")
    if d == 0:
        return closed_multipliers(loop, 1.0)
    Id = np.eye(d + h)
    E1, E2 = Id[:h, :d], Id[:h, d:]  # w = E1 s + E2 v
    Q1, Q2 = Id[h:, :d], Id[h:, d:]  # s+ = Q1 s + Q2 v
    M = np.linalg.inv(np.eye(h) - loop.Dv @ E2)  # unit lower triangular: Dv and the shift strictly lower
    vx, vs = M @ loop.Cv, M @ loop.Dv @ E1  # v = vx x + vs s
    top = np.concatenate([loop.Phi + loop.Bw @ E2 @ vx, loop.Bw @ (E1 + E2 @ vs)], axis=1)
    bottom = np.concatenate([Q2 @ vx, Q1 + Q2 @ vs], axis=1)
    Acl = np.concatenate([top, bottom], axis=0)
    assert Acl.shape == (N + d, N + d)
    return np.linalg.eigvals(Acl)


def _stable(mult: np.ndarray) -> bool:
    return bool(mult.size == 0 or np.max(np.abs(mult)) < 1.0)


def _first_loss(radius: Callable[[float], float], points: Sequence[float], start: float, xtol: float,
                geometric: bool) -> float | None:
    """The first point of ``points`` (moving away from ``start``, stable) where the spectral radius reaches 1,
    refined between it and its stable predecessor by Brent's method on radius - 1 (in log k when ``geometric``)
    to ``xtol``; None when every point is stable."""
    from scipy.optimize import brentq

    prev = start
    for p in points:
        if radius(p) >= 1.0:
            if geometric and prev > 0 and p > 0:
                f = lambda t: radius(math.exp(t)) - 1.0  # noqa: E731
                return math.exp(brentq(f, math.log(prev), math.log(p), xtol=xtol, rtol=4 * np.finfo(float).eps))
            return brentq(lambda x: radius(x) - 1.0, prev, p, xtol=xtol, rtol=4 * np.finfo(float).eps)
        prev = p
    return None


def _radius(mult: np.ndarray) -> float:
    return float(np.max(np.abs(mult))) if mult.size else 0.0


def gain_margins(loop: BrokenLoop, gain_bound: float = GAIN_BOUND, scan: int = SCAN,
                 tol: float = TOL) -> tuple[float, float]:
    """(lower, upper) gain margins of a broken loop (the module's definitions): lower 0.0 when stable down to
    the open channel, upper inf when stable up to ``gain_bound``."""
    if not (gain_bound > 1 and math.isfinite(gain_bound)) or scan < 1 or not tol > 0:
        raise InputError(f"gain_margins: gain_bound = {gain_bound!r} must be finite and > 1, scan = {scan} >= 1, "
                         f"tol = {tol!r} > 0")
    radius = lambda k: _radius(closed_multipliers(loop, k))  # noqa: E731
    if radius(1.0) >= 1.0:
        return (1.0, 1.0)
    xtol = math.log1p(tol)
    up = _first_loss(radius, [gain_bound ** (i / scan) for i in range(1, scan + 1)], 1.0, xtol, True)
    down_pts = [gain_bound ** (-i / scan) for i in range(1, scan + 1)]
    low = _first_loss(radius, down_pts, 1.0, xtol, True)
    if low is None:  # stable down to 1/bound: the last stretch to the open channel, absolutely
        last = _first_loss(radius, [0.0], down_pts[-1], tol * down_pts[-1], False)
        low = 0.0 if last is None or last <= 2 * tol * down_pts[-1] else last  # lost only at the open channel: 0
    return (low, math.inf if up is None else up)


def phase_margin(loop: BrokenLoop, scan: int = 2 * SCAN, tol: float = TOL) -> float:
    """The least phase phi in (0, pi] [rad] of w = e^{j phi} v that destabilizes; inf when none."""
    radius = lambda p: _radius(closed_multipliers(loop, complex(math.cos(p), math.sin(p))))  # noqa: E731
    if radius(0.0) >= 1.0:
        return 0.0
    out = _first_loss(radius, [math.pi * i / scan for i in range(1, scan + 1)], 0.0, tol, False)
    return math.inf if out is None else out


def delay_margin(loop: BrokenLoop, max_delay: int = MAX_DELAY) -> float:
    """The least integer delay d >= 1 [ticks] that destabilizes; 0 when the loop is unstable undelayed, inf
    when none up to ``max_delay``."""
    for d in range(0, int(max_delay) + 1):
        if not _stable(delayed_multipliers(loop, d)):
            return float(d)
    return math.inf


def _sensitivity_parts(loop: BrokenLoop):
    """S = (I - G)^{-1} as (A_s, B_s, C_s, D_s): w = v + d gives w = S d."""
    M = np.linalg.inv(np.eye(loop.Dv.shape[0]) - loop.Dv)
    return loop.Phi + loop.Bw @ M @ loop.Cv, loop.Bw @ M, M @ loop.Cv, M


def disk_margin(loop: BrokenLoop, frequencies: int = 128) -> float:
    """The balanced (sigma = 0) disk margin alpha = 1 / max_theta sigma_max(S(e^{j theta}) - I/2) of a broken
    loop (the module's docstring says which perturbations it covers); 0 when the loop is unstable."""
    As, Bs, Cs, Ds = _sensitivity_parts(loop)
    mult, V = np.linalg.eig(As)
    if not _stable(mult):
        return 0.0
    Dh = Ds - 0.5 * np.eye(Ds.shape[0])
    N = As.shape[0]
    modal = np.linalg.cond(V) < 1e8  # the modal form, cheap per frequency, when its basis is well conditioned
    if modal:
        Y, X = Cs @ V, np.linalg.solve(V, Bs)

    def peak(thetas: np.ndarray) -> np.ndarray:
        z = np.exp(1j * thetas)
        if modal:
            G = (Y[None] / (z[:, None] - mult[None, :])[:, None, :]) @ X
        else:
            G = Cs @ np.linalg.solve(z[:, None, None] * np.eye(N) - As, np.broadcast_to(Bs, (z.size, *Bs.shape)))
        return np.linalg.svd(G + Dh, compute_uv=False)[:, 0]

    ang = np.abs(np.angle(mult))
    grid = np.unique(np.concatenate([np.linspace(0.0, math.pi, frequencies), ang]))
    vals = peak(grid)
    i = int(np.argmax(vals))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    best = float(vals[i])
    g = (math.sqrt(5) - 1) / 2
    a, b = lo + (1 - g) * (hi - lo), lo + g * (hi - lo)
    fa, fb = peak(np.array([a, b]))
    for _ in range(40):  # golden-section search for the local maximum in the bracket
        if fa > fb:
            hi, b, fb = b, a, fa
            a = lo + (1 - g) * (hi - lo)
            fa = float(peak(np.array([a]))[0])
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = float(peak(np.array([b]))[0])
        if hi - lo < 1e-7:
            break
    best = max(best, float(fa), float(fb))
    return 1.0 / best if best > 0 else math.inf


@dataclass(frozen=True)
class ChannelMargins:
    """One channel's margins: gain (lower, upper) factors, phase [rad], delay [ticks] and its seconds
    (delay_ticks t_s), the loop-at-a-time disk margin alpha (inf: unbounded, as the module says)."""

    name: str
    gain: tuple[float, float]
    phase: float
    delay_ticks: float
    delay_s: float
    disk: float


@dataclass(frozen=True)
class LoopMargins:
    """The margins of one loop: per input and per sensor channel, the multivariable disk margin at the plant
    input (all inputs at once), the nominal loop's spectral radius, the period h and tick t_s."""

    inputs: tuple[ChannelMargins, ...]
    sensors: tuple[ChannelMargins, ...]
    input_disk: float
    spectral_radius: float
    h: int
    ts: float

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0


def loop_margins(plant: PeriodicSS, controller: PeriodicSS, ts: float = 1.0,
                 input_names: Sequence[str] | None = None, sensor_names: Sequence[str] | None = None,
                 gain_bound: float = GAIN_BOUND, max_delay: int = MAX_DELAY, tol: float = TOL,
                 scan: int = SCAN, frequencies: int = 128, phases: bool = True, sensors: bool = True) -> LoopMargins:
    """Every margin of the module's docstring for the loop u = K y around P, ``ts`` the tick [s]; without
    ``sensors`` the plant inputs' only (``sensors`` empty: a fifth of the work on the paper's 4 inputs and 16
    sensors), without ``phases`` no phase margin (nan)."""
    P, K = _common(plant, controller)
    if not (isinstance(ts, (int, float)) and math.isfinite(ts) and ts > 0):
        raise InputError(f"margins: ts = {ts!r} s must be positive and finite")
    ins = tuple(input_names) if input_names is not None else tuple(f"u{i}" for i in range(P.ninputs))
    outs = tuple(sensor_names) if sensor_names is not None else tuple(f"y{i}" for i in range(P.noutputs))
    if len(ins) != P.ninputs or len(outs) != P.noutputs:
        raise InputError(f"margins: {len(ins)} input names for {P.ninputs} inputs, {len(outs)} sensor names for "
                         f"{P.noutputs} sensors")

    def channel(side: str, j: int, name: str) -> ChannelMargins:
        loop = break_loop(P, K, side, [j])
        d = delay_margin(loop, max_delay)
        return ChannelMargins(name, gain_margins(loop, gain_bound, scan, tol),
                              phase_margin(loop, 2 * scan, tol) if phases else math.nan, d, d * ts,
                              disk_margin(loop, frequencies))

    whole = break_loop(P, K, "input", range(P.ninputs))
    rho = float(np.max(np.abs(closed_multipliers(whole, 1.0))))
    return LoopMargins(
        inputs=tuple(channel("input", j, nm) for j, nm in enumerate(ins)),
        sensors=tuple(channel("sensor", j, nm) for j, nm in enumerate(outs)) if sensors else (),
        input_disk=disk_margin(whole, frequencies), spectral_radius=rho, h=P.h, ts=float(ts))
