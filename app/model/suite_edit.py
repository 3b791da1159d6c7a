"""The Sensors tab's edits of a design's sensor suite: one sensor's or one actuator's period, the base tick.

The dashboard designs with the helicopter's suite (core.rotorcraft.sensors: the sensors ``velocity``,
``gyro``, ``gps`` and ``attitude``, one per noise group of app.model.state.NOISE_FIELDS, and the four
inputs as actuators). Each row of the Sensors tab sets one period, a whole number of base ticks from 1 to
LIMITS["position_ticks"][1]. The design that such an edit makes (:func:`with_channel_period`) is built
here, once, for the panel's callback and for the designs made ahead (app.model.neighbours), so both are
equal field for field and the worker's cache, keyed by the design, finds them.

A design whose suite is the paper's with only its GPS moved is kept in the form the GPS slider always
made, ``suite=None`` with its ``position_period`` (:func:`normalised`): the designs, caches and session
files of the GPS period are those of before sensor rows existed. Any other period makes the suite
explicit (core.rotorcraft.family.DesignConfig.suite).

The schedule's period h (the lcm of every period in ticks) sets the size of each design. The tab holds
it to :data:`MAX_H_TICKS` base ticks, as the GPS slider's own range, with an InputError naming the
periods and the limit.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from app.model.limits import LIMITS
from core.errors import InputError, fmt
from core.fleet.registry import vehicle_of
from core.limits import period_ticks
from core.multirate.suite import Actuator, Sensor, SensorSuite
from core.rotorcraft.sensors import MEASURED, paper_suite, position_sensor
from core.studies.suites import with_sensor_period

__all__ = ["MAX_H_TICKS", "rows", "period_of", "channel_period", "with_channel_period", "with_base_tick",
           "normalised", "twin_of", "slower_rows", "row_label", "moved_channel", "gps_row", "with_loaded_suite",
           "BASE_TICKS"]

#: the base ticks the tab offers [s]
BASE_TICKS = (0.01, 0.02, 0.04)
#: the longest period of one row and of the whole schedule on this tab [base ticks]
MAX_H_TICKS = int(LIMITS["position_ticks"][1])


def _helicopter(design: Any) -> bool:
    return vehicle_of(design).name == "xcell60"


def rows(design: Any) -> tuple[tuple[str, str], ...]:
    """The tab's rows for ``design``: ("sensor", name) per sensor of its suite, in the suite's order, then
    ("actuator", input) per input of its vehicle (core.fleet.registry)."""
    inputs = vehicle_of(design).inputs
    return tuple(("sensor", s.name) for s in design.sensor_suite.sensors) + tuple(("actuator", u) for u in inputs)


def row_label(kind: str, name: str) -> str:
    """A row's period label: "GPS period [s]" for the GPS (the dashboard's first slider keeps its name),
    "<sensor> period [s]", "<input> update period [s]"."""
    if kind == "sensor":
        return "GPS period [s]" if name == "gps" else f"{name} period [s]"
    return f"{name} update period [s]"


def period_of(value: Any, base: float, what: str = "GPS period") -> float:
    """The period a row's slider ``value`` [s] asks for: a whole number of base ticks within
    LIMITS["position_ticks"], rounded to 12 decimals; InputError naming the value and the limit otherwise,
    in the command line's words (core.limits.period_ticks)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{what} = {fmt(value)} s is not a finite number")
    ticks = period_ticks(float(value), base, LIMITS["position_ticks"], what)
    return round(ticks * base, 12)


def _actuator(suite: SensorSuite, name: str) -> Actuator | None:
    for a in suite.actuators:
        if name in a.channels:
            return a
    return None


def channel_period(design: Any, kind: str, name: str) -> float:
    """The period [s] of row (``kind``, ``name``) in ``design``: a sensor's, or an input's (the base tick
    when no actuator slows it)."""
    suite = design.sensor_suite
    if kind == "sensor":
        return suite.sensor(name).period
    a = _actuator(suite, name)
    return design.base_period if a is None else a.period


