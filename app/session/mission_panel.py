"""The Mission tab: a built-in mission or an uploaded TOML file, the design speed, and the segment editor
(select, edit, add, remove, reorder mission segments)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from app.model.state import (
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
from app.session.panel import PanelHost
from app.view import files
from app.view.text import md_text
from core.errors import InputError
from core.flight.mission import (
    BUILTIN_MISSIONS,
    MAX_FILE_BYTES,
    Mission,
    builtin_mission,
    mission_from_toml,
)
from core.rotorcraft.presets import preset_matching

SEGMENT_ACTIONS = ("add", "remove", "up", "down")


def mission_label(m: Mission) -> str:
    """What the mission dropdown shows for ``m``: a built-in's name when ``m`` is that built-in, else its
    own name (an upload's, "<name> (edited)"), marked when it would read as a built-in's."""
    if m.name in BUILTIN_MISSIONS and m == builtin_mission(m.name):
        return m.name
    name = m.name or "(unnamed)"
    return name + " (file)" if name in BUILTIN_MISSIONS else name


def segments_table(m: Mission, selected: int) -> str:
    """The mission's segments as a Markdown table, the selected one in bold."""
    rows = ["| # | kind | T [s] | V [m/s] | gamma [deg] | yaw rate [deg/s] |", "|---|---|---|---|---|---|"]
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
SUGGESTED_PRESET = {"paper-helix": "paper-helix"}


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
        self.design_speed = gui.add_number("design speed [m/s]", 1.0, min=LIMITS["speed"][0], max=LIMITS["speed"][1],
                                           step=0.1, hint="the speed phi_0 the family is designed for")
        self.design_speed.on_update(lambda e: edit(e, self._set_design_speed))
        self.segments_md = gui.add_markdown("")
        self.seg_select = gui.add_dropdown("segment", ("1",), initial_value="1")
        self.seg_select.on_update(lambda e: edit(e, self._select_segment))
        self.seg_kind = gui.add_dropdown("kind", ("line", "helix"), initial_value="line")
        self.seg_kind.on_update(lambda e: edit(e, self._edit_segment))
        self.seg_fields = {}
        for key, label, step, hint in SEGMENT_FIELDS:
            lo, hi = LIMITS[key]
            h = gui.add_number(label, float(np.clip(0.0, lo, hi)), min=lo, max=hi, step=step, hint=hint)
            h.on_update(lambda e: edit(e, self._edit_segment))
            self.seg_fields[key] = h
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
        if self.builtin.value == mission_label(self._mission):
            return
        self.set_mission(builtin_mission(self.builtin.value))
        weights = self.host.state.requested.design.weights
        if self.builtin.value in SUGGESTED_PRESET and preset_matching(weights) != SUGGESTED_PRESET[self.builtin.value]:
            name = SUGGESTED_PRESET[self.builtin.value]
            self.host.client.add_notification(
                f"Preset {name!r} suggested", f"The paper retunes its weights for this flight, for sensor-noise "
                f"rejection: the Design tab's weight preset {name!r}.", auto_close_seconds=8.0)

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

    def _set_design_speed(self) -> None:
        v = check_range("speed", self.design_speed.value, " m/s")
        m = self._mission
        self.set_mission(dataclasses.replace(m, name=edited_name(m.name), design_speed=v), keep_segment=True)

    def _select_segment(self) -> None:
        n = len(self._mission.segments)
        value = str(self.seg_select.value)
        if not value.isdigit() or not 1 <= int(value) <= n:
            raise InputError(f"segment {value!r} does not exist: the mission has segments 1 to {n}")
        self.segment = int(value) - 1
        self.host.sync_gui()

    def _edit_segment(self) -> None:
        fields = {k: h.value for k, h in self.seg_fields.items()}
        fields["kind"] = self.seg_kind.value
        if fields["kind"] == "helix" and fields["yaw_rate_deg"] == 0:
            fields["yaw_rate_deg"] = 10.0
        m = self._mission
        segs = list(m.segments)
        segs[min(self.segment, len(segs) - 1)] = segment_from_fields(fields)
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
            h.value = f[k]
        self.seg_fields["yaw_rate_deg"].disabled = f["kind"] != "helix"
        self.design_speed.value = float(m.design_speed)
        label = mission_label(m)
        options = tuple(BUILTIN_MISSIONS) + (() if label in BUILTIN_MISSIONS else (label,))
        if tuple(self.builtin.options) != options:
            if self.builtin.value not in options:
                self.builtin.value = next(iter(BUILTIN_MISSIONS))
            self.builtin.options = options
        self.builtin.value = label
        self.segments_md.content = segments_table(m, i)
