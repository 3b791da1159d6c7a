"""The sampling limits every front end shares: one table, enforced where a design is configured.

A design's work and memory grow with its period h (ticks per GPS period: every periodic matrix
has h copies, the Riccati recursions run h steps) times its grid points (one synthesis each).
:class:`core.rotorcraft.design.DesignConfig` checks :func:`check_sampling` on construction, so the
command line, campaign specs, session files and the dashboard all refuse the same designs, before
any computation, with the same message. The dashboard's controls offer a subset of these ranges.

What a design at the edge of the table costs is measured by ``benchmarks/bench_limits.py``
(recorded in ``benchmarks/results/limits.json``); 20 times the largest period, which this table
refuses, took minutes and several GB for one design.
"""

from __future__ import annotations

import math

from core.errors import InputError, fmt

__all__ = ["SAMPLING", "check_sampling", "check_grid_points", "period_ticks"]

#: name -> (lowest, highest); periods in seconds, the rest in ticks or points
SAMPLING = {
    "base_period": (0.005, 0.1),      # the base tick t_s [s]
    "position_ticks": (1, 500),       # the GPS period in base ticks (h of the design)
    "grid_points": (3, 64),           # flight-path angles of the design grid (the dashboard offers 40)
    "design_ticks": (3, 6000),        # grid points x ticks per period: the syntheses' total length
}

#: the relative tolerance to which a GPS period must be a whole number of base ticks
TICK_TOL = 1e-9


def check_sampling(position_period: float, base_period: float, where: str = "") -> int:
    """The GPS period in base ticks, h; InputError naming the value and the limit when the base tick
    is outside ``SAMPLING["base_period"]``, the GPS period is not a whole number of ticks, or h is
    outside ``SAMPLING["position_ticks"]``. Checked before the tick count is rounded, so that 1e308 s
    is refused by name instead of overflowing."""
    lo, hi = SAMPLING["base_period"]
    for name, v in (("base_period", base_period), ("position_period", position_period)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{where}{name} = {fmt(v)} s must be a finite number")
    if not lo <= base_period <= hi:
        raise InputError(f"{where}base_period = {fmt(base_period)} s is outside [{lo:g}, {hi:g}] s")
    return period_ticks(position_period, base_period, SAMPLING["position_ticks"], f"{where}position_period")


def period_ticks(period: float, base_period: float, ticks: tuple[float, float], what: str) -> int:
    """``period`` [s] in base ticks of ``base_period`` [s]: a whole number within ``ticks`` (lowest,
    highest); InputError otherwise, naming ``what``, the value and the tick: "... is not an integer
    multiple of the base tick of 0.02 s (1.5 ticks)". The one text of the command line and the
    dashboard (its GPS-period slider, with the dashboard's own tick range)."""
    klo, khi = ticks
    q = period / base_period if math.isfinite(period) else math.inf
    if not klo - 0.5 <= q <= khi + 0.5:
        raise InputError(f"{what} = {fmt(period)} s is outside {klo * base_period:g} to "
                         f"{khi * base_period:g} s: the limit is {klo} to {khi} base ticks of {base_period:g} s")
    k = round(q)
    if abs(q - k) > TICK_TOL * q:
        raise InputError(f"{what} = {fmt(period)} s is not an integer multiple of the base "
                         f"tick of {base_period:g} s ({q:.12g} ticks)")
    return int(k)


def check_grid_points(n_points: int, ticks: int, where: str = "") -> None:
    """Refuse a grid of more points than ``SAMPLING["grid_points"]`` allows, or a design whose grid
    points x ticks per period exceed ``SAMPLING["design_ticks"]``."""
    lo, hi = SAMPLING["grid_points"]
    if not lo <= n_points <= hi:
        raise InputError(f"{where}the alpha grid has {n_points} points; the limit is {lo} to {hi}")
    dlo, dhi = SAMPLING["design_ticks"]
    if n_points * ticks > dhi:
        raise InputError(f"{where}{n_points} grid points x {ticks} ticks per GPS period = {n_points * ticks} ticks "
                         f"of synthesis; the limit is {dhi}")
