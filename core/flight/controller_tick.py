"""One tick of the gain-scheduled Eq. 23 controller on a measurement, compiled (paper Sec. V.D-E).

:func:`eq23_tick` is the controller part of a flight's tick: core.flight.loop.fly calls it on the
sensors' y_m, and benchmarks/bench_controller.py on recorded inputs, so the step the benchmark
times is the step the flights fly.
"""

from __future__ import annotations

import math

from core.jit import jit
from core.multirate.gain_scheduling import eq23_hold, eq23_update
from core.rotorcraft.error_space import gamma_from_error


@jit
def _copy(src, dst):
    """dst[:] = src by elements (an array slice assignment would compile numba's shape-error
    formatting, seconds of the cold start)."""
    for i in range(src.size):
        dst[i] = src[i]


@jit
def eq23_tick(first, j, y_m, fresh, C_er, phi_trim, theta_trim, v_trim, u_start,
              stacked, gz, g, gm, om, omega, alpha_lo, alpha_hi, u_lo, u_hi,
              xK, xD, xI, xY, e, held, xK1, xD1, xI1, u):
    """The controller's tick ``j = k mod h`` on the measured error coordinates ``y_m`` (12,).
    Returns alpha_k, the scheduling value of Eq. 28 from the held outputs; NaN when the attitude
    error is beyond Eq. 29's inverse (the vehicle departed), and then nothing else is updated.

    1. a channel that is not ``fresh`` (a position fix that did not arrive) reads its last sample,
       y_m[i] = x^D[i], so y^D = 0 there and the hold is unchanged (Eq. 23.2); y_m is overwritten;
    2. e = C_er y_m, the regulated outputs;
    3. when ``first``, the bumpless start (Eq. 26): x^K = 0, x^D = x^Y = y_m (and 0 for e), x^I = u_start;
    4. the hold (Eq. 23.5) into ``held``, alpha_k = gamma from it (Eq. 28, with the segment's trim
       phi, theta and v_C), clipped to [alpha_lo, alpha_hi] (the controller never extrapolates);
    5. Eq. 23.1-23.3 (core.multirate.gain_scheduling.eq23_update) with u_k clipped to [u_lo, u_hi].

    The per-tick arrays (``stacked``, ``gz``, ``g``, ``gm``, ``om``, ``omega``) and the limits are those
    of GainScheduledController.tick_arrays. Mutated in place: y_m, the controller state xK, xD, xI, xY,
    the scratch e, held, xK1, xD1, xI1, and u (the input u_k).
    """
    nym = y_m.size
    for i in range(nym):
        if not fresh[i]:
            y_m[i] = xD[i]
    for i in range(e.size):
        acc = 0.0
        for jj in range(nym):
            acc += C_er[i, jj] * y_m[jj]
        e[i] = acc
    if first:
        for i in range(xK.size):
            xK[i] = 0.0
        for i in range(nym):
            xD[i] = y_m[i]
            xY[i] = y_m[i]
        for i in range(e.size):
            xY[nym + i] = 0.0
        for i in range(xI.size):
            xI[i] = u_start[i]
    eq23_hold(g[j], y_m, e, xY, held)
    alpha = gamma_from_error(held, phi_trim, theta_trim, v_trim)
    if not math.isfinite(alpha):
        return alpha
    a = min(max(alpha, alpha_lo), alpha_hi)
    eq23_update(stacked[j], a, gz[j], gm[j], om[j], omega[j], xK, xD, xI, y_m, e, u_lo, u_hi, True,
                xK1, xD1, xI1, u)
    _copy(xK1, xK)
    _copy(xD1, xD)
    _copy(xI1, xI)
    _copy(held, xY)
    return alpha
