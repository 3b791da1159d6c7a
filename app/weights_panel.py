"""The Design tab's H2 weights: grouped log-scale sliders with units, presets, reset, per-channel vectors.

The weights are :class:`core.multirate.H2Weights` on the helicopter's design plant G_a
(channel order in :data:`core.rotorcraft.presets.CHANNELS`): 12 error states
[v_e (m/s), omega_e (rad/s), p_e (m), lambda_e (rad)], 4 inputs [collective,
longitudinal cyclic, lateral cyclic, tail collective] (rad), 4 regulated [p_e (m), psi_e (rad)].

A slider moves one group of channels together, on a log10 scale (its value is the exponent;
the marks are labelled with the value itself). Weights are shown in SI units; every noise
level, here as on the Sensors tab, in m/s, deg/s, m and deg (one unit system: degrees at the
edge, radians inside). The advanced section keeps one text box per H2Weights field for a
per-channel vector, in the same units.

Values from the browser are checked twice: the guard (app/guard.py) lets only offered values
through, and the callbacks here build the weights through H2Weights' own validation.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from app.guard import md_text
from core.errors import InputError
from core.multirate import H2Weights
from core.rotorcraft.presets import CHANNELS, START_PRESET, load_weights, preset_matching, preset_names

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
    """One slider: ``field``'s entries ``channels`` set together to 10**value (shown unit)."""

    label: str
    field: str
    channels: tuple[int, ...]
    lo: float  # log10 of the smallest value offered
    hi: float  # log10 of the largest
    zero_at_min: bool = False  # the leftmost position means 0 (off), for weights that may vanish
    hint: str = ""


def _ch(a: int, b: int) -> tuple[int, ...]:
    return tuple(range(a, b))