def normalised(design: Any) -> Any:
    """``design`` with ``suite=None`` when its suite is the paper's at its GPS period and base tick (module
    docstring), else unchanged: the helicopter's form (another vehicle's design always holds its suite)."""
    if (_helicopter(design) and design.suite is not None
            and design.suite == paper_suite(design.position_period, design.base_period)):
        return dataclasses.replace(design, suite=None)
    return design


def twin_of(design: Any) -> Any:
    """The single-rate twin of ``design`` (core.rotorcraft.family.DesignConfig.single_rate: every sensor and
    actuator at the base tick) in the tab's form: an actuator at the base tick is no actuator, and the paper's
    suite is ``suite=None`` (:func:`normalised`). Every period row of the tab has the one twin of its tick,
    so a period step designs no twin of its own."""
    twin = design.single_rate()
    if twin.suite is not None:
        twin = dataclasses.replace(twin, suite=dataclasses.replace(twin.suite, actuators=()))
    return normalised(twin)


def _check_h(suite: SensorSuite) -> SensorSuite:
    if suite.h > MAX_H_TICKS:
        periods = sorted({round(s.period / suite.base_period) for s in suite.sensors + suite.actuators})
        raise InputError(f"the periods of {periods} base ticks give a schedule period h = lcm = {suite.h} ticks; "
                         f"this dashboard designs up to h = {MAX_H_TICKS} ticks: choose periods with a smaller "
                         "common multiple")
    return suite


def with_channel_period(design: Any, kind: str, name: str, value: Any) -> Any:
    """The design after row (``kind``, ``name``)'s slider asked for ``value`` [s] (:func:`period_of`): the GPS
    moved as the GPS slider moves it (``position_period``), another sensor by its suite's period (its phase
    taken modulo the new period, core.studies.suites.with_sensor_period), an input by an actuator updating it
    every that period (none at the base tick). InputError for a row the design lacks, a value off the tick
    grid or outside the range, or an h above :data:`MAX_H_TICKS`."""
    base = design.base_period
    suite = design.sensor_suite
    if kind == "sensor":
        names = [s.name for s in suite.sensors]
        if name not in names:
            raise InputError(f"sensor {name!r} is not one of this design's sensors ({', '.join(names)})")
        what = row_label(kind, name)[: -len(" [s]")]
        period = period_of(value, base, what)
        if name == position_sensor(suite).name:
            out = design.with_position_period(period)
        else:
            out = dataclasses.replace(design, suite=with_sensor_period(suite, name, period))
    elif kind == "actuator":
        vehicle = vehicle_of(design)
        inputs = vehicle.inputs
        if name not in inputs:
            raise InputError(f"input {name!r} is not one of the {vehicle.title}'s inputs ({', '.join(inputs)})")
        period = period_of(value, base, row_label(kind, name)[: -len(" [s]")])
        # the input leaves its actuator (one driving others keeps them) and gets its own, none at the base tick
        acts = [dataclasses.replace(a, channels=rest) for a in suite.actuators
                for rest in (tuple(c for c in a.channels if c != name),) if rest]
        if period != base:
            acts.append(Actuator(name, (), period))
        acts.sort(key=lambda a: inputs.index(a.channels[0]))  # in the inputs' order, as the rows show them
        out = dataclasses.replace(design, suite=dataclasses.replace(suite, actuators=tuple(acts)))
    else:
        raise InputError(f"row kind {kind!r} is neither sensor nor actuator")
    _check_h(out.sensor_suite)
    return normalised(out)


