"""One browser tab's session: its panels, and what ties them together (no numerics: core computes, the
panels show).

Shape:

- each browser tab gets a :class:`Session` (app.server.dashboard.Dashboard makes them, caps their number and
  frees idle ones); its GUI is the client's own (``client.gui``), its 3-D view ``client.scene``, so
  nothing one visitor does changes another's view;
- :class:`app.model.state.AppState` holds the session's newest request and its last good result;
- one panel per tab (the modules mission_panel, sensors_panel, design_panel, gps_study, analysis_panel,
  compare, robustness and export_panel of app.session) and the status block and playback above the tabs
  (status_panel, playback_panel), each on the interface of app.session.panel: GUI
  callbacks validate the browser's value, build new settings and record them; nothing else;
- the shared :class:`app.runtime.worker.Dispatcher` runs designs and simulations in its worker processes and
  calls :meth:`Session.publish`, which updates the scene and every panel inside ``client.atomic()``.
"""

from __future__ import annotations

import gc
import threading
import time
import weakref
from contextlib import AbstractContextManager
from typing import Any, Callable

from app.guard.memory import give_back
from app.model.state import Published, Settings, check_mission
from app.runtime.study_runner import StudyEvent
from app.session.analysis_panel import PLOT_HEIGHT, AnalysisPanel
from app.session.compare import ComparePanel, failure_text
from app.session.design_panel import DesignPanel
from app.session.edit_order import EditOrder
from app.session.export_panel import ExportPanel, SessionFileControls
from app.session.gps_study import GpsStudyPanel
from app.session.mission_panel import MissionPanel
from app.session.playback_panel import PlaybackPanel
from app.session.result_budget import held_bytes, keep_within_budget
from app.session.robustness import RobustnessPanel
from app.session.sensors_panel import SensorsPanel
from app.session.status_panel import StatusPanel
from app.session.vehicle_panel import VehiclePanel
from app.view.notices import notify
from app.view.scene import SceneView
from app.view.theme import configure_theme
from core.errors import MRTrackError
from core.fleet.registry import vehicle


