"""The designs one step of a design control away from a design: what the dispatcher designs ahead.

While idle, the background worker (app.runtime.worker) designs the families that the next step of
a slider would ask for, so that such a step flies a design already made. Which steps:

- the GPS-period slider, one and two base ticks either side (:func:`gps_neighbours`), always: it
  is the slider the dashboard is about;
- the weight slider the user moved last, one slider step either side (:func:`weight_neighbours`):
  the next step is most likely on the slider just used. "Last moved" is read from the two
  designs, the one shown and the one before it: exactly one weight group differs.

Each design here equals, field for field, the one the control's callback builds for that step
(the same functions and rounding: app.session.sensors_panel.position_period_of,
app.session.weight_sliders.with_slider), so the worker's cache, keyed by the design, finds it.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

from app.session.state import LIMITS
from app.session.weight_sliders import GROUPS, LOG_STEP, WeightSlider, slider_exponent, with_slider
from core.errors import InputError

__all__ = ["gps_neighbours", "weight_neighbours", "design_neighbours"]

#: every weight slider, in the Design tab's order
SLIDERS: tuple[WeightSlider, ...] = tuple(spec for _title, specs in GROUPS for spec in specs)


@functools.lru_cache(maxsize=64)  # the dispatcher asks on every idle round, for each session's design
def gps_neighbours(design: Any) -> tuple[Any, ...]:
    """The designs one and two GPS-period slider steps either side of ``design``, the nearer first (the
    slider steps by the base tick; each period rounded as app.session.sensors_panel.position_period_of
    rounds the slider's), within LIMITS["position_ticks"] and the design limits. Two: after a step, the
    next one's design is already made while the worker designs the one after it."""
    base = design.base_period
    ticks = round(design.position_period / base)
    lo, hi = LIMITS["position_ticks"]
    out = []
    for k in (ticks - 1, ticks + 1, ticks - 2, ticks + 2):
        if lo <= k <= hi:
            try:
                out.append(dataclasses.replace(design, position_period=round(k * base, 12)))
            except InputError:  # past the design limits (core.limits): no design to make ahead
                pass
    return tuple(out)


def moved_slider(design: Any, previous: Any) -> WeightSlider | None:
    """The weight slider whose position differs between ``previous`` and ``design``, when it is the only
    difference between the two (no other slider, weight or design field changed); else None."""
    if previous is None or design == previous:
        return None
    if dataclasses.replace(previous, weights=design.weights) != design:
        return None  # something besides the weights changed: not a slider step
    moved = [spec for spec in SLIDERS
             if slider_exponent(spec, design.weights) != slider_exponent(spec, previous.weights)]
    if len(moved) != 1:
        return None
    spec = moved[0]
    # the rest of the weights unchanged: the slider alone moved (a preset or a typed vector changes more)
    if with_slider(spec, previous.weights, slider_exponent(spec, design.weights)) != design.weights:
        return None
    return spec


@functools.lru_cache(maxsize=64)
def weight_neighbours(design: Any, previous: Any) -> tuple[Any, ...]:
    """The designs one step either side of the weight slider that moved from ``previous`` to ``design``
    (:func:`moved_slider`), as app.session.weights_panel's callback builds them; () when no single slider
    moved. Positions past the slider's ends are left out."""
    spec = moved_slider(design, previous)
    if spec is None:
        return ()
    here = slider_exponent(spec, design.weights)
    out = []
    for step in (-LOG_STEP, LOG_STEP):
        try:
            out.append(dataclasses.replace(design, weights=with_slider(spec, design.weights, here + step)))
        except InputError:  # past the slider's end, or weights the design refuses: no design to make ahead
            pass
    return tuple(d for d in out if d != design)


def design_neighbours(design: Any, previous: Any = None) -> tuple[Any, ...]:
    """What to design ahead for ``design`` on screen, ``previous`` the design shown before it (or None):
    the GPS-period steps first, then the steps of the weight slider moved last."""
    return gps_neighbours(design) + weight_neighbours(design, previous)