def with_base_tick(design: Any, base: float) -> Any:
    """``design`` at the base tick ``base`` [s]: a channel sampled at every tick stays so, every other
    period is kept as near as a whole number of the new ticks allows, within 1 to
    LIMITS["position_ticks"][1] ticks (phases modulo the new periods); InputError for an h above
    :data:`MAX_H_TICKS`."""
    lo, hi = LIMITS["position_ticks"]
    old = design.base_period
    if not _helicopter(design) and base != old:
        raise InputError(f"base tick {base:g} s: the {vehicle_of(design).title}'s flight steps its motors every "
                         f"{old:g} s, so its base tick stays {old:g} s")
    if not _helicopter(design):
        return design

    def moved(period: float) -> float:
        if abs(period - old) <= 1e-12:
            return base
        return round(min(max(round(period / base), lo), hi) * base, 12)

    # the GPS as the slider always moved it: its period in seconds, kept as near as the new ticks allow
    gps = round(min(max(round(design.position_period / base), lo), hi) * base, 12)
    if design.suite is None:
        return dataclasses.replace(design, base_period=base, position_period=gps)
    s = design.suite

    gps_name = position_sensor(s).name
    periods = [gps if x.name == gps_name else moved(x.period) for x in s.sensors]
    sensors = tuple(Sensor(x.name, x.channels, T, x.noise, x.phase % round(T / base)) for x, T in zip(s.sensors, periods))
    acts = tuple(Actuator(a.name, a.channels, moved(a.period), a.phase % round(moved(a.period) / base)) for a in s.actuators
                 if moved(a.period) != base)
    suite = _check_h(SensorSuite(base, sensors, acts))
    return normalised(dataclasses.replace(design, base_period=base, position_period=gps, suite=suite))


def gps_row(design: Any) -> tuple[str, str]:
    """The row of ``design``'s GPS, the sensor measuring the position (core.rotorcraft.sensors.position_sensor):
    its period is the design's ``position_period``, the one the dashboard is about."""
    return ("sensor", position_sensor(design.sensor_suite).name)


def with_loaded_suite(design: Any, suite: SensorSuite, source: str) -> Any:
    """``design`` sampled by ``suite`` (a file the user loaded, core.multirate.suite.SensorSuite.from_toml): its
    base tick and GPS period the suite's, the suite as given (or ``suite=None`` when it is the paper's,
    :func:`normalised`). InputError naming ``source`` for a suite that does not fit the helicopter's channels,
    a base tick the tab does not offer, or a period or h above :data:`MAX_H_TICKS` base ticks."""
    vehicle = vehicle_of(design)
    try:
        suite.check(MEASURED, vehicle.inputs)
        if not _helicopter(design):
            if suite.base_period != design.base_period:
                raise InputError(f"base_period = {suite.base_period:g} s: the {vehicle.title} flies at a "
                                 f"{design.base_period:g} s base tick")
            return dataclasses.replace(design, suite=_check_h(suite))
        if suite.base_period not in BASE_TICKS:
            raise InputError(f"base_period = {suite.base_period:g} s is not one of this dashboard's base ticks "
                             f"({', '.join(f'{t:g}' for t in BASE_TICKS)} s)")
        _check_h(suite)
        return normalised(dataclasses.replace(design, suite=suite, base_period=suite.base_period,
                                              position_period=position_sensor(suite).period))
    except InputError as exc:
        raise InputError(f"sensor suite {source}: {exc}") from None


def slower_rows(design: Any) -> str:
    """The rows besides the GPS that are slower than the base tick, in a few words ("attitude 0.1 s,
    theta_0t 0.04 s"); "" when every other channel runs at the base tick (the paper's suite)."""
    gps = gps_row(design)
    return ", ".join(f"{name} {channel_period(design, kind, name):g} s" for kind, name in rows(design)
                     if (kind, name) != gps and channel_period(design, kind, name) != design.base_period)


def moved_channel(design: Any, previous: Any) -> tuple[str, str] | None:
    """The row (kind, name) whose period alone differs between ``previous`` and ``design`` (same tick, weights,
    grid, ...), or None (nothing moved, or more than one thing)."""
    if previous is None or design == previous or design.base_period != previous.base_period:
        return None
    moved = [(k, n) for k, n in rows(design) if channel_period(design, k, n) != channel_period(previous, k, n)]
    if len(moved) != 1 or rows(design) != rows(previous):
        return None
    kind, name = moved[0]
    try:
        if with_channel_period(previous, kind, name, channel_period(design, kind, name)) != design:
            return None  # something else changed too
    except InputError:
        return None
    return moved[0]