class Session:
    """One browser tab: its settings, result, panels, scene and camera (module docstring)."""

    def __init__(self, host: Any, client: Any, settings: Settings) -> None:
        """Build ``client``'s GUI and scene and send the first request. ``host`` is the
        app.server.dashboard.Dashboard: its dispatcher, study runner, guard and export folder are shared."""
        self.host, self.client = host, client
        self.export_dir = host.export_dir
        self.budget_bytes = host.budget.session_bytes  # app.guard.budget: this session's share of the memory
        self.state = host.dispatcher.new_state(settings)
        # the browser's callbacks and the write-backs of the controls, one at a time, in the order the
        # browser's values arrived (app.session.edit_order)
        self.order = EditOrder()
        self._publish_lock = threading.Lock()
        self.published_count = 0
        self.closed = False
        # the last value taken from its browser (app.guard.client_guard's on_accept) or camera move: idle sessions are freed
        self.last_active = time.monotonic()
        self.scene = SceneView(client)
        # one background study at a time across the tabs (GPS-period study, Monte Carlo), and across the
        # sessions: this session's share of the dashboard's runner (app/runtime/study_runner.py)
        self.studies = host.studies.owner(self._study_event)
        self._build_gui()
        self.sync_gui()
        # before its first flight (a first run compiles first): the mission framed, its reference drawn
        self.scene.show_mission(settings.mission, client)
        self.status.show_mission(settings.mission)
        me = weakref.ref(self)  # the client keeps its camera callbacks: a freed session must not stay alive in one

        def touched(_camera: Any) -> None:
            s = me()
            if s is not None:
                s.touch()

        client.camera.on_update(touched)
        host.dispatcher.attach(self.state, self)
        self.state.request(self.state.requested)  # request id 1: the initial mission

    def _build_gui(self) -> None:
        gui = self.client.gui
        configure_theme(gui)
        self.status = StatusPanel(gui)
        self.playback = PlaybackPanel(gui, self, self.scene, self.status.draw_cursor, lambda t: self.analysis.draw_cursor(t))
        self.vehicle = VehiclePanel(gui, self, self.restore_settings)  # above the tabs: what every tab designs for
        tabs = gui.add_tab_group()
        with tabs.add_tab("Mission"):
            self.mission = MissionPanel(gui, self)
        with tabs.add_tab("GPS"):  # the GPS-period study (a short name: the tab bar is one row)
            self.study = GpsStudyPanel(gui, self.edit, self._shown_settings, height=PLOT_HEIGHT, runner=self.studies,
                                       cache=self.host.study_cache)
        with tabs.add_tab("Sensors"):
            self.sensors = SensorsPanel(gui, self)
        with tabs.add_tab("Design"):
            self.design = DesignPanel(gui, self)
        with tabs.add_tab("Analysis"):
            self.analysis = AnalysisPanel(gui)
        with tabs.add_tab("Compare"):
            self.compare = ComparePanel(gui, self.edit, self.restore_settings, self.redraw_overlays)
            self.session_file = SessionFileControls(gui, self, lambda: self.export, self.restore_settings)
        with tabs.add_tab("Robustness"):
            self.robustness = RobustnessPanel(gui, self.edit, self._shown_settings, self.studies,
                                              self._draw_flights, height=PLOT_HEIGHT)
        with tabs.add_tab("Export"):
            self.export = ExportPanel(gui, self)

    # -- lifecycle -----------------------------------------------------------------------
    @property
    def server(self) -> Any:
        return self.host.server

    @property
    def guard(self) -> Any:
        return self.host.guard

    @property
    def dispatcher(self) -> Any:
        return self.host.dispatcher

    @property
    def port(self) -> int:
        return self.host.port

    def touch(self) -> None:
        self.last_active = time.monotonic()

    def wait_published(self, request_id: int | None = None, timeout: float = 60.0) -> Published:
        """Block until a result for ``request_id`` (default: the newest request) or later is published."""
        deadline = time.monotonic() + timeout
        with self.state.cond:
            rid = self.state.request_id if request_id is None else request_id
            ok = self.state.cond.wait_for(
                lambda: self.state.published is not None and self.state.published.request_id >= rid,
                max(0.0, deadline - time.monotonic()))
            if not ok:
                raise TimeoutError(f"no result for request {rid} within {timeout} s (last error: {self.state.last_error})")
            return self.state.published

    def close(self, note: str | None = None) -> None:
        """End the session (idempotent): no more requests served or studies run for it, its results dropped.
        With ``note`` (the browser is still there: an idle session) its GUI and scene are cleared, ``note`` shown."""
        with self._publish_lock:  # a publish under way finishes first; none draws after
            if self.closed:
                return
            self.closed = True
        self.host.dispatcher.detach(self.state)
        self.studies.close()
        with self.state.cond:
            self.state.published = None
        self.compare.baseline = self.compare.current = None
        self.robustness.result = self.study.result = None
        self.scene.forget()
        gc.collect()  # the panels and the session refer to each other: their cycle freed now, not at some later gc
        give_back()  # its arrays' memory back to the system, not kept in the heap
        if note is not None:  # the browser is still there: its GUI and scene (and their callbacks) cleared
            with self._publish_lock:
                try:
                    self.client.gui.reset()
                    self.client.scene.reset()
                    self.client.gui.add_markdown(note)
                except Exception:  # the browser went away meanwhile
                    pass

    # -- the panels' interface (app.session.panel.PanelHost) ----------------------------------------------
    def edit(self, event, fn: Callable[[], Any]) -> None:
        """Run a GUI edit: ignore the server's own writes; an InputError becomes a notification to the
        browser that sent it (its value may quote what that browser typed) and the controls return to
        the last accepted settings.

        viser runs a browser's callbacks on a pool of threads, after it has set the control to the new
        value. A browser's edits therefore run one at a time, with the write-backs (:meth:`sync_gui`), in
        the order their values arrived (:meth:`arrived` numbers them on viser's event loop), and each
        first puts its control back at the value its browser sent, which a write-back of an earlier edit
        may have overwritten meanwhile. A server write outside :meth:`writing` (the playback clock, a new
        run's time range) runs its callback as before."""
        if self.order.syncing or self.closed:
            return
        if getattr(event, "client", None) is None:  # the server's own write, on its own thread
            self._run_edit(event, fn)
            return
        with self.order.turn(getattr(event, "target", None)):
            self._run_edit(event, fn)

    def _run_edit(self, event, fn: Callable[[], Any]) -> None:
        try:
            fn()
        except MRTrackError as exc:
            with self.state.cond:
                self.state.last_error = str(exc)
            client = getattr(event, "client", None)
            if client is not None:
                notify(client, "not applied", str(exc))
            self.sync_gui()

    def arrived(self, handle: Any, value: Any) -> None:
        """The browser's ``value`` for ``handle``, on viser's event loop just before viser applies it
        (app.session.edit_order.EditOrder.arrived)."""
        self.order.arrived(handle, value)

    def writing(self) -> AbstractContextManager[None]:
        """While the block runs, the server writes GUI values: their callbacks are ignored."""
        return self.order.writing()

    def sync_gui(self) -> None:
        """Every panel written from the settings requested now (their callbacks ignored meanwhile). A value
        that a browser sent and whose callback has not run yet stays: that callback will read it."""
        with self.order.lock:
            s = self.state.requested
            with self.writing():
                for panel in (self.vehicle, self.mission, self.sensors, self.design, self.playback):
                    panel.sync(s)
            self.order.put_back(self.order.pending())

    def restore_settings(self, settings: Settings) -> None:
        """Earlier settings (a history entry's, a session file's, a vehicle's first view) become the request."""
        check_mission(settings.mission)
        self.state.check_ticks(settings.mission, settings.design.base_period)
        self.state.request(settings)
        self.mission.segment = 0
        self.sync_gui()

    def view_roles(self) -> tuple[str, ...]:
        """The legend entries of what the 3-D view shows now."""
        handles = self.scene.handles
        roles = ["reference", "multirate"] + [r for r in ("single", "baseline", "montecarlo") if r in handles]
        return tuple(roles + (["gps"] if self.playback.show_gps.value and "gps" in handles else []))

    def show_legend(self) -> None:
        """The 3-D view's legend redrawn from what the view draws now (:meth:`view_roles`, its exaggeration)."""
        self.status.show_legend(self.view_roles(), self.scene.k)

    def _shown_settings(self) -> Settings:
        """The settings of the result on screen (the request's until the first result)."""
        pub = self.state.published
        return pub.settings if pub is not None else self.state.requested

    def _study_event(self, ev: StudyEvent) -> None:
        """This session's study events, to both study panels (each keeps only its own study's)."""
        for panel in (getattr(self, "study", None), getattr(self, "robustness", None)):
            if panel is not None:
                panel.on_event(ev)
        if ev.kind == "done":
            keep_within_budget(self)

    # -- memory (app.guard.memory) ---------------------------------------------------------------
    def memory_bytes(self) -> int:
        """The bytes of result arrays this session holds (app.session.result_budget.held_bytes)."""
        return held_bytes(self)

    def _draw_flights(self, paths) -> None:
        with self.client.atomic():
            self.scene.show_flights(paths)
            self.show_legend()

    # -- from the dispatcher ---------------------------------------------------------------------
    def notify_error(self, message: str) -> None:
        if self.closed:
            return
        with self.state.cond:
            self.state.last_error = message
        notify(self.client, "failed", message)

    def revert_request(self, request_id: int) -> None:
        """The worker refused request ``request_id`` (a synthesis or a flight failed): when it is still the
        newest, the request returns to the last accepted settings and the session's controls with it,
        so that the refused value is not what the next edit (of any field) builds on."""
        with self.state.cond:
            pub = self.state.published
            if pub is None or self.state.request_id != request_id:
                return
            self.state.requested = pub.settings  # no new id: the published result is that request's answer
        self.sync_gui()

    def show_progress(self, busy: bool, fraction: float, text: str) -> None:
        if self.closed:
            return
        with self.state.cond:
            self.state.busy, self.state.progress, self.state.progress_text = busy, fraction, text
        self.status.show_progress(busy, fraction, text)

    def publish(self, pub: Published) -> None:
        """Show ``pub`` in the scene and every panel, atomically (one batch to the browser)."""
        with self._publish_lock, self.client.atomic():
            if self.closed:
                return
            first = self.state.published is None
            self.scene.set_vehicle(vehicle(pub.settings.vehicle).mesh)
            self.scene.show_run(pub.run, pub.single_run)
            self.playback.show_run(pub.run)
            snap = self.compare.published(pub, bool(self.playback.show_single.value))
            self._draw_overlays()
            self.status.show(pub, snap, self.playback.t)
            self.analysis.show(pub, snap)
            self.scene.fit_grid(self.scene.path_points())  # the paths only: never the last grid's axes
            pts = self.scene.points()  # the paths and the axes at their new place
            if first or pub.settings.mission != self.state.published.settings.mission:
                self.scene.fit_client(self.client, pts)  # a new mission: the view framed to it
        with self.state.cond:
            self.state.published = pub
            self.published_count += 1
            self.state.cond.notify_all()
        self.study.redraw()  # the current t_sp marked on the last study
        self.robustness.redraw()  # its flights hidden once they are of an earlier design
        keep_within_budget(self)
        bad = failure_text(snap.metrics)
        if bad is not None:  # a diverged run must not pass for an improvement
            notify(self.client, "failed", f"flight (truth model): {bad}; the linear design checks do not cover this")

    def show_analysis(self, design: Any, analysis: dict) -> None:
        """The dense multiplier check and Table 1 of ``design`` arrived (after its run was shown)."""
        pub = self.state.published
        if pub is None or pub.settings.design != design:
            return  # a newer design is on screen; the dispatcher will analyse that one
        pub.analysis = analysis
        with self._publish_lock, self.client.atomic():
            self.analysis.show(pub, self.compare.current)

    def redraw_overlays(self) -> None:
        """The baseline (pinned, cleared, shown or hidden) redrawn from the Compare panel: no design, no flight."""
        with self._publish_lock, self.client.atomic():
            self._draw_overlays()
            self.compare.refresh(bool(self.playback.show_single.value))

    def _draw_overlays(self) -> None:
        """The time plots (the run, the single-rate run and the baseline overlaid, failure mark, playback
        cursor) and the baseline in 3-D."""
        snap = self.compare.current
        if snap is None:
            return
        base = self.compare.shown_baseline
        base_run = base.run if base is not None else None  # None when dropped past the memory budget
        self.scene.show_baseline(base_run)
        overlays = {"single": snap.single_run, "baseline": base_run}
        self.analysis.draw_runs(snap.run, overlays, snap.metrics.failure_t_s, self.playback.t)
        self.show_legend()

    def tick(self, dt: float) -> None:
        """Advance the playback by ``dt`` s of wall time (the dashboard's playback thread calls it), and show a
        worker's first-run warm-up while it runs (app.runtime.warm)."""
        self.status.show_warm(self.host.dispatcher.warm_ups.text())
        self.playback.tick(dt)
