"""The Sensors tab: the base tick, the GPS period (a multiple of it), the sensor noise of the flight and
its seed. Noise levels are in m/s, deg/s, m and deg (degrees at the edge, radians inside).

The noise levels and the seed are text boxes read on the server, each taken once its typing pauses
(app.model.typed_number). The GPS-period slider's own number box sends each keystroke too ("1.2"
arrives as 1 first): a value at most STEP_TICKS base ticks from the period in use (a step or a drag of
the slider) is taken at once, one further away after the same pause, the newest winning."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from app.guard.client_guard import bound_text
from app.model.state import LIMITS, NOISE_FIELDS, Settings
from app.model.typed_number import MAX_CHARS, PAUSE_S, TypingPause, number_text, parse_number
from app.session.panel import PanelHost
from core.errors import InputError, fmt
from core.limits import period_ticks

BASE_TICKS = ("0.01", "0.02", "0.04")
#: a GPS-period value this many base ticks or fewer from the period in use is a slider step: taken at once
STEP_TICKS = 2


def position_period_of(value: Any, base: float) -> float:
    """The GPS period the slider's ``value`` [s] asks for: a whole number of base ticks within
    LIMITS["position_ticks"]; InputError naming the value and the limit otherwise, in the command
    line's words (core.limits.period_ticks)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"GPS period = {fmt(value)} s is not a finite number")
    ticks = period_ticks(float(value), base, LIMITS["position_ticks"], "GPS period")
    return round(ticks * base, 12)


class SensorsPanel:
    def __init__(self, gui: Any, host: PanelHost) -> None:
        self.host = host
        edit, state = host.edit, host.state
        self.base_tick = gui.add_dropdown("base tick t_s [s]", BASE_TICKS, initial_value="0.02")
        self.base_tick.on_update(lambda e: edit(e, self._set_base_tick))
        self.pos_period = gui.add_slider("GPS period [s]", 0.02, 0.02 * LIMITS["position_ticks"][1], 0.02, 0.4,
                                         hint="GPS sampling period, a multiple of the base tick")
        self.typing = TypingPause()  # the boxes' texts (and the slider's far values), each taken after a pause
        self.pos_period.on_update(lambda e: edit(e, lambda: self._slide_period(e)))
        self.noise = gui.add_checkbox("sensor noise", False)
        self.noise.on_update(lambda e: edit(e, lambda: state.update(noise=bool(self.noise.value))))
        self.noise_fields = []
        after = f"; taken {PAUSE_S:g} s after the last keystroke"
        for k, ((label, to_si), level) in enumerate(zip(NOISE_FIELDS, state.requested.noise_std)):
            lo, hi = LIMITS[label]
            # as the Design tab's noise boxes: one quantity, one number (app.model.typed_number.number_text)
            h = gui.add_text(label, number_text(level / to_si), hint="standard deviation of the white measurement "
                             f"noise (paper Sec. V.E): {lo:g} to {hi:g}{after}")
            bound_text(h, MAX_CHARS)
            h.on_update(lambda e, k=k: edit(e, lambda: self._typed(k, e, lambda text: self._set_noise_level(k, text))))
            self.noise_fields.append(h)
        lo, hi = LIMITS["seed"]
        self.seed = gui.add_text("seed", "0", hint=f"the noise's random seed, a whole number {lo} to {hi}{after}")
        bound_text(self.seed, MAX_CHARS)
        self.seed.on_update(lambda e: edit(e, lambda: self._typed("seed", e, lambda text: state.update(
            seed=int(parse_number("seed", text, *LIMITS["seed"], whole=True))))))

    def _typed(self, key: Any, event: Any, take: Any) -> None:
        """A keystroke in box ``key`` (its edit, from ``host.edit``): its text is taken by ``take(text)``, as
        the browser's edit again, once the typing pauses."""
        self.typing.typed(key, event.target.value, lambda text: self.host.edit(event, lambda: take(text)))

    def _slide_period(self, event: Any) -> None:
        """The GPS-period slider's value: a step (at most STEP_TICKS base ticks from the period in use) taken at
        once, a value further away (typed in its box) once the typing pauses; the newest wins."""
        state = self.host.state
        d = state.requested.design
        value = self.pos_period.value

        def take(v: Any) -> None:
            state.update_design(position_period=position_period_of(v, state.requested.design.base_period))

        near = isinstance(value, (int, float)) and abs(value - d.position_period) <= STEP_TICKS * d.base_period * (1 + 1e-9)
        if near and not self.typing.pending("gps"):
            take(value)
        else:
            self._typed("gps", event, take)

    def _set_noise_level(self, k: int, text: str) -> None:
        label, to_si = NOISE_FIELDS[k]
        levels = list(self.host.state.requested.noise_std)
        levels[k] = parse_number(label, text, *LIMITS[label]) * to_si
        self.host.state.update(noise_std=tuple(levels))

    def _set_base_tick(self) -> None:
        if self.base_tick.value not in BASE_TICKS:
            raise InputError(f"base tick {self.base_tick.value!r} s is not one of {', '.join(BASE_TICKS)}")
        state = self.host.state
        base = float(self.base_tick.value)
        state.check_ticks(state.requested.mission, base)
        ticks = int(np.clip(round(state.requested.design.position_period / base), *LIMITS["position_ticks"]))
        state.update_design(base_period=base, position_period=round(ticks * base, 12))
        self.host.sync_gui()

    def sync(self, s: Settings) -> None:
        d = s.design
        shown = f"{d.base_period:g}"
        self.base_tick.value = shown if shown in BASE_TICKS else self.base_tick.value
        self.pos_period.min = d.base_period
        self.pos_period.step = d.base_period
        self.pos_period.max = round(LIMITS["position_ticks"][1] * d.base_period, 12)
        if not self.typing.pending("gps"):  # a value still being typed stays under the cursor
            self.pos_period.value = d.position_period
        self.noise.value = s.noise
        if not self.typing.pending("seed"):
            self.seed.value = str(s.seed)
        for k, ((_, to_si), h, level) in enumerate(zip(NOISE_FIELDS, self.noise_fields, s.noise_std)):
            if not self.typing.pending(k):
                h.value = number_text(level / to_si)
