"""The Design tab's H2 weights: grouped sliders and boxes in units, presets, reset, per-channel vectors.

The weights are :class:`core.multirate.structure.H2Weights` on the helicopter's design plant G_a
(channel order in :data:`core.rotorcraft.presets.CHANNELS`): 12 error states
[v_e (m/s), omega_e (rad/s), p_e (m), lambda_e (rad)], 4 inputs [collective,
longitudinal cyclic, lateral cyclic, tail collective] (rad), 4 regulated [p_e (m), psi_e (rad)].

Each group of channels that moves together has two controls: a slider, whose track is
logarithmic (its position is log10 of the value on a grid of LOG_STEP; the marks under it are
labelled with values, 0.01 ... 1000, never exponents), and, right after it, a box that shows the
value itself in the label's unit and takes a typed value in that unit. The slider is a one-thumb
viser multi-slider, which has no number box of its own (viser's plain slider would show its exponent
in one). Either control sets the group's channels; the server then writes both. The integrator
weight may be 0 (off): the slider's leftmost position, 0 in the box.

The box is a text box read on the server (app.model.typed_number): the browser sends every keystroke,
and the box's text is taken once no keystroke came for PAUSE_S (the newest text wins: "3.5" typed key
by key is one design, not one for "3" and one for "3.5"); it is read as it shows ("1e9" is 1e9, which
viser's number box would have shown, and sent, as 19). A value outside the slider's range is refused,
naming the value as typed and the range in the label's unit, and the box shows the weight in use again.

Weights are shown in SI units; every noise level, here as on the Sensors tab, in m/s, deg/s, m
and deg (one unit system: degrees at the edge, radians inside), in the same kind of box
(:func:`app.model.typed_number.number_text`: 6 significant digits), so one level reads as one number
on both tabs. The advanced section keeps one text box per H2Weights field for a per-channel
vector, in the same units.

Values from the browser are checked twice: the guard (app/guard/client_guard.py) lets only offered values
through (a slider's range; a box's text of at most MAX_CHARS printable characters), and the callbacks
here build the weights through their own range checks and H2Weights' validation. The arithmetic (the groups, the
log track, the units, the weights a position or a value gives) is app.model.weight_sliders.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from app.guard.client_guard import bound_text
from app.model.typed_number import MAX_CHARS, PAUSE_S, TypingPause
from app.model.weight_sliders import (
    GROUPS,
    LOG_STEP,
    UNITS,
    WeightSlider,
    box_text,
    slider_exponent,
    vector_text,
    with_slider,
    with_typed,
    with_vector,
)
from app.view.text import md_text
from core.errors import InputError, fmt
from core.multirate.structure import H2Weights
from core.rotorcraft.presets import START_PRESET, load_weights, preset_matching, preset_names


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
        self.boxes: dict[str, Any] = {}  # slider label -> its box
        self.typing = TypingPause()  # the boxes' texts, each taken after a pause in its typing
        for title, specs in GROUPS:
            with gui.add_folder(title):
                for spec in specs:
                    # one thumb: a log-scale slider without a number box of its own; the box follows
                    h = gui.add_multi_slider(spec.label, spec.lo, spec.hi, LOG_STEP, (spec.lo,), marks=_marks(spec),
                                             hint=spec.hint or f"log scale: H2Weights.{spec.field}")
                    h.on_update(lambda e, spec=spec: edit(e, lambda: self._slide(spec, e.target.value)))
                    lo, hi = spec.value_range
                    # a text box, read on the server after a pause in the typing (module docstring)
                    b = gui.add_text(spec.box, "", hint=f"the value, typed in the label's unit: {lo:g} to {hi:g}"
                                     + (" (0 = off)" if spec.zero_at_min else "")
                                     + f"; taken {PAUSE_S:g} s after the last keystroke")
                    bound_text(b, MAX_CHARS)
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
        """A keystroke in ``spec``'s box: its text is taken once the typing pauses (TypingPause), then
        refused (with_value names the text and the range; ``edit`` resyncs the box) or designed."""
        self.typing.typed(spec.label, str(event.target.value),
                          lambda text: edit(event, lambda: self._apply(with_typed(spec, self._current(), text))))

    def _slide(self, spec: WeightSlider, value: Any) -> None:
        if not isinstance(value, (tuple, list)) or len(value) != 1:
            raise InputError(f"{spec.label} = {fmt(value)} is not one slider position")
        self._apply(with_slider(spec, self._current(), value[0]))

    def controls(self) -> list[Any]:
        """Every control of the panel (its preset, reset, sliders, boxes and vectors)."""
        return [self.preset, self.reset, *(h for _spec, h in self.sliders.values()), *self.boxes.values(),
                *self.fields.values()]

    def set_enabled(self, on: bool, note: str = "") -> None:
        """Enable the controls, or disable them with ``note`` shown as the weights in use (a vehicle whose
        weights these controls do not describe: their ranges and presets are the helicopter's)."""
        for h in self.controls():
            if h.disabled == on:
                h.disabled = not on
        if not on:
            self.preset_md.content = f"weights in use: <span id='weights-in-use'>{md_text(note)}</span>"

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
            if not self.typing.pending(label):  # a text still being typed stays under the cursor
                self.boxes[label].value = box_text(spec, weights)
        for name, h in self.fields.items():
            h.value = vector_text(weights, name)
