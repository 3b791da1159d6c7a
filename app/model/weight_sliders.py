"""The weight sliders' arithmetic, without the GUI: which H2Weights channels each slider sets, its log
track, the units shown, and the weights a slider position, a typed value or a per-channel vector gives.

:data:`GROUPS` lists the sliders of the Design tab (app.session.weights_panel builds them). A slider's
position is log10 of the value on a grid of LOG_STEP, in the shown unit (:data:`SHOWN_FACTOR`: SI,
degrees for angles); :func:`with_slider` and :func:`with_value` give the weights and refuse what the
control does not offer, naming the value and the range. The dashboard's worker uses the same functions
to design ahead the next step of a slider (app.model.neighbours), so both build equal designs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.model.state import box_number
from app.model.typed_number import number_text, typed_float, unit_of
from core.errors import InputError, fmt
from core.multirate.structure import H2Weights
from core.rotorcraft.presets import CHANNELS, WEIGHT_RANGES

DEG = 180.0 / math.pi
#: per-channel factor SI -> shown unit of each field (1 where the shown unit is SI)
_ERR = (1, 1, 1, DEG, DEG, DEG, 1, 1, 1, DEG, DEG, DEG)  # v m/s, omega deg/s, p m, lambda deg
SHOWN_FACTOR = {
    "state": (1.0,) * 12,
    "integrator": (1.0,) * 4,
    "input_rate": (1.0,) * 4,
    "process_noise": _ERR,
    "measurement_noise_std": _ERR,
    "regulated_noise_std": (1.0, 1.0, 1.0, DEG),
    "integrator_noise": (DEG,) * 4,
    "increment_noise_std": _ERR,
}
UNITS = {
    "state": "1/(SI unit of the channel): v_e s/m, omega_e s/rad, p_e 1/m, lambda_e 1/rad",
    "integrator": "1/rad per actuator",
    "input_rate": "1/rad per actuator",
    "process_noise": "per tick: v m/s, omega deg/s, p m, lambda deg",
    "measurement_noise_std": "v m/s, omega deg/s, p m, lambda deg",
    "regulated_noise_std": "p m x3, psi deg",
    "integrator_noise": "deg per tick, per actuator",
    "increment_noise_std": "v m/s, omega deg/s, p m, lambda deg",
}
LOG_STEP = 0.05


@dataclass(frozen=True)
class WeightSlider:
    """One slider and its number box: ``field``'s entries ``channels`` set together, to 10**(the
    slider's position) or to the box's value, in the shown unit."""

    label: str  # the slider's
    box: str  # the number box's: the quantity with its unit
    field: str
    channels: tuple[int, ...]
    lo: float  # log10 of the smallest value offered
    hi: float  # log10 of the largest
    zero_at_min: bool = False  # the leftmost position means 0 (off), for weights that may vanish
    hint: str = ""

    @property
    def value_range(self) -> tuple[float, float]:
        """The slider's range in the shown unit (a weight that may be off takes 0 as well)."""
        return 10.0**self.lo, 10.0**self.hi

    @property
    def box_step(self) -> float:
        """The box's up/down step: the smallest value offered, 1e-3 for a noise level (as the Sensors tab)."""
        return 1e-3 if self.field == "measurement_noise_std" else 10.0**self.lo


def _ch(a: int, b: int) -> tuple[int, ...]:
    return tuple(range(a, b))


