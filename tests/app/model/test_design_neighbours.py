"""The designs one control step away (app.model.neighbours), against what the controls' callbacks build.

A weight step is checked by its shown values (10 ** position in the slider's unit, every other
slider and field unchanged), not by the function the module itself calls; the GPS step by the
sensors panel's rounding of the slider's float.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from app.model.neighbours import SLIDERS, design_neighbours, gps_neighbours, moved_slider, weight_neighbours
from app.model.state import Settings
from app.model.weight_sliders import LOG_STEP, shown_value, slider_exponent, with_slider
from app.session.sensors_panel import position_period_of
from core.rotorcraft.presets import load_weights, preset_names


@pytest.fixture(scope="module")
def design():
    return Settings.initial().design


def _step(design, spec, position):
    """The design after the browser's slider sent ``position`` (a float just off the grid, as a browser's)."""
    return dataclasses.replace(design, weights=with_slider(spec, design.weights, position + 3e-14))


@pytest.mark.parametrize("spec", SLIDERS, ids=lambda s: s.label)
def test_the_weight_slider_moved_last_gives_its_two_steps(design, spec):
    e0 = slider_exponent(spec, design.weights)
    here = min(max(e0 + LOG_STEP, spec.lo + 2 * LOG_STEP), spec.hi - 2 * LOG_STEP)
    before = _step(design, spec, here - LOG_STEP)
    after = _step(before, spec, here)
    assert moved_slider(after, before) == spec
    near = weight_neighbours(after, before)
    assert len(near) == 2
    for n, pos in zip(near, (here - LOG_STEP, here + LOG_STEP)):
        assert dataclasses.replace(n, weights=after.weights) == after  # only the weights differ
        want = 0.0 if spec.zero_at_min and pos <= spec.lo + 1e-9 else 10.0**pos
        assert math.isclose(shown_value(spec, n.weights), want, rel_tol=1e-12)
        for other in SLIDERS:
            if other.field != spec.field or set(other.channels) & set(spec.channels) == set():
                assert shown_value(other, n.weights) == shown_value(other, after.weights), other.label
        for f in dataclasses.fields(n.weights):
            if f.name != spec.field:
                assert getattr(n.weights, f.name) == getattr(after.weights, f.name)
        # what the panel's callback builds from the browser's float for that step
        assert n == _step(after, spec, pos)
    assert near[0] == before  # one step back is the design shown before
    assert design_neighbours(after, before) == gps_neighbours(after) + near


@pytest.mark.parametrize("end", ["lo", "hi"])
def test_at_a_slider_end_there_is_one_step(design, end):
    spec = next(s for s in SLIDERS if s.field == "state" and s.channels == (6, 7, 8))
    edge = getattr(spec, end)
    inner = edge + (LOG_STEP if end == "lo" else -LOG_STEP)
    before = _step(design, spec, inner)
    after = _step(before, spec, edge)
    near = weight_neighbours(after, before)
    assert near == (before,)


def test_no_weight_steps_unless_one_slider_alone_moved(design):
    a, b = SLIDERS[0], SLIDERS[5]
    one = _step(design, a, slider_exponent(a, design.weights) + LOG_STEP)
    two = _step(one, b, slider_exponent(b, one.weights) + LOG_STEP)
    assert weight_neighbours(two, design) == ()  # two sliders
    assert weight_neighbours(one, None) == () and weight_neighbours(one, one) == ()
    gps = dataclasses.replace(one, position_period=round(2 * one.base_period, 12))
    assert weight_neighbours(gps, design) == ()  # the weights and the GPS period changed
    others = [n for n in preset_names() if load_weights(n) != design.weights]
    assert others
    preset = dataclasses.replace(design, weights=load_weights(others[0]))
    assert weight_neighbours(preset, design) == ()  # a preset changes many groups (or a field no slider shows)
    # a typed value off the slider's grid is a box edit, not a slider step
    spec = SLIDERS[0]
    typed = dataclasses.replace(design, weights=dataclasses.replace(
        design.weights, state=tuple(v * 1.0123 if i in spec.channels else v
                                    for i, v in enumerate(design.weights.vector("state", 12)))))
    assert weight_neighbours(typed, design) == ()


def test_the_gps_steps_are_what_the_slider_asks_for(design):
    base = design.base_period
    near = gps_neighbours(design)
    assert [n.position_period for n in near] == [position_period_of(design.position_period + k * base + 1e-12, base)
                                                 for k in (-1, 1, -2, 2)]
    assert [dataclasses.replace(n, position_period=design.position_period) for n in near] == [design] * 4
    # at the slider's ends: what is left
    one = dataclasses.replace(design, position_period=base)
    assert [n.position_period for n in gps_neighbours(one)] == [round(2 * base, 12), round(3 * base, 12)]


def test_the_integrator_slider_steps_to_and_from_off(design):
    """The integrator weight's leftmost position is 0 (off): a step from off to the first value gives off and
    the next value; a step down to off gives the first value only (nothing left of off)."""
    spec = next(s for s in SLIDERS if s.zero_at_min)
    off = _step(design, spec, spec.lo)
    assert shown_value(spec, off.weights) == 0.0
    first = _step(off, spec, spec.lo + LOG_STEP)
    near = weight_neighbours(first, off)
    assert near[0] == off
    assert [shown_value(spec, n.weights) for n in near][1] == pytest.approx(10.0 ** (spec.lo + 2 * LOG_STEP), rel=1e-12)
    assert weight_neighbours(off, first) == (first,)
