"""The Mission tab: a built-in mission or an uploaded TOML file, the design speed, and the segment editor
(select, edit, add, remove, reorder mission segments).

The design speed and the segment fields are text boxes read on the server, each taken once its typing
pauses (app.model.typed_number: one edit, and one flight, per value typed, not per keystroke). The
flight-path angle's box takes the range of the design grid in force (the family is designed there
only), and a value outside it is refused by name."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from app.guard.client_guard import bound_text
from app.model.state import (
    GAMMA_LABEL,
    LIMITS,
    SEGMENT_FIELDS,
    Settings,
    check_alpha,
    check_mission,
    check_range,
    config_following,
    edited_name,
    segment_fields,
    segment_from_fields,
    shown_segment_fields,
)
from app.model.typed_number import MAX_CHARS, PAUSE_S, TypingPause, number_text, parse_number
from app.session.panel import PanelHost
from app.view import files
from app.view.notices import notify
from app.view.text import md_text
from core.errors import InputError
from core.fleet.registry import vehicle as vehicle_named
from core.flight.mission import (
    BUILTIN_MISSIONS,
    MAX_FILE_BYTES,
    Mission,
    mission_from_toml,
)
from core.rotorcraft.presets import MISSION_PRESETS, preset_matching

SEGMENT_ACTIONS = ("add", "remove", "up", "down")


def mission_label(m: Mission, vehicle: str = "xcell60") -> str:
    """What the mission dropdown shows for ``m``: a built-in's name when ``m`` is that built-in of
    ``vehicle`` (core.fleet.registry), else its own name (an upload's, "<name> (edited)"), marked when it
    would read as a built-in's."""
    v = vehicle_named(vehicle)
    if m.name in v.missions and m == v.mission(m.name):
        return m.name
    name = m.name or "(unnamed)"
    return name + " (file)" if name in v.missions or name in BUILTIN_MISSIONS else name


def segments_table(m: Mission, selected: int) -> str:
    """The mission's segments as a Markdown table, the selected one in bold."""
    rows = [f"| # | kind | duration [s] | speed [m/s] | {GAMMA_LABEL} | yaw rate [deg/s] |", "|---|---|---|---|---|---|"]
    for k, seg in enumerate(m.segments):
        g = segment_fields(seg)
        mark = "**" if k == selected else ""
        rows.append(f"| {mark}{k + 1}{mark} | {g['kind']} | {g['duration']:g} | {g['speed']:g} | "
                    f"{g['gamma_deg']:.4g} | {g['yaw_rate_deg']:.4g} |")
    return f"**{md_text(m.name)}** ({m.duration:g} s)\n\n" + "\n".join(rows)


def moved_segments(segs: list, i: int, action: str) -> tuple[list, int]:
    """The segments after editor action ``action`` on segment ``i``, and the segment selected after it."""
    segs = list(segs)
    if action == "add":
        segs.insert(i + 1, segs[i])
        return segs, i + 1
    if action == "remove":
        if len(segs) == 1:
            raise InputError("a mission needs at least one segment: the last one cannot be removed")
        segs.pop(i)
        return segs, min(i, len(segs) - 1)
    if action in ("up", "down"):
        j = i - 1 if action == "up" else i + 1
        if 0 <= j < len(segs):
            segs[i], segs[j] = segs[j], segs[i]
            return segs, j
        return segs, i
    raise InputError(f"segment action {action!r} is unknown: one of {', '.join(SEGMENT_ACTIONS)}")


#: a built-in mission whose choice suggests a weight preset (the paper retunes its weights for its second flight)
SUGGESTED_PRESET = MISSION_PRESETS  # the library's and the command line's (core.rotorcraft.presets.preset_for)


class MissionPanel:
    def __init__(self, gui: Any, host: PanelHost) -> None:
        self.host = host
        self.segment = 0  # the segment the editor shows
        edit = host.edit
        self.builtin = gui.add_dropdown("built-in mission", tuple(BUILTIN_MISSIONS), initial_value="paper-ramp")
        # built-ins by name only: a value that names a file is refused (files come in by upload)
        self.builtin.on_update(lambda e: edit(e, self._choose_mission))
        self.upload = gui.add_upload_button("load mission TOML", mime_type=".toml,text/plain")
        self.upload.on_upload(lambda e: edit(e, self._load_uploaded))
        self.typing = TypingPause()  # the boxes' texts, each taken after a pause in its typing
        lo, hi = LIMITS["speed"]
        self.design_speed = gui.add_text("design speed [m/s]", "1", hint=f"the speed phi_0 the family is designed "
                                         f"for: {lo:g} to {hi:g} m/s; taken {PAUSE_S:g} s after the last keystroke")
        bound_text(self.design_speed, MAX_CHARS)
        self.design_speed.on_update(lambda e: edit(e, lambda: self._typed("design_speed", e, self._set_design_speed)))
        self.segments_md = gui.add_markdown("")
        self.seg_select = gui.add_dropdown("segment", ("1",), initial_value="1")
        self.seg_select.on_update(lambda e: edit(e, self._select_segment))
        self.seg_kind = gui.add_dropdown("kind", ("line", "helix"), initial_value="line")
        self.seg_kind.on_update(lambda e: edit(e, self._edit_segment))  # the other fields as shown
        self.seg_fields = {}
        self.labels = {}
        for key, label, _step, hint in SEGMENT_FIELDS:
            h = gui.add_text(label, number_text(float(np.clip(0.0, *LIMITS[key]))), hint=hint)
            bound_text(h, MAX_CHARS)
            h.on_update(lambda e, key=key: edit(e, lambda: self._type_field(key, e)))
            self.seg_fields[key], self.labels[key] = h, label
        buttons = gui.add_button_group("segments", SEGMENT_ACTIONS)
        buttons.on_click(lambda e: edit(e, lambda: self._segment_action(e.target.value)))

    @property
    def _mission(self) -> Mission:
        return self.host.state.requested.mission

    def set_mission(self, mission: Mission, keep_segment: bool = False) -> None:
        """Request ``mission`` (checked against the editor's limits, the base tick and the alpha grid: a
        refused mission is never recorded); the design follows it (app.model.state.config_following)."""
        state = self.host.state
        check_mission(mission)  # the editor's limits, for uploads and edits alike
        state.check_ticks(mission, state.requested.design.base_period)
        check_alpha(mission, state.requested.design.alpha_grid_deg)
        with state.cond:
            s = state.requested
            state.request(dataclasses.replace(s, mission=mission, design=config_following(mission, s.design)))
        if not keep_segment:
            self.segment = 0
        self.host.sync_gui()

    def _choose_mission(self) -> None:
        """A built-in by name; the entry naming the current edited or uploaded mission keeps it."""
        vehicle = self.host.state.requested.vehicle
        if self.builtin.value == mission_label(self._mission, vehicle):
            return
        v = vehicle_named(vehicle)
        if self.builtin.value not in v.missions:  # by name only: a value naming a file, or another vehicle's
            raise InputError(f"mission {self.builtin.value!r} is not one of the {v.title}'s built-in missions "
                             f"({', '.join(v.missions)})")
        self.set_mission(v.mission(self.builtin.value))
        weights = self.host.state.requested.design.weights
        suggested = SUGGESTED_PRESET.get(self.builtin.value) if vehicle == "xcell60" else None
        if suggested is not None and preset_matching(weights) != suggested:
            name = SUGGESTED_PRESET[self.builtin.value]
            notify(self.host.client, "suggestion", f"weight preset {name!r} (Design tab): the paper retunes its "
                   "weights for this flight, for sensor-noise rejection")

    def _load_uploaded(self) -> None:
        f = self.upload.value
        name = files.sanitize(f.name)
        if len(f.content) > MAX_FILE_BYTES:  # the guard refused it already on the way in; twice is cheap
            raise InputError(f"mission file {name} is {len(f.content)} bytes; the limit is {MAX_FILE_BYTES} bytes")
        try:
            text = f.content.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"mission file {name} is not UTF-8 text (a binary file?)") from None
        self.set_mission(mission_from_toml(text, source=name))

    def _typed(self, key: str, event: Any, take: Any) -> None:
        """A keystroke in box ``key`` (its edit, from ``host.edit``): its text is taken by ``take(text)``, as
        the browser's edit again, once the typing pauses."""
        self.typing.typed(key, str(event.target.value), lambda text: self.host.edit(event, lambda: take(text)))

    def field_range(self, key: str) -> tuple[float, float]:
        """The range segment box ``key`` takes [its unit]: LIMITS[key]; for the flight-path angle, the design
        grid's range (the design in force: core.rotorcraft.family.DesignConfig.alpha_grid_deg) within it."""
        lo, hi = LIMITS[key]
        if key == "gamma_deg":
            grid = self.host.state.requested.design.alpha_grid_deg
            lo, hi = max(lo, min(grid)), min(hi, max(grid))
        return lo, hi

    def _type_field(self, key: str, event: Any) -> None:
        """A keystroke in segment box ``key``: once the typing pauses, its text sets that field of the segment
        selected now (another chosen meanwhile is not the one typed for)."""
        index = self.segment

        def take(text: str) -> None:
            lo, hi = self.field_range(key)
            where = "the designed range" if key == "gamma_deg" else "the allowed range"
            self._edit_segment({key: parse_number(self.labels[key], text, lo, hi, range_name=where)}, index)

        self._typed(key, event, take)

    def _set_design_speed(self, text: str) -> None:
        v = check_range("speed", parse_number("design speed [m/s]", text, *LIMITS["speed"]), " m/s")
        m = self._mission
        self.set_mission(dataclasses.replace(m, name=edited_name(m.name), design_speed=v), keep_segment=True)

    def _select_segment(self) -> None:
        n = len(self._mission.segments)
        value = str(self.seg_select.value)
        if not value.isdigit() or not 1 <= int(value) <= n:
            raise InputError(f"segment {value!r} does not exist: the mission has segments 1 to {n}")
        self.segment = int(value) - 1
        self.host.sync_gui()

    def _edit_segment(self, typed: dict[str, float] | None = None, index: int | None = None) -> None:
        """Segment ``index`` (default: the one selected) with the fields ``typed``, or the kind chosen, and the
        others as their boxes show them (app.model.state.shown_segment_fields)."""
        m = self._mission
        i = min(self.segment if index is None else index, len(m.segments) - 1)
        fields = shown_segment_fields(m.segments[i])
        if typed is None:  # the kind dropdown's edit (a typed field keeps its segment's kind)
            fields["kind"] = self.seg_kind.value
        fields.update(typed or {})
        if fields["kind"] == "helix" and fields["yaw_rate_deg"] == 0:
            fields["yaw_rate_deg"] = 10.0
        segs = list(m.segments)
        segs[i] = segment_from_fields(fields)
        self.set_mission(dataclasses.replace(m, name=edited_name(m.name), segments=tuple(segs)), keep_segment=True)

    def _segment_action(self, action: str) -> None:
        m = self._mission
        segs, self.segment = moved_segments(list(m.segments), min(self.segment, len(m.segments) - 1), action)
        self.set_mission(dataclasses.replace(m, name=edited_name(m.name), segments=tuple(segs)), keep_segment=True)

    def sync(self, s: Settings) -> None:
        m = s.mission
        i = min(self.segment, len(m.segments) - 1)
        self.seg_select.options = tuple(str(k + 1) for k in range(len(m.segments)))
        self.seg_select.value = str(i + 1)
        f = shown_segment_fields(m.segments[i])
        self.seg_kind.value = f["kind"]
        for k, h in self.seg_fields.items():
            if not self.typing.pending(k):  # a text still being typed stays under the cursor
                h.value = number_text(f[k], digits=None)
        lo, hi = self.field_range("gamma_deg")
        hint = f"the design's scheduling variable alpha: {lo:g} to {hi:g} deg, the design grid's range"
        if self.seg_fields["gamma_deg"].hint != hint:
            self.seg_fields["gamma_deg"].hint = hint
        self.seg_fields["yaw_rate_deg"].disabled = f["kind"] != "helix"
        if not self.typing.pending("design_speed"):
            self.design_speed.value = number_text(m.design_speed, digits=None)
        builtins = vehicle_named(s.vehicle).missions
        label = mission_label(m, s.vehicle)
        options = tuple(builtins) + (() if label in builtins else (label,))
        if tuple(self.builtin.options) != options:
            if self.builtin.value not in options:
                self.builtin.value = builtins[0]
            self.builtin.options = options
        self.builtin.value = label
        self.segments_md.content = segments_table(m, i)