GROUPS: tuple[tuple[str, tuple[WeightSlider, ...]], ...] = (
    ("Tracking weights (z on the error state)", (
        WeightSlider("position weight p_e [1/m]", "p_e weight [1/m]", "state", _ch(6, 9), -2.0, 3.0),
        WeightSlider("velocity weight v_e [s/m]", "v_e weight [s/m]", "state", _ch(0, 3), -2.0, 3.0),
        WeightSlider("attitude weight lambda_e [1/rad]", "lambda_e weight [1/rad]", "state", _ch(9, 12), -2.0, 3.0),
        WeightSlider("angular-rate weight omega_e [s/rad]", "omega_e weight [s/rad]", "state", _ch(3, 6), -2.0, 3.0),
    )),
    ("Input-increment weight per actuator [1/rad]", (
        WeightSlider("collective theta_0", "theta_0 weight [1/rad]", "input_rate", (0,), 0.0, 4.0,
                     hint="small: fast, aggressive inputs (the truth model may saturate); large: gentle"),
        WeightSlider("longitudinal cyclic theta_1s", "theta_1s weight [1/rad]", "input_rate", (1,), 0.0, 4.0),
        WeightSlider("lateral cyclic theta_1c", "theta_1c weight [1/rad]", "input_rate", (2,), 0.0, 4.0),
        WeightSlider("tail collective theta_0t", "theta_0t weight [1/rad]", "input_rate", (3,), 0.0, 4.0),
    )),
    ("Integrator weight [1/rad]", (
        WeightSlider("integrator weight", "integrator weight [1/rad]", "integrator", _ch(0, 4), -4.0, 2.0,
                     zero_at_min=True, hint="z weight on the held input x^I; leftmost = 0 (off)"),
    )),
    ("Design noise levels (Sensors tab units)", (
        WeightSlider("noise v [m/s] (design)", "design noise v [m/s]", "measurement_noise_std", _ch(0, 3), -4.0, 1.0),
        WeightSlider("noise omega [deg/s] (design)", "design noise omega [deg/s]", "measurement_noise_std",
                     _ch(3, 6), -4.0, 1.0),
        WeightSlider("noise p [m] (design)", "design noise p [m]", "measurement_noise_std", _ch(6, 9), -4.0, 1.0),
        WeightSlider("noise lambda [deg] (design)", "design noise lambda [deg]", "measurement_noise_std",
                     _ch(9, 12), -4.0, 1.0),
        WeightSlider("integrator noise [deg/tick]", "design integrator noise [deg/tick]", "integrator_noise",
                     _ch(0, 4), -5.0, 1.0, hint="the random-walk input disturbance the filter assumes"),
    )),
)


def parse_floats(what: str, text: str, lo: int, hi: int) -> tuple[float, ...]:
    """Comma-separated finite numbers, ``lo`` to ``hi`` of them; InputError naming the text otherwise."""
    try:
        vals = tuple(float(v) for v in str(text).replace(";", ",").split(",") if v.strip())
    except ValueError:
        raise InputError(f"{what} = {text!r} is not a comma-separated list of numbers") from None
    if not lo <= len(vals) <= hi or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{what} = {text!r}: give {lo} to {hi} finite numbers")
    return vals


def _vector(weights: H2Weights, name: str) -> np.ndarray:
    return weights.vector(name, CHANNELS[name])


def shown_value(spec: WeightSlider, weights: H2Weights) -> float:
    """The group's value in the shown unit (its first channel's, exactly)."""
    c = spec.channels[0]
    return float(_vector(weights, spec.field)[c]) * SHOWN_FACTOR[spec.field][c]


def slider_exponent(spec: WeightSlider, weights: H2Weights) -> float:
    """The slider position that shows ``weights`` (log10 of the group's value, on the LOG_STEP grid,
    clipped to the range; the leftmost for 0)."""
    v = shown_value(spec, weights)
    if v <= 0:
        return spec.lo
    e = round(math.log10(v) / LOG_STEP) * LOG_STEP
    return float(np.clip(round(e, 6), spec.lo, spec.hi))


def box_value(spec: WeightSlider, weights: H2Weights) -> float:
    """The number box's value: the group's value in the shown unit, as a box shows it (0 when off)."""
    return box_number(shown_value(spec, weights))


