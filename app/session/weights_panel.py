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
(:func:`app.model.state.box_number`, :data:`app.model.state.BOX_DECIMALS`), so one level reads as one number
on both tabs. The advanced section keeps one text box per H2Weights field for a per-channel
vector, in the same units.

Values from the browser are checked twice: the guard (app/guard/client_guard.py) lets only offered values
through (a slider's range; a box's 0 to its largest value), and the callbacks here build the
weights through their own range checks and H2Weights' validation. The arithmetic (the groups, the
log track, the units, the weights a position or a value gives) is app.model.weight_sliders.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from typing import Any, Callable

from app.model.state import BOX_DECIMALS
from app.model.weight_sliders import (
    GROUPS,
    LOG_STEP,
    UNITS,
    WeightSlider,
    box_value,
    slider_exponent,
    vector_text,
    with_slider,
    with_value,
    with_vector,
)
from app.view.text import md_text
from core.errors import InputError, fmt
from core.multirate.structure import H2Weights
from core.rotorcraft.presets import START_PRESET, load_weights, preset_matching, preset_names

#: seconds a 0 typed in a box whose range excludes it waits for the rest of the number (the "0" of
#: "0.25": the browser sends every keystroke) before it is refused
ZERO_HOLD_S = 1.5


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
                                       else names[0], hint="shipped presets (core/rotorcraft/weight_presets)")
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
