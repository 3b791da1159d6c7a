"""The Playback folder: the time slider, play and its speed, which runs and marks the 3-D view shows, and
the camera (follow the helicopter, fit the view).

The folder starts closed (one click opens it): on a laptop's screen the status, the |p_E|(t) strip and the
open tab's first controls then show without scrolling.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

from app.model.state import Settings
from app.session.panel import PanelHost
from core.errors import InputError

PLAYBACK_SPEEDS = {"1x": 1.0, "2x": 2.0, "5x": 5.0, "10x": 10.0}
CURSOR_REDRAW_S = 0.25  # while playing, the time plots' cursor is redrawn at most 4 times a second


class PlaybackPanel:
    """``scene`` is the tab's app.view.scene.SceneView; each of ``on_time(t)`` redraws a plot's cursor (the
    |p_E|(t) strip's, the time plots')."""

    def __init__(self, gui: Any, host: PanelHost, scene: Any, *on_time: Callable[[float], None]) -> None:
        self.host, self.scene, self._on_time = host, scene, on_time
        self._cursor_drawn = 0.0
        self.scale_note = gui.add_html(scene.note_html())  # "deviation from the reference x20", under the legend
        with gui.add_folder("Playback", expand_by_default=False):
            self.time_slider = gui.add_slider("time [s]", 0.0, 60.0, 0.02, 0.0)
            self.play = gui.add_checkbox("play", False)
            self.play_speed = gui.add_dropdown("playback speed", tuple(PLAYBACK_SPEEDS), initial_value="5x")
            self.show_single = gui.add_checkbox("single-rate run", True, hint="also design and fly with position "
                                                "at the base tick: what the slower GPS costs")
            self.show_gps = gui.add_checkbox("GPS fixes", True)
            self.exaggerate = gui.add_checkbox(scene.EXAGGERATE_LABEL, scene.k != 1.0, hint=scene.EXAGGERATE_HINT)
            self.follow = gui.add_checkbox("follow helicopter", False, hint="during playback, keep the helicopter "
                                           "at the centre of your view")
            self.fit_view = gui.add_button("fit view", hint="frame the whole mission in your view")
        self.fit_view.on_click(lambda e: host.state.published is not None and scene.fit_client(host.client))
        self.follow.on_update(lambda e: host.edit(e, self.follow_now))
        self.time_slider.on_update(lambda e: host.edit(e, self._set_time))
        self.show_single.on_update(lambda e: host.edit(e, lambda: host.state.update(
            single_rate=bool(self.show_single.value))))
        self.show_gps.on_update(lambda e: host.edit(e, self.show_gps_fixes))
        self.exaggerate.on_update(lambda e: host.edit(e, self.exaggerate_now))

    @property
    def t(self) -> float:
        return float(self.time_slider.value)

    def sync(self, settings: Settings) -> None:
        self.show_single.value = settings.single_rate

    def _set_time(self) -> None:
        t = float(self.time_slider.value)
        if not math.isfinite(t):
            raise InputError(f"time = {self.time_slider.value!r} s is not a finite number")
        self.scene.set_time(t)  # set_time clips to the run
        self.follow_now()
        if not self.play.value or time.monotonic() - self._cursor_drawn > CURSOR_REDRAW_S:
            self._cursor_drawn = time.monotonic()
            for draw in self._on_time:
                draw(t)

    def follow_now(self) -> None:
        if self.follow.value and self.scene.run is not None:
            self.scene.follow(self.host.client)

    def exaggerate_now(self) -> None:
        """The view at the exaggeration the checkbox asks for, its note and legend saying which."""
        self.scene.exaggerate(bool(self.exaggerate.value), self.scale_note,
                              self.host.client if self.follow.value else None)
        self.host.show_legend()

    def show_gps_fixes(self) -> None:
        h = self.scene.handles.get("gps")
        if h is not None:
            h.visible = bool(self.show_gps.value)
        self.host.show_legend()

    def show_run(self, run: Any) -> None:
        """A new run on screen: the slider spans it, the scene at the slider's time."""
        t_end = float(run.t[-1]) if len(run.t) else 0.0
        self.time_slider.max = max(t_end, 0.02)
        self.time_slider.value = min(self.t, t_end)
        self.scene.set_time(self.t)
        self.show_gps_fixes()

    def tick(self, dt: float) -> None:
        """Advance the playback by ``dt`` s of wall time (the dashboard's playback thread calls it)."""
        if self.host.closed or not self.play.value or self.scene.run is None:
            return
        speed = PLAYBACK_SPEEDS.get(self.play_speed.value, 1.0)  # an unknown value from a client: 1x
        t_end = float(self.time_slider.max)
        t = self.t + dt * speed
        self.time_slider.value = round(t if t <= t_end else 0.0, 2)
