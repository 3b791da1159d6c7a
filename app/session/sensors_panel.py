"""The Sensors tab: the base tick, the GPS period (a multiple of it), the sensor noise of the flight and
its seed. Noise levels are in m/s, deg/s, m and deg (degrees at the edge, radians inside)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from app.model.state import BOX_DECIMALS, LIMITS, NOISE_FIELDS, Settings, box_number, check_range
from app.session.panel import PanelHost
from core.errors import InputError, fmt
from core.limits import period_ticks

BASE_TICKS = ("0.01", "0.02", "0.04")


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
        self.pos_period.on_update(lambda e: edit(e, lambda: state.update_design(
            position_period=position_period_of(self.pos_period.value, state.requested.design.base_period))))
        self.noise = gui.add_checkbox("sensor noise", False)
        self.noise.on_update(lambda e: edit(e, lambda: state.update(noise=bool(self.noise.value))))
        self.noise_fields = []
        for (label, to_si), level in zip(NOISE_FIELDS, state.requested.noise_std):
            h = gui.add_number(label, box_number(level / to_si), min=LIMITS[label][0], max=LIMITS[label][1],
                               step=1e-3, hint="standard deviation of the white measurement noise (paper Sec. V.E)")
            h.precision = BOX_DECIMALS  # as the Design tab's noise boxes: one quantity, one number
            h.on_update(lambda e: edit(e, self._set_noise_levels))
            self.noise_fields.append(h)
        self.seed = gui.add_number("seed", 0, min=LIMITS["seed"][0], max=LIMITS["seed"][1], step=1)
        self.seed.on_update(lambda e: edit(e, lambda: state.update(seed=int(check_range("seed", self.seed.value)))))

    def _set_noise_levels(self) -> None:
        levels = tuple(check_range(label, h.value) * to_si for (label, to_si), h in zip(NOISE_FIELDS, self.noise_fields))
        self.host.state.update(noise_std=levels)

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
        self.pos_period.value = d.position_period
        self.noise.value, self.seed.value = s.noise, s.seed
        for (_, to_si), h, level in zip(NOISE_FIELDS, self.noise_fields, s.noise_std):
            h.value = box_number(level / to_si)
