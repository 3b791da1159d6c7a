"""Frequency responses of a periodic feedback loop broken at a set of channels (core.periodic.margins.break_loop).

Broken at some channels (all plant inputs: the loop at the plant input; all controller inputs: at the plant
output) and lifted over its period h, the loop is the LTI system w -> v with transfer
G(z) = D_v + C_v (zI - Phi)^{-1} B_w (w, v in R^{q h}: q channels per tick, tick-major), and the nominal loop is
w = v (positive feedback, as core.periodic.systems.lft). At z = e^{j theta}, theta = omega h t_s in [0, pi]:

- the return ratio's singular values, sigma_i(G);
- the sensitivity S = (I - G)^{-1} (w = S d for a disturbance d added at the break, v = w - d);
- the complementary sensitivity T = S - I = G S (v = T d).

The lifted response is that of an h-periodic system: its frequency omega is the lifted one, below the Nyquist
frequency pi / (h t_s) of the period, and each lifted channel is a tick's sample, so a peak of sigma_max(S) bounds
the gain from any h-periodic pattern of disturbances at that frequency (the harmonic transfer function's
bound). Where the method is weak: a grid of frequencies can step over a sharp peak (the disk margin's search in
core.periodic.margins refines its one peak; here the curves are sampled only); the solve per frequency is
accurate while zI - Phi is far from singular, i.e. away from an undamped open-loop multiplier on the circle.
"""

from __future__ import annotations

import math

import numpy as np

from core.errors import InputError
from core.periodic.margins import BrokenLoop

__all__ = ["loop_response", "frequency_grid"]


def frequency_grid(h: int, ts: float, points: int = 200) -> np.ndarray:
    """``points`` frequencies [rad/s], log-spaced from 1e-3 of the period's Nyquist frequency pi / (h t_s) to
    it (the lifted loop's whole band)."""
    if not (isinstance(points, int) and 2 <= points <= 10_000):
        raise InputError(f"frequency grid: points = {points!r} must be an integer in [2, 10000]")
    top = math.pi / (h * ts)
    return np.logspace(math.log10(top) - 3.0, math.log10(top), points)


def loop_response(loop: BrokenLoop, omegas: np.ndarray, ts: float) -> dict[str, np.ndarray]:
    """At each frequency of ``omegas`` [rad/s] (the tick ``ts`` [s], z = e^{j omega h ts}): ``sigma`` (F, q h)
    the singular values of G, largest first; ``S_max``, ``T_max`` (F,) the largest singular values of the
    sensitivity and the complementary sensitivity (module docstring); ``G`` (F, q h, q h) the response itself."""
    w = np.asarray(omegas, dtype=float)
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InputError("loop response: the frequencies must be finite and >= 0 rad/s")
    z = np.exp(1j * w * loop.h * ts)
    N = loop.Phi.shape[0]
    G = loop.Cv @ np.linalg.solve(z[:, None, None] * np.eye(N) - loop.Phi,
                                  np.broadcast_to(loop.Bw, (z.size, *loop.Bw.shape))) + loop.Dv
    eye = np.eye(G.shape[1])
    S = np.linalg.inv(eye - G)
    T = S - eye
    return {"omega": w, "G": G, "sigma": np.linalg.svd(G, compute_uv=False),
            "S_max": np.linalg.svd(S, compute_uv=False)[:, 0], "T_max": np.linalg.svd(T, compute_uv=False)[:, 0]}
