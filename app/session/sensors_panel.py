"""The Sensors tab: the base tick, a sensor suite loaded from a TOML file, one row per sensor (its period,
a multiple of the base tick, and its noise) and one per actuator (its update period), the sensor-noise
switch of the flight and its seed. Noise levels are in m/s, deg/s, m and deg (degrees at the edge,
radians inside).

The rows are the design's suite (app.model.suite_edit: the helicopter's sensors velocity, gyro, gps and
attitude, or those of a loaded file, and its four inputs); a period edit builds its design there, as the
designs made ahead do. A loaded suite brings its own sensors, so the sensor rows are built again from it
(:meth:`SensorsPanel._show_rows`), and its noise becomes the flight's (app.model.noise_levels).
The noise levels and the seed are text boxes read on the server, each taken once its typing pauses
(app.model.typed_number). A period slider's own number box sends each keystroke too ("1.2" arrives as 1
first): a value at most STEP_TICKS base ticks from the period in use (a step or a drag of the slider) is
taken at once, one further away after the same pause, the newest winning."""

from __future__ import annotations

import dataclasses
from typing import Any

from app.guard.client_guard import bound_text
from app.model import suite_edit
from app.model.noise_levels import box_label, box_text, check_levels, shown_unit, with_box_text
from app.model.state import LIMITS, Settings
from app.model.suite_edit import channel_period, gps_row, period_of, row_label, rows, with_base_tick, with_channel_period
from app.model.typed_number import MAX_CHARS, PAUSE_S, TypingPause, parse_number
from app.session.panel import PanelHost
from app.view import files
from core.errors import InputError
from core.fleet.registry import vehicle_of
from core.multirate.suite import MAX_SUITE_BYTES, SensorSuite
from core.rotorcraft.sensors import MEASURED

BASE_TICKS = tuple(f"{t:g}" for t in suite_edit.BASE_TICKS)  # the dropdown's entries
#: a period value this many base ticks or fewer from the period in use is a slider step: taken at once
STEP_TICKS = 2
_AFTER = f"; taken {PAUSE_S:g} s after the last keystroke"


def position_period_of(value: Any, base: float) -> float:
    """The GPS period the slider's ``value`` [s] asks for (app.model.suite_edit.period_of)."""
    return period_of(value, base, "GPS period")


def sensor_key(design: Any) -> tuple:
    """What the rows show of ``design``: each sensor's name and channels, and its vehicle's inputs."""
    return tuple((s.name, s.channels) for s in design.sensor_suite.sensors) + (vehicle_of(design).inputs,)