GROUPS: tuple[tuple[str, tuple[WeightSlider, ...]], ...] = (
    ("Tracking weights (z on the error state)", (
        WeightSlider("position weight p_e [1/m]", "state", _ch(6, 9), -2.0, 3.0),
        WeightSlider("velocity weight v_e [s/m]", "state", _ch(0, 3), -2.0, 3.0),
        WeightSlider("attitude weight lambda_e [1/rad]", "state", _ch(9, 12), -2.0, 3.0),
        WeightSlider("angular-rate weight omega_e [s/rad]", "state", _ch(3, 6), -2.0, 3.0),
    )),
    ("Input-increment weight per actuator [1/rad]", (
        WeightSlider("collective theta_0", "input_rate", (0,), 0.0, 4.0,
                     hint="small: fast, aggressive inputs (the truth model may saturate); large: gentle"),
        WeightSlider("longitudinal cyclic theta_1s", "input_rate", (1,), 0.0, 4.0),
        WeightSlider("lateral cyclic theta_1c", "input_rate", (2,), 0.0, 4.0),
        WeightSlider("tail collective theta_0t", "input_rate", (3,), 0.0, 4.0),
    )),
    ("Integrator weight [1/rad]", (
        WeightSlider("integrator weight", "integrator", _ch(0, 4), -4.0, 2.0, zero_at_min=True,
                     hint="z weight on the held input x^I; leftmost = 0 (off)"),
    )),
    ("Design noise levels (Sensors tab units)", (
        WeightSlider("noise v [m/s] (design)", "measurement_noise_std", _ch(0, 3), -4.0, 1.0),
        WeightSlider("noise omega [deg/s] (design)", "measurement_noise_std", _ch(3, 6), -4.0, 1.0),
        WeightSlider("noise p [m] (design)", "measurement_noise_std", _ch(6, 9), -4.0, 1.0),
        WeightSlider("noise lambda [deg] (design)", "measurement_noise_std", _ch(9, 12), -4.0, 1.0),
        WeightSlider("integrator noise [deg/tick]", "integrator_noise", _ch(0, 4), -5.0, 1.0,
                     hint="the random-walk input disturbance the filter assumes"),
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


def slider_exponent(spec: WeightSlider, weights: H2Weights) -> float:
    """The slider position that shows ``weights`` (the group's first channel, clipped to the range)."""
    v = float(_vector(weights, spec.field)[spec.channels[0]]) * SHOWN_FACTOR[spec.field][spec.channels[0]]
    if v <= 0:
        return spec.lo
    e = round(math.log10(v) / LOG_STEP) * LOG_STEP
    return float(np.clip(round(e, 6), spec.lo, spec.hi))


def with_slider(spec: WeightSlider, weights: H2Weights, exponent: float) -> H2Weights:
    """``weights`` with the group's channels set to the slider's value (InputError outside its range)."""
    e = float(exponent)
    if not math.isfinite(e) or not spec.lo - 1e-9 <= e <= spec.hi + 1e-9:
        raise InputError(f"{spec.label}: log10 value {exponent!r} is outside [{spec.lo:g}, {spec.hi:g}]")
    shown = 0.0 if spec.zero_at_min and e <= spec.lo + 1e-9 else 10.0**e
    v = _vector(weights, spec.field).copy()
    for c in spec.channels:
        v[c] = shown / SHOWN_FACTOR[spec.field][c]
    new = tuple(float(x) for x in v)
    return dataclasses.replace(weights, **{spec.field: new[0] if len(set(new)) == 1 else new})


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
    si = tuple(float(x) for x in shown / np.asarray(SHOWN_FACTOR[name]))
    return dataclasses.replace(weights, **{name: si[0] if len(set(si)) == 1 else si})


def _marks(spec: WeightSlider) -> tuple[tuple[float, str], ...]:
    out = []
    for e in range(math.ceil(spec.lo), math.floor(spec.hi) + 1):
        out.append((float(e), "0" if spec.zero_at_min and e == spec.lo else f"{10.0**e:g}"))
    return tuple(out)


class WeightsPanel:
    """Builds the weight controls in the current GUI container; ``apply(weights)`` requests a design
    with them; ``edit(event, fn)`` is the dashboard's guarded callback runner."""

    def __init__(self, gui: Any, edit: Callable, current: Callable[[], H2Weights],
                 apply: Callable[[H2Weights], None]) -> None:
        self._current, self._apply = current, apply
        names = preset_names()
        self.preset = gui.add_dropdown("weight preset", names, initial_value=START_PRESET if START_PRESET in names
                                       else names[0], hint="shipped presets (core/rotorcraft/presets)")
        self.preset.on_update(lambda e: edit(e, self.load_preset))
        self.preset_md = gui.add_markdown("")  # which weights are in use: a preset's, or a preset's edited
        self.reset = gui.add_button("reset weights", hint="back to the selected preset")
        self.reset.on_click(lambda e: edit(e, self.load_preset))
        self.sliders: dict[str, tuple[WeightSlider, Any]] = {}
        for title, specs in GROUPS:
            with gui.add_folder(title):
                for spec in specs:
                    h = gui.add_slider(spec.label, spec.lo, spec.hi, LOG_STEP, spec.lo, marks=_marks(spec),
                                       hint=spec.hint or f"log scale: H2Weights.{spec.field}")
                    h.on_update(lambda e, spec=spec: edit(e, lambda: self._slide(spec, e.target.value)))
                    self.sliders[spec.label] = (spec, h)
        with gui.add_folder("Values of the sliders", expand_by_default=False):
            self.values_md = gui.add_markdown("")
        self.fields: dict[str, Any] = {}
        with gui.add_folder("Advanced: per-channel vectors", expand_by_default=False):
            gui.add_markdown("One value for every channel, or one per channel, comma-separated, in the units "
                             "given (noise as on the Sensors tab).")
            for f in dataclasses.fields(H2Weights):
                h = gui.add_text(f.name.replace("_", " "), "", hint=f"H2Weights.{f.name}: {UNITS[f.name]}")
                h.on_update(lambda e, name=f.name: edit(e, lambda: self._apply(
                    with_vector(self._current(), name, e.target.value))))
                self.fields[f.name] = h

    def load_preset(self) -> None:
        name = str(self.preset.value)
        if name not in preset_names():  # by name only, never a path (the guard refused it already)
            raise InputError(f"weight preset {name!r} is not one of {', '.join(preset_names())}")
        self._apply(load_weights(name))

    def _slide(self, spec: WeightSlider, exponent: Any) -> None:
        self._apply(with_slider(spec, self._current(), exponent))

    def sync(self, weights: H2Weights) -> None:
        """Show ``weights`` (server side; the dashboard ignores the callbacks meanwhile); the preset
        dropdown follows when they are a preset's (restored from a session file or the history)."""
        match = preset_matching(weights)
        if match is not None and self.preset.value != match:
            self.preset.value = match
        shown = match if match is not None else f"{self.preset.value} (edited)"
        self.preset_md.content = f"weights in use: <span id='weights-in-use'>{md_text(shown)}</span>"
        for spec, h in self.sliders.values():
            h.value = slider_exponent(spec, weights)
        for name, h in self.fields.items():
            h.value = vector_text(weights, name)
        rows = ["| slider | value |", "|---|---|"]
        for label, (spec, _) in self.sliders.items():
            v = float(_vector(weights, spec.field)[spec.channels[0]]) * SHOWN_FACTOR[spec.field][spec.channels[0]]
            rows.append(f"| {md_text(label)} | {v:.4g} |")
        self.values_md.content = "\n".join(rows)