def _number(what: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{what} = {fmt(value)} is not a finite number")
    return float(value)


def _with_shown(spec: WeightSlider, weights: H2Weights, shown: float) -> H2Weights:
    v = _vector(weights, spec.field).copy()
    for c in spec.channels:
        v[c] = shown / SHOWN_FACTOR[spec.field][c]
    new = tuple(float(x) for x in v)
    return dataclasses.replace(weights, **{spec.field: new[0] if len(set(new)) == 1 else new})


def with_slider(spec: WeightSlider, weights: H2Weights, exponent: Any) -> H2Weights:
    """``weights`` with the group's channels set to the slider's value (InputError outside its range).
    The position is taken on the slider's grid (what the browser's slider offers)."""
    e = _number(spec.label, exponent)
    if not spec.lo - 1e-9 <= e <= spec.hi + 1e-9:
        raise InputError(f"{spec.label}: slider position {fmt(exponent)} is outside [{spec.lo:g}, {spec.hi:g}]")
    e = float(np.clip(round(round(e / LOG_STEP) * LOG_STEP, 6), spec.lo, spec.hi))
    return _with_shown(spec, weights, 0.0 if spec.zero_at_min and e <= spec.lo else 10.0**e)


def with_value(spec: WeightSlider, weights: H2Weights, value: Any, typed: str | None = None) -> H2Weights:
    """``weights`` with the group's channels set to ``value``, typed in the box's unit: within the
    slider's range, or 0 for a weight that may be off; InputError naming the value (``typed``, the text
    as typed, when given) and the range in the box's unit."""
    v = _number(spec.box, value)
    lo, hi = spec.value_range
    if spec.zero_at_min and v == 0:
        return _with_shown(spec, weights, 0.0)
    if not lo * (1 - 1e-12) <= v <= hi * (1 + 1e-12):
        off = "0 (off) or a value in " if spec.zero_at_min else "a value in "
        why = "is negative" if v < 0 else ("is below" if v < lo else "is above") + " the slider's range"
        shown = fmt(value) if typed is None else typed.strip()
        raise InputError(f"{spec.box} = {shown} {why}: give {off}[{lo:g}, {hi:g}] {unit_of(spec.box)}")
    return _with_shown(spec, weights, v)


def with_typed(spec: WeightSlider, weights: H2Weights, text: Any) -> H2Weights:
    """``weights`` with the group's channels set to the number typed in the box (its text, as shown:
    "1e9" is 1e9, refused by name); :func:`with_value`'s checks."""
    return with_value(spec, weights, typed_float(spec.box, text), typed=str(text))


def box_text(spec: WeightSlider, weights: H2Weights) -> str:
    """The number box's text: the group's value in the shown unit (0 when off)."""
    return number_text(shown_value(spec, weights))


def changed_groups(new: H2Weights, old: H2Weights) -> list[str]:
    """What differs from ``old`` to ``new`` in the Design tab's words: a group whose every slider changed by
    its title (a preset, a scaled vector: "Input-increment weight per actuator [1/rad]"); else each slider
    whose channels changed, "<slider label> <old> -> <new>" (in its unit); then each H2Weights field changed
    outside the sliders' channels ("weight <field>")."""
    out: list[str] = []
    covered: set[tuple[str, int]] = set()
    for title, specs in GROUPS:
        moved = []
        for spec in specs:
            covered.update((spec.field, c) for c in spec.channels)
            a, b = _vector(old, spec.field)[list(spec.channels)], _vector(new, spec.field)[list(spec.channels)]
            if not np.array_equal(a, b):
                moved.append(f"{spec.label} {box_text(spec, old)} -> {box_text(spec, new)}")
        out.extend([title] if len(specs) > 1 and len(moved) == len(specs) else moved)
    for f in dataclasses.fields(H2Weights):
        a, b = _vector(old, f.name), _vector(new, f.name)
        rest = [c for c in range(len(a)) if (f.name, c) not in covered]
        if rest and not np.array_equal(a[rest], b[rest]):
            out.append(f"weight {f.name}")
    return out


def vector_text(weights: H2Weights, name: str) -> str:
    """The advanced box's text of field ``name`` in the shown units (one number when all agree)."""
    v = _vector(weights, name) * np.asarray(SHOWN_FACTOR[name])
    v = tuple(float(f"{x:.6g}") for x in v)
    return ", ".join(f"{x:g}" for x in (v[:1] if len(set(v)) == 1 else v))


def with_vector(weights: H2Weights, name: str, text: str) -> H2Weights:
    """``weights`` with field ``name`` from the advanced box's text (shown units, 1 or n entries)."""
    n = CHANNELS[name]
    vals = parse_floats(f"weight {name}", text, 1, n)
    if len(vals) not in (1, n):
        raise InputError(f"weight {name} = {text!r}: give 1 value or {n} (one per channel), not {len(vals)}")
    shown = np.full(n, vals[0]) if len(vals) == 1 else np.asarray(vals)
    lo, hi = WEIGHT_RANGES[name]
    for c, (v, f) in enumerate(zip(shown, SHOWN_FACTOR[name])):
        if not lo * f * (1 - 1e-12) <= v <= hi * f * (1 + 1e-12):  # core's range, in this box's unit
            where = f"weight {name}" if len(vals) == 1 else f"weight {name}[{c}]"
            raise InputError(f"{where} = {float(v):g} is outside the allowed range [{lo * f:.6g}, {hi * f:.6g}]")
    si = tuple(float(np.clip(x, lo, hi)) for x in shown / np.asarray(SHOWN_FACTOR[name]))
    return dataclasses.replace(weights, **{name: si[0] if len(set(si)) == 1 else si})