class SensorsPanel:
    def __init__(self, gui: Any, host: PanelHost) -> None:
        self.gui, self.host = gui, host
        edit, state = host.edit, host.state
        design = state.requested.design
        self.base_tick = gui.add_dropdown("base tick t_s [s]", BASE_TICKS, initial_value="0.02")
        self.base_tick.on_update(lambda e: edit(e, self._set_base_tick))
        self.upload = gui.add_upload_button(
            "load sensor suite TOML", mime_type=".toml,text/plain",
            hint="a suite file (as `mrtrack sensors show paper` prints it): its sensors become the rows below")
        self.upload.on_upload(lambda e: edit(e, self._load_suite))
        self.typing = TypingPause()  # the boxes' texts (and the sliders' far values), each taken after a pause
        self.periods: dict[tuple[str, str], Any] = {}  # row (kind, name) -> its period slider
        self.noise_fields: dict[str, Any] = {}  # sensor name -> its noise box
        self.rows_box = gui.add_folder(None)  # the sensor rows, built again for a suite with other sensors
        # the input rows, built again for a vehicle with other inputs
        self.actuators_box = gui.add_folder("actuators", expand_by_default=False)
        self._shown: tuple = ()
        self._show_rows(design)
        self.noise = gui.add_checkbox("sensor noise", False)
        self.noise.on_update(lambda e: edit(e, lambda: state.update(noise=bool(self.noise.value))))
        lo, hi = LIMITS["seed"]
        self.seed = gui.add_text("seed", "0", hint=f"the noise's random seed, a whole number {lo} to {hi}{_AFTER}")
        bound_text(self.seed, MAX_CHARS)
        self.seed.on_update(lambda e: edit(e, lambda: self._typed("seed", e, lambda text: state.update(
            seed=int(parse_number("seed", text, *LIMITS["seed"], whole=True))))))

    @property
    def pos_period(self) -> Any:
        """The GPS row's period slider: the slider the dashboard is about."""
        return self.periods[gps_row(self.host.state.requested.design)]

    # -- the rows ----------------------------------------------------------------------------
    def _show_rows(self, design: Any) -> None:
        """The sensor rows of ``design``'s suite, in its order, and its vehicle's input rows; the rows shown
        before (another suite's, another vehicle's) removed."""
        for key in list(self.periods):
            self.periods.pop(key).remove()
            self.typing.drop(key)
        for name in list(self.noise_fields):
            self.noise_fields.pop(name).remove()
            self.typing.drop(("noise", name))
        top = LIMITS["position_ticks"][1]
        suite = design.sensor_suite
        levels = self.host.state.requested.noise_std
        with self.rows_box:
            for sensor in suite.sensors:
                name = sensor.name
                self._add_period("sensor", name, f"the {name} sensor ({', '.join(sensor.channels)}): its sampling "
                                 f"period, 1 to {top} base ticks")
                label = box_label(suite, name)
                ranges = sorted({"{:g} to {:g}".format(*LIMITS[key]) for key in (shown_unit(c)[2] for c in sensor.channels)})
                h = self.gui.add_text(label, box_text(suite, name, levels),
                                      hint=f"{name}: standard deviation of its white measurement noise (paper Sec. "
                                      f"V.E), {' or '.join(ranges)}; one number for all its channels or one per "
                                      f"channel ({', '.join(sensor.channels)}){_AFTER}")
                bound_text(h, MAX_CHARS)
                h.on_update(lambda e, name=name: self.host.edit(e, lambda: self._typed(
                    ("noise", name), e, lambda text: self._set_noise(name, text))))
                self.noise_fields[name] = h
        with self.actuators_box:
            for kind, name in rows(design):
                if kind == "actuator":
                    self._add_period(kind, name, f"input {name}: its update period (held between updates), "
                                     f"1 to {top} base ticks")
        self._shown = sensor_key(design)

    def _add_period(self, kind: str, name: str, hint: str) -> None:
        design = self.host.state.requested.design
        base = design.base_period
        h = self.gui.add_slider(row_label(kind, name), base, round(base * LIMITS["position_ticks"][1], 12), base,
                                channel_period(design, kind, name), hint=hint)
        h.on_update(lambda e: self.host.edit(e, lambda: self._slide_period(kind, name, e)))
        self.periods[(kind, name)] = h

    # -- the callbacks -----------------------------------------------------------------------
    def _typed(self, key: Any, event: Any, take: Any) -> None:
        """A keystroke in box ``key`` (its edit, from ``host.edit``): its text is taken by ``take(text)``, as
        the browser's edit again, once the typing pauses."""
        self.typing.typed(key, event.target.value, lambda text: self.host.edit(event, lambda: take(text)))

    def _slide_period(self, kind: str, name: str, event: Any) -> None:
        """Row (``kind``, ``name``)'s period slider: a step (at most STEP_TICKS base ticks from the period in
        use) taken at once, a value further away (typed in its box) once the typing pauses; the newest wins."""
        state = self.host.state
        d = state.requested.design
        handle = self.periods.get((kind, name))
        if handle is None:
            raise InputError(f"{row_label(kind, name)[:-4]}: this row is gone (another sensor suite is loaded)")
        value = handle.value
        key = (kind, name)

        def take(v: Any) -> None:
            state.update_design_with(lambda design: with_channel_period(design, kind, name, v))

        near = isinstance(value, (int, float)) and \
            abs(value - channel_period(d, kind, name)) <= STEP_TICKS * d.base_period * (1 + 1e-9)
        if near and not self.typing.pending(key):
            take(value)
        else:
            self._typed(key, event, take)

    def _set_noise(self, name: str, text: str) -> None:
        state = self.host.state
        state.update(noise_std=with_box_text(state.requested.design.sensor_suite, name, text, state.requested.noise_std))

    def _set_base_tick(self) -> None:
        if self.base_tick.value not in BASE_TICKS:
            raise InputError(f"base tick {self.base_tick.value!r} s is not one of {', '.join(BASE_TICKS)}")
        state = self.host.state
        base = float(self.base_tick.value)
        state.check_ticks(state.requested.mission, base)
        state.update_design_with(lambda design: with_base_tick(design, base))
        self.host.sync_gui()

    def _load_suite(self) -> None:
        """An uploaded suite file: read as untrusted text (core.multirate.suite), fitted to the helicopter and
        the tab's limits, then the design's suite, its noise the flight's; the rows follow it."""
        f = self.upload.value
        name = files.sanitize(f.name)
        if len(f.content) > MAX_SUITE_BYTES:  # the guard bounds every upload already; this file's own limit
            raise InputError(f"sensor suite {name} is {len(f.content)} bytes; the limit is {MAX_SUITE_BYTES} bytes")
        suite = SensorSuite.from_toml(f.content, source=name)
        state = self.host.state
        s = state.requested
        design = suite_edit.with_loaded_suite(s.design, suite, name)
        state.check_ticks(s.mission, design.base_period)
        levels = check_levels(suite.noise_std(MEASURED), f"sensor suite {name}")
        state.request(dataclasses.replace(s, design=design, noise_std=levels))
        self.host.sync_gui()

    def sync(self, s: Settings) -> None:
        d = s.design
        if sensor_key(d) != self._shown:
            self._show_rows(d)
        shown = f"{d.base_period:g}"
        self.base_tick.value = shown if shown in BASE_TICKS else self.base_tick.value
        for (kind, name), h in self.periods.items():
            h.min = d.base_period
            h.step = d.base_period
            h.max = round(LIMITS["position_ticks"][1] * d.base_period, 12)
            if not self.typing.pending((kind, name)):
                h.value = channel_period(d, kind, name)  # a value still being typed stays under the cursor
        self.noise.value = s.noise
        if not self.typing.pending("seed"):
            self.seed.value = str(s.seed)
        for name, h in self.noise_fields.items():
            if not self.typing.pending(("noise", name)):
                h.value = box_text(d.sensor_suite, name, s.noise_std)
