"""The Design tab's H2 weights: grouped sliders and number boxes in units, presets, reset, per-channel vectors.

The weights are :class:`core.multirate.structure.H2Weights` on the helicopter's design plant G_a
(channel order in :data:`core.rotorcraft.presets.CHANNELS`): 12 error states
[v_e (m/s), omega_e (rad/s), p_e (m), lambda_e (rad)], 4 inputs [collective,
longitudinal cyclic, lateral cyclic, tail collective] (rad), 4 regulated [p_e (m), psi_e (rad)].

Each group of channels that moves together has two controls: a slider, whose track is
logarithmic (its position is log10 of the value on a grid of LOG_STEP; the marks under it are
labelled with values, 0.01 ... 1000, never exponents), and, right after it, a number box that
shows the value itself in the label's unit and takes a typed value in that unit. The slider is a
one-thumb viser multi-slider, which has no number box of its own (viser's plain slider would show
its exponent in one). Either control sets the group's channels; the server then writes both.
The integrator weight may be 0 (off): the slider's leftmost position, 0 in the box. A typed
value outside the slider's range is refused, naming the value and the range; a 0 where 0 is not
offered waits ZERO_HOLD_S for the rest of the number first (the browser sends each keystroke, and
"0.25" begins with 0).

Weights are shown in SI units; every noise level, here as on the Sensors tab, in m/s, deg/s, m
and deg (one unit system: degrees at the edge, radians inside), in the same kind of box
(:func:`app.session.state.box_number`, :data:`app.session.state.BOX_DECIMALS`), so one level reads as one number
on both tabs. The advanced section keeps one text box per H2Weights field for a per-channel
vector, in the same units.

Values from the browser are checked twice: the guard (app/server/guard.py) lets only offered values
through (a slider's range; a box's 0 to its largest value), and the callbacks here build the
weights through their own range checks and H2Weights' validation.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from app.server.guard import md_text
from app.session.state import BOX_DECIMALS, box_number
from core.errors import InputError, fmt
from core.multirate.structure import H2Weights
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
#: seconds a 0 typed in a box whose range excludes it waits for the rest of the number (the "0" of
#: "0.25": the browser sends every keystroke) before it is refused
ZERO_HOLD_S = 1.5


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


def with_value(spec: WeightSlider, weights: H2Weights, value: Any) -> H2Weights:
    """``weights`` with the group's channels set to ``value``, typed in the box's unit: within the
    slider's range, or 0 for a weight that may be off; InputError naming the value and the range."""
    v = _number(spec.box, value)
    lo, hi = spec.value_range
    if spec.zero_at_min and v == 0:
        return _with_shown(spec, weights, 0.0)
    if not lo * (1 - 1e-12) <= v <= hi * (1 + 1e-12):
        off = "0 (off) or a value in " if spec.zero_at_min else "a value in "
        why = "is negative" if v < 0 else ("is below" if v < lo else "is above") + " the slider's range"
        raise InputError(f"{spec.box} = {fmt(value)} {why}: give {off}[{lo:g}, {hi:g}]")
    return _with_shown(spec, weights, v)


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
        self.sliders: dict[str, tuple[WeightSlider, Any]] = {}  # slider label -> (spec, slider)
        self.boxes: dict[str, Any] = {}  # slider label -> its number box
        self._typed: dict[str, int] = {}  # slider label -> how many values its box took from the browser
        self._lock = threading.Lock()
        for title, specs in GROUPS:
            with gui.add_folder(title):
                for spec in specs:
                    # one thumb: a log-scale slider without a number box of its own; the box follows
                    h = gui.add_multi_slider(spec.label, spec.lo, spec.hi, LOG_STEP, (spec.lo,), marks=_marks(spec),
                                             hint=spec.hint or f"log scale: H2Weights.{spec.field}")
                    h.on_update(lambda e, spec=spec: edit(e, lambda: self._slide(spec, e.target.value)))
                    lo, hi = spec.value_range
                    # the box offers 0 to the largest value: a 0 is the start of "0.25" as the browser
                    # sends it, held (_type), or the integrator off
                    b = gui.add_number(spec.box, 0.0, min=0.0, max=hi, step=spec.box_step,
                                       hint=f"the value, typed in the label's unit: {lo:g} to {hi:g}"
                                            + (" (0 = off)" if spec.zero_at_min else ""))
                    b.precision = BOX_DECIMALS
                    b.on_update(lambda e, spec=spec: edit(e, lambda: self._type(spec, e, edit)))
                    self.sliders[spec.label] = (spec, h)
                    self.boxes[spec.label] = b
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

    def _type(self, spec: WeightSlider, event: Any, edit: Callable) -> None:
        """A value typed in ``spec``'s box. A 0 outside the range is held for ZERO_HOLD_S: refused then
        (with_value names it and the range; ``edit`` resyncs the box) unless more was typed meanwhile.
        Refused at once, the box would be reset under the user's cursor and "0.25" become 0.255."""
        with self._lock:
            n = self._typed[spec.label] = self._typed.get(spec.label, 0) + 1
        value = event.target.value
        if value == 0 and not spec.zero_at_min:
            timer = threading.Timer(ZERO_HOLD_S, edit, (event, lambda: self._settle(spec, n)))
            timer.daemon = True
            timer.start()
            return
        self._apply(with_value(spec, self._current(), value))

    def _settle(self, spec: WeightSlider, n: int) -> None:
        """A held 0 still in the box, nothing typed since: refused as any value off the range."""
        with self._lock:
            if self._typed.get(spec.label) != n or self.boxes[spec.label].value != 0:
                return
        with_value(spec, self._current(), 0.0)  # raises: 0 is below the range

    def _slide(self, spec: WeightSlider, value: Any) -> None:
        if not isinstance(value, (tuple, list)) or len(value) != 1:
            raise InputError(f"{spec.label} = {fmt(value)} is not one slider position")
        self._apply(with_slider(spec, self._current(), value[0]))

    def sync(self, weights: H2Weights) -> None:
        """Show ``weights`` (server side; the dashboard ignores the callbacks meanwhile): every slider
        and its box; the preset dropdown follows when they are a preset's (restored from a session
        file or the history)."""
        match = preset_matching(weights)
        if match is not None and self.preset.value != match:
            self.preset.value = match
        shown = match if match is not None else f"{self.preset.value} (edited)"
        self.preset_md.content = f"weights in use: <span id='weights-in-use'>{md_text(shown)}</span>"
        for label, (spec, h) in self.sliders.items():
            h.value = (slider_exponent(spec, weights),)
            self.boxes[label].value = box_value(spec, weights)
        for name, h in self.fields.items():
            h.value = vector_text(weights, name)
