"""One browser tab's session: its GUI panels, callbacks, scene and publishing (no numerics: core
computes, this shows).

Shape (shared/DESIGN.md, "Dashboard"):

- each browser tab gets a :class:`Session` (app.dashboard.Dashboard makes them, caps their number and
  frees idle ones); its GUI is the client's own (``client.gui``), its 3-D view ``client.scene``, so
  nothing one visitor does changes another's view;
- :class:`app.state.AppState` holds the session's newest request and its last good result;
- GUI callbacks (run by viser in its thread pool) validate the browser's value, build a new
  :class:`app.state.Settings` and record it; nothing else;
- the shared :class:`app.worker.Dispatcher` runs designs and simulations in its worker processes and
  calls :meth:`Session.publish`, which updates the scene and the plots inside ``client.atomic()``;
- the GUI is built from the small tables below (``SEGMENT_FIELDS``, ...).
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
import traceback
import weakref
from pathlib import Path
from typing import Any, Callable

import numpy as np

from app import export, session_file
from app.compare import (FAILURE_SCALE, PLOT_SCALES, ComparePanel, failure_text, flight_verdict, level_norm,
                         time_plots)
from app.gps_study import GpsStudyPanel
from app.robustness import RobustnessPanel
from app.studies import StudyEvent
from app.guard import md_text
from app.memory import SESSION_BUDGET_BYTES, arrays_nbytes, give_back
from app.scene import SceneView
from app.state import (LIMITS, NOISE_FIELDS, AppState, Published, Settings, check_alpha, check_mission, check_range,
                       design_config_for, segment_fields, segment_from_fields)
from app.weights_panel import WeightsPanel, parse_floats
from core import report, style
from core.errors import InputError, MRTrackError
from core.mission import (BUILTIN_MISSIONS, MAX_FILE_BYTES, MAX_NAME_CHARS, Mission, builtin_mission, check_ticks,
                          mission_from_toml)

#: the Segment tab's numeric fields (degrees at the edge): key (its bounds are app.state.LIMITS[key]), label,
#: step, hint
SEGMENT_FIELDS = (
    ("duration", "duration [s]", 0.5, "segment duration (> 0)"),
    ("speed", "speed [m/s]", 0.1, "path speed V"),
    ("gamma_deg", "flight-path angle [deg]", 0.1, "gamma; must lie in the designed alpha range"),
    ("yaw_rate_deg", "yaw rate [deg/s]", 0.1, "helix only"),
    ("psi_ct_deg", "psi_CT [deg]", 1.0, "yaw relative to the path"),
)
BASE_TICKS = ("0.01", "0.02", "0.04")
PLAYBACK_SPEEDS = {"1x": 1.0, "2x": 2.0, "5x": 5.0, "10x": 10.0}
PLOT_HEIGHT = 180
SERIES_COLORS = ("#d64028", "#286ed6", "#2ca02c", "#9467bd")


EDITED = " (edited)"


def edited_name(name: str) -> str:
    """The name of a mission after an edit in the segment editor: "<name> (edited)", once."""
    return name if name.endswith(EDITED) else name[: MAX_NAME_CHARS - len(EDITED)] + EDITED


def mission_label(m: Mission) -> str:
    """What the mission dropdown shows for ``m``: a built-in's name when ``m`` is that built-in, else its
    own name (an upload's, "<name> (edited)"), marked when it would read as a built-in's."""
    if m.name in BUILTIN_MISSIONS and m == builtin_mission(m.name):
        return m.name
    name = m.name or "(unnamed)"
    return name + " (file)" if name in BUILTIN_MISSIONS else name


#: marks the status block, for STICKY_CSS
STATUS_MARK = "<span id='status'></span>"
#: the status block stays at the top of the GUI panel when the panel scrolls (its wrappers must not clip)
STICKY_CSS = ("<style>.mantine-ScrollArea-viewport div:has(#status):not(.mantine-ScrollArea-content) { overflow: clip !important; min-width: 0; }"
              ".mantine-ScrollArea-viewport div:has(> p #status)"
              " { position: sticky; top: 0; z-index: 4; background: var(--mantine-color-body, #fff);"
              " box-shadow: 0 2px 3px rgba(0,0,0,0.08); }</style>")


GIF_FRAMES, GIF_FPS, GIF_MAX_PX = 40, 10.0, 640  # 4 s of animation at 10 frames a second
#: the largest render decoded in the server (64 MB as RGBA; the guard takes a reply only at the size asked)
MAX_RENDER_PIXELS = 4096 * 4096
RENDER_TIMEOUT_S = 20.0  # a browser that does not answer a render request within this is an export failure
PLOT_POINTS = 1000  # samples per plotted series at most (the page draws some 360 px)
STRIP_HEIGHT = 130  # the |p_E|(t) strip under the status line [px]
#: the playback cursor in the time plots: a vertical spike on the fixed mark scale (app.compare.FAILURE_SCALE,
#: range [0, 1]) at t_now, below the range (clipped away) elsewhere. Finite everywhere: a series on the y scale
#: that starts with NaN blanks a uPlot plot, and one with NaN gaps is dropped where uPlot thins a dense series.
CURSOR_SERIES = {"label": "playback t", "stroke": style.hex_color("marker"), "width": 1.5, "scale": FAILURE_SCALE}


def thinned_series(data: tuple[np.ndarray, ...], fixed: tuple[bool, ...]) -> tuple[np.ndarray, ...]:
    """``data`` = (x, *ys) thinned to some PLOT_POINTS samples, keeping the last one and the peak of every
    fixed-scale mark series (``fixed[i]`` True for ys[i]). Thinning thinned data changes nothing."""
    x = np.asarray(data[0], dtype=float)
    ys = [np.asarray(y, dtype=float) for y in data[1:]]
    n = len(x)
    if not n:
        return (x,) + tuple(ys)
    keep = [np.arange(0, n, max(1, n // PLOT_POINTS)), [n - 1]]
    keep += [[int(np.argmax(y))] for y, f in zip(ys, fixed) if f]
    idx = np.unique(np.concatenate(keep))
    return (x[idx],) + tuple(y[idx] for y in ys)


def with_cursor(data: tuple[np.ndarray, ...], fixed: tuple[bool, ...], t_now: float) -> tuple[np.ndarray, ...]:
    """uPlot data (x, *ys, cursor) of one time plot: ``data`` thinned (:func:`thinned_series`), two samples at
    ``t_now`` inserted (the y-scale series interpolated there, so their lines are unchanged; marks at -1,
    below their range), and the cursor series: 1 (the top of the mark scale) at those two, -1 elsewhere."""
    x, *ys = thinned_series(data, fixed)
    if not len(x):
        return (x,) + tuple(ys) + (x.copy(),)
    t = x
    tc = float(np.clip(t_now, t[0], t[-1]))
    k = int(np.searchsorted(t, tc))
    out = [np.concatenate([t[:k], [tc, tc], t[k:]])]
    for y, f in zip(ys, fixed):
        v = -1.0 if f else float(np.interp(tc, t, y))
        out.append(np.concatenate([y[:k], [v, v], y[k:]]))
    cursor = np.full(len(out[0]), -1.0)
    cursor[k], cursor[k + 1] = 1.0, 1.0
    out.append(cursor)
    return tuple(out)


def strip_data(run: Any, single_run: Any | None) -> tuple[np.ndarray, ...]:
    """The |p_E|(t) strip's data: t and |p_E| of ``run`` and, when flown, on the same ticks, of
    ``single_run`` (a run that stopped early ends in a gap), thinned to PLOT_POINTS samples."""
    t = np.asarray(run.t, dtype=float)
    multi = np.linalg.norm(np.asarray(run.p_E, dtype=float), axis=1)
    if single_run is None:
        return thinned_series((t, multi), (False,))
    ts = np.asarray(single_run.t, dtype=float)
    ys = np.linalg.norm(np.asarray(single_run.p_E, dtype=float), axis=1)
    single = ys if len(ts) == len(t) and np.array_equal(ts, t) else np.interp(t, ts, ys, right=np.nan)
    return thinned_series((t, multi, single), (False, False))


#: the strip's series: time, the multi-rate and the single-rate |p_E|
STRIP_SERIES = ({"label": "t [s]"}, {"label": "multi-rate", "stroke": style.hex_color("multirate"), "width": 1.5},
                {"label": "single-rate", "stroke": style.hex_color("single"), "width": 1.5})


def tracking_text(snap: Any, position_period: float) -> str:
    """The status line's tracking metric: RMS and peak |p_E| of the multi-rate run and, when flown, of the
    single-rate run, with their ratio (what the slower GPS costs); core.metrics computed them."""
    m = snap.metrics
    text = (f"tracking, RMS / peak |p_E|: multi-rate <span id='rms-multi'>{m.rms_p_E_m:.3g}</span> / "
            f"{m.peak_p_E_m:.3g} m")
    s = snap.single_metrics
    if s is None:
        return text + " (turn on the single-rate run to compare)"
    ratio = m.rms_p_E_m / s.rms_p_E_m if s.rms_p_E_m > 0 else math.inf
    return (text + f", single-rate <span id='rms-single'>{s.rms_p_E_m:.3g}</span> / {s.peak_p_E_m:.3g} m: "
            f"**<span id='rms-ratio'>{ratio:.3g}</span>x** the RMS error with GPS every {position_period:g} s")


def table1_marked(periods: np.ndarray, norms: np.ndarray, current: float, current_norm: float):
    """Table 1 plot data (periods, norms, marker): the marker series is NaN except at the current GPS
    period (inserted when it is not one of Table 1's periods, the norms NaN there), where it is the
    current design's H2 norm at alpha = 0."""
    p, n = np.asarray(periods, dtype=float), np.asarray(norms, dtype=float)
    hit = np.flatnonzero(np.isclose(p, current, rtol=0, atol=1e-9))
    if not len(hit):
        k = int(np.searchsorted(p, current))
        p, n = np.insert(p, k, current), np.insert(n, k, np.nan)
        hit = [k]
    mark = np.full(len(p), np.nan)
    mark[hit[0]] = current_norm
    return p, n, mark


def legend_html() -> str:
    """The 3-D view's legend (fixed at the bottom left of the window, over the scene), in core.style's
    colours: line swatches for the paths (the baseline dashed), a dot for the GPS fixes."""
    rows = []
    for role in ("reference", "multirate", "single", "baseline", "gps"):
        c = style.hex_color(role)
        if role == "gps":
            swatch = f"<span style='display:inline-block;width:8px;height:8px;border-radius:4px;background:{c};margin:0 9px'></span>"
        else:
            line = "dashed" if role == "baseline" else "solid"
            swatch = f"<span style='display:inline-block;width:26px;border-top:3px {line} {c};vertical-align:middle'></span>"
        rows.append(f"<div data-role='{role}' style='white-space:nowrap'>{swatch} {style.LABELS[role]}</div>")
    return (STICKY_CSS + "<div id='legend3d' style='position:fixed;left:12px;top:12px;z-index:5;padding:6px 10px;"
            "background:rgba(255,255,255,0.88);border-radius:6px;font-size:12px;line-height:18px;color:#222'>"
            + "".join(rows) + "</div>")


class Session:
    """One browser tab: its settings, result, GUI, scene and camera (module docstring)."""

    def __init__(self, host: Any, client: Any, settings: Settings) -> None:
        """Build ``client``'s GUI and scene and send the first request. ``host`` is the
        app.dashboard.Dashboard: its dispatcher, study runner, guard and export folder are shared."""
        self.host, self.client = host, client
        self.export_dir = host.export_dir
        self.state = host.dispatcher.new_state(settings)
        self._local = threading.local()  # .syncing: the server is writing GUI values, ignore the callbacks
        self._publish_lock = threading.Lock()
        self.published_count = 0
        self.closed = False
        # the last value taken from its browser (app.guard's on_accept) or camera move: idle sessions are freed
        self.last_active = time.monotonic()
        self.scene = SceneView(client)
        self._segment = 0
        self._series: dict = {}  # Fig. 6 plot title -> (t, [series]) of the shown run, thinned
        self._cursor_drawn = 0.0
        # one background study at a time across the tabs (GPS-period study, Monte Carlo), and across the
        # sessions: this session's share of the dashboard's runner (app/studies.py)
        self.studies = host.studies.owner(self._study_event)
        self._build_gui()
        self._sync_gui_from(self.state.requested)
        me = weakref.ref(self)  # the client keeps its camera callbacks: a freed session must not stay alive in one
        client.camera.on_update(lambda _: (s := me()) is not None and s.touch())
        host.dispatcher.attach(self.state, self)
        self.state.request(self.state.requested)  # request id 1: the initial mission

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
        """End the session (idempotent): no more requests served or studies run for it, its results
        dropped. With ``note`` (the browser is still there: an idle session) its GUI and scene are
        cleared and ``note`` is shown instead."""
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
        give_back()  # its arrays' memory back to the system, not kept in the heap
        if note is not None:  # the browser is still there: its GUI and scene (and their callbacks) cleared
            with self._publish_lock:
                try:
                    self.client.gui.reset()
                    self.client.scene.reset()
                    self.client.gui.add_markdown(note)
                except Exception:  # the browser went away meanwhile
                    pass

    # -- GUI construction ----------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.client.gui
        gui.configure_theme(control_width="large", dark_mode=False)
        self._status_main, self._status_busy = "**starting:** designing the paper-ramp family ...", ""
        self.status = gui.add_markdown(STATUS_MARK + self._status_main)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.progress_md = gui.add_markdown("", visible=False)
        # the first view's strip: |p_E|(t) of both runs, right under the status line (no scrolling)
        self.strip = gui.add_uplot((np.array([0.0, 1.0]), np.zeros(2), np.zeros(2)), STRIP_SERIES,
                                   title="|p_E|(t) [m]", scales={"x": {"time": False, "auto": True}},
                                   height=STRIP_HEIGHT)
        self.legend = gui.add_html(legend_html())
        self.scale_note = gui.add_html(self.scene.note_html())  # "deviation from the reference x20", under the legend
        with gui.add_folder("Playback"):
            self.time_slider = gui.add_slider("time [s]", 0.0, 60.0, 0.02, 0.0)
            self.play = gui.add_checkbox("play", False)
            self.play_speed = gui.add_dropdown("playback speed", tuple(PLAYBACK_SPEEDS), initial_value="5x")
            self.show_single = gui.add_checkbox("single-rate run", False, hint="also design and fly with position at the base tick")
            self.show_gps = gui.add_checkbox("GPS fixes", True)
            self.exaggerate = gui.add_checkbox(SceneView.EXAGGERATE_LABEL, self.scene.k != 1.0, hint=SceneView.EXAGGERATE_HINT)
            self.follow = gui.add_checkbox("follow helicopter", False, hint="during playback, keep the helicopter "
                                           "at the centre of your view")
            self.fit_view = gui.add_button("fit view", hint="frame the whole mission in your view")
        self.fit_view.on_click(lambda e: self.state.published is not None and self.scene.fit_client(self.client))
        self.follow.on_update(lambda e: self._edit(e, self._follow_now))
        self.time_slider.on_update(lambda e: self._edit(e, self._set_time))
        self.show_single.on_update(lambda e: self._edit(e, lambda: self.state.update(single_rate=bool(self.show_single.value))))
        self.show_gps.on_update(lambda e: self._set_gps_visible())
        self.exaggerate.on_update(lambda e: self._edit(e, lambda: self.scene.exaggerate(
            bool(self.exaggerate.value), self.scale_note, self.client if self.follow.value else None)))
        tabs = gui.add_tab_group()
        with tabs.add_tab("Mission"):
            self._build_mission_tab(gui)
        with tabs.add_tab("Sensors"):
            self._build_sensors_tab(gui)
        with tabs.add_tab("Design"):
            self._build_design_tab(gui)
        with tabs.add_tab("Analysis"):
            self._build_analysis_tab(gui)
        with tabs.add_tab("Compare"):
            self.compare = ComparePanel(gui, self._edit, self._restore_settings, self.redraw_overlays)
            self._build_session_controls(gui)
        with tabs.add_tab("Robustness"):
            self.robustness = RobustnessPanel(gui, self._edit, self._shown_settings, self.studies,
                                              self._draw_flights, height=PLOT_HEIGHT)
        with tabs.add_tab("Export"):
            self._build_export_tab(gui)

    def _build_mission_tab(self, gui) -> None:
        self.builtin = gui.add_dropdown("built-in mission", tuple(BUILTIN_MISSIONS), initial_value="paper-ramp")
        # built-ins by name only: a value that names a file is refused (files come in by upload)
        self.builtin.on_update(lambda e: self._edit(e, self._choose_mission))
        self.upload = gui.add_upload_button("load mission TOML", mime_type=".toml,text/plain")
        self.upload.on_upload(lambda e: self._edit(e, self._load_uploaded))
        self.design_speed = gui.add_number("design speed [m/s]", 1.0, min=LIMITS["speed"][0], max=LIMITS["speed"][1], step=0.1,
                                           hint="the speed phi_0 the family is designed for")
        self.design_speed.on_update(lambda e: self._edit(e, self._set_design_speed))
        self.segments_md = gui.add_markdown("")
        self.seg_select = gui.add_dropdown("segment", ("1",), initial_value="1")
        self.seg_select.on_update(lambda e: self._edit(e, self._select_segment))
        self.seg_kind = gui.add_dropdown("kind", ("line", "helix"), initial_value="line")
        self.seg_kind.on_update(lambda e: self._edit(e, self._edit_segment))
        self.seg_fields = {}
        for key, label, step, hint in SEGMENT_FIELDS:
            lo, hi = LIMITS[key]
            h = gui.add_number(label, float(np.clip(0.0, lo, hi)), min=lo, max=hi, step=step, hint=hint)
            h.on_update(lambda e: self._edit(e, self._edit_segment))
            self.seg_fields[key] = h
        buttons = gui.add_button_group("segments", ("add", "remove", "up", "down"))
        buttons.on_click(lambda e: self._edit(e, lambda: self._segment_action(e.target.value)))

    def _build_sensors_tab(self, gui) -> None:
        self.base_tick = gui.add_dropdown("base tick t_s [s]", BASE_TICKS, initial_value="0.02")
        self.base_tick.on_update(lambda e: self._edit(e, self._set_base_tick))
        self.pos_period = gui.add_slider("GPS period [s]", 0.02, 0.02 * LIMITS["position_ticks"][1], 0.02, 0.4,
                                         hint="GPS sampling period, a multiple of the base tick")
        self.pos_period.on_update(lambda e: self._edit(e, self._set_position_period))
        self.noise = gui.add_checkbox("sensor noise", False)
        self.noise.on_update(lambda e: self._edit(e, lambda: self.state.update(noise=bool(self.noise.value))))
        self.noise_fields = []
        for (label, to_si), level in zip(NOISE_FIELDS, self.state.requested.noise_std):
            h = gui.add_number(label, round(level / to_si, 6), min=LIMITS[label][0], max=LIMITS[label][1],
                               step=1e-3, hint="standard deviation of the white measurement noise (paper Sec. V.E)")
            h.on_update(lambda e: self._edit(e, self._set_noise_levels))
            self.noise_fields.append(h)
        self.seed = gui.add_number("seed", 0, min=LIMITS["seed"][0], max=LIMITS["seed"][1], step=1)
        self.seed.on_update(lambda e: self._edit(e, lambda: self.state.update(
            seed=int(check_range("seed", self.seed.value)))))

    def _set_noise_levels(self) -> None:
        levels = tuple(check_range(label, h.value) * to_si for (label, to_si), h in zip(NOISE_FIELDS, self.noise_fields))
        self.state.update(noise_std=levels)

    def _build_design_tab(self, gui) -> None:
        self.weights = WeightsPanel(gui, self._edit, lambda: self.state.requested.design.weights,
                                    self._set_weights)
        self.alpha_grid = gui.add_text("alpha grid [deg]", "", hint="flight-path angles of the design grid points")
        self.alpha_grid.on_update(lambda e: self._edit(e, self._set_alpha_grid))

    def _build_analysis_tab(self, gui) -> None:
        self.analysis_md = gui.add_markdown("")
        x_scale = {"x": {"time": False, "auto": True}}
        self.plots = {}
        for title, _, _, labels, _ in report.FIG6_GROUPS:
            series = ({"label": "t [s]"},) + tuple(
                {"label": lab, "stroke": SERIES_COLORS[i % 4], "width": 1.5} for i, lab in enumerate(labels)) + (
                CURSOR_SERIES,)
            data = (np.zeros(2),) + tuple(np.zeros(2) for _ in labels) + (np.full(2, -1.0),)
            # PLOT_SCALES: x, and the fixed scale of the failure mark and the cursor (app.compare)
            self.plots[title] = gui.add_uplot(data, series, title=title, scales=PLOT_SCALES, height=PLOT_HEIGHT)
        self.table1_plot = gui.add_uplot(
            (np.array([0.02, 0.4]), np.zeros(2), np.full(2, np.nan)),
            ({"label": "GPS period [s]"}, {"label": "H2 norm", "stroke": style.hex_color("multirate"), "width": 2,
                                                  "points": {"show": True, "size": 7}, "spanGaps": True},
             {"label": "this design", "stroke": "#111111", "width": 0,
              "points": {"show": True, "size": 13, "fill": style.hex_color("multirate"), "stroke": "#111111"}}),
            title="Table 1: H2 norm vs GPS period", scales=x_scale, height=PLOT_HEIGHT)
        self.mult_plot = gui.add_uplot(
            (np.zeros(2), np.zeros(2), np.ones(2)),
            ({"label": "alpha [deg]"}, {"label": "largest |multiplier|", "stroke": "#286ed6", "width": 2},
             {"label": "stability limit", "stroke": "#888888", "width": 1, "dash": [5, 5]}),
            title="largest closed-loop multiplier vs alpha", scales=x_scale, height=PLOT_HEIGHT)
        self.study = GpsStudyPanel(gui, self._edit, self._shown_settings, height=PLOT_HEIGHT,
                                   runner=self.studies)

    def _study_event(self, ev: StudyEvent) -> None:
        """This session's study events, to both study panels (each keeps only its own study's)."""
        for panel in (getattr(self, "study", None), getattr(self, "robustness", None)):
            if panel is not None:
                panel.on_event(ev)
        if ev.kind == "done":
            self._keep_within_budget()

    # -- memory (app.memory) ---------------------------------------------------------------
    def memory_bytes(self) -> int:
        """The bytes of result arrays this session holds: the current run and its single-rate twin, the
        pinned baseline (thinned), the studies' results (the history holds no runs)."""
        pub = self.state.published
        n = 0 if pub is None else sum(r.nbytes for r in (pub.run, pub.single_run) if r is not None)
        base = self.compare.baseline
        n += base.nbytes if base is not None else 0
        return n + arrays_nbytes(self.robustness.result) + arrays_nbytes(self.study.result)

    def _keep_within_budget(self) -> None:
        """Past SESSION_BUDGET_BYTES, drop the baseline's runs (its metrics stay in the table), then the
        Monte Carlo's paths (its numbers stay), each with a note."""
        budget = SESSION_BUDGET_BYTES
        base = self.compare.baseline
        if self.memory_bytes() > budget and base is not None and base.run is not None:
            self.compare.baseline = base.light()
            self.redraw_overlays()
            self.client.add_notification("Baseline overlay dropped", f"this session's results exceed its memory "
                                         f"budget of {budget / 2**20:.0f} MB: the baseline keeps its metrics only",
                                         color="yellow", auto_close_seconds=10.0)
        r = self.robustness.result
        if self.memory_bytes() > budget and r is not None and r.get("paths") is not None:
            self.robustness.result = dict(r, paths=None)
            self.robustness.redraw()
            self.client.add_notification("Monte Carlo flights dropped", f"this session's results exceed its memory "
                                         f"budget of {budget / 2**20:.0f} MB: the tab keeps the numbers only",
                                         color="yellow", auto_close_seconds=10.0)
        # no heap trim here (it costs ~0.1 s after large frees, on every publish): with the mmap threshold
        # pinned (app.memory), a replaced run's arrays go back to the system as they are freed

    def _draw_flights(self, paths) -> None:
        with self.client.atomic():
            self.scene.show_flights(paths)

    def _shown_settings(self) -> Settings:
        """The settings of the result on screen (the request's until the first result)."""
        pub = self.state.published
        return pub.settings if pub is not None else self.state.requested

    def _build_session_controls(self, gui) -> None:
        with gui.add_folder("Session"):
            self.save_session = gui.add_button("save session", hint="the full settings as a TOML file")
            self.save_session.on_click(lambda e: self._export(e, self.export_session))
            self.load_session = gui.add_upload_button("load session TOML", mime_type=".toml,text/plain")
            self.load_session.on_upload(lambda e: self._edit(e, self._load_session))
            self.session_md = gui.add_markdown("mission, sensors, weights and alpha grid in one file")

    def export_session(self, client) -> Path:
        text = session_file.session_toml(self.state.requested)
        stem = export.file_stem(str(self.export_name.value), self.state.requested.mission.name)
        path = self._offer(client, stem + "-session.toml", text.encode())
        self.session_md.content = f"saved {md_text(path.name)}"
        return path

    def _load_session(self) -> None:
        f = self.load_session.value
        name = export.sanitize(f.name)
        settings = session_file.session_from_toml(f.content, self.state.requested, source=name)
        self._restore_settings(settings)
        self.session_md.content = f"loaded {md_text(name)}"

    def _build_export_tab(self, gui) -> None:
        self.export_name = gui.add_text("file name", "", hint="the files' name; empty: the mission's name")
        px_lo, px_hi = LIMITS["png_px"]
        self.render_w = gui.add_number("PNG width [px]", 1280, min=px_lo, max=px_hi, step=1)
        self.render_h = gui.add_number("PNG height [px]", 720, min=px_lo, max=px_hi, step=1)
        specs: tuple[tuple[str, Callable[[Any], None]], ...] = (
            ("3-D view (PNG)", self.export_view),
            ("figures (PNG)", lambda c: self.export_figures(c, "png")),
            ("figures (PDF)", lambda c: self.export_figures(c, "pdf")),
            ("run (.npz + JSON)", self.export_run),
            ("maneuver (GIF)", self.export_animation),
        )
        for label, fn in specs:
            b = gui.add_button(label)
            b.on_click(lambda e, fn=fn: self._export(e, fn))
        self.export_progress = gui.add_progress_bar(0.0, visible=False, animated=False)
        self.export_md = gui.add_markdown("each export downloads at once; a copy stays in the server's export folder")
        self._exporting = threading.Lock()  # one export of this session at a time (app.export_runner: of all, too)

    # -- callbacks: validate, record, nothing else ---------------------------------------------
    def _edit(self, event, fn: Callable[[], Any]) -> None:
        """Run a GUI edit: ignore the server's own writes; an InputError becomes a notification to the
        browser that sent it (its value may quote what that browser typed) and the controls return to
        the last accepted settings."""
        if getattr(self._local, "syncing", False) or self.closed:
            return
        try:
            fn()
        except MRTrackError as exc:
            with self.state.cond:
                self.state.last_error = str(exc)
            client = getattr(event, "client", None)
            if client is not None:
                client.add_notification("Rejected", str(exc), color="red", auto_close_seconds=10.0)
            self._sync_gui_from(self.state.requested)

    def _set_mission(self, mission: Mission, keep_segment: bool = False) -> None:
        check_mission(mission)  # the editor's limits, for uploads and edits alike
        check_ticks(mission, self.state.requested.design.base_period)
        check_alpha(mission, self.state.requested.design.alpha_grid_deg)  # refused now, never recorded
        with self.state.cond:
            s = self.state.requested
            design = design_config_for(mission, s.design)
            self.state.request(dataclasses.replace(s, mission=mission, design=design))
        if not keep_segment:
            self._segment = 0
        self._sync_gui_from(self.state.requested)

    def _choose_mission(self) -> None:
        """A built-in by name; the entry naming the current edited or uploaded mission keeps it."""
        if self.builtin.value == mission_label(self.state.requested.mission):
            return
        self._set_mission(builtin_mission(self.builtin.value))

    def _load_uploaded(self) -> None:
        f = self.upload.value
        name = export.sanitize(f.name)
        if len(f.content) > MAX_FILE_BYTES:  # the guard refused it already on the way in; twice is cheap
            raise InputError(f"mission file {name} is {len(f.content)} bytes; the limit is {MAX_FILE_BYTES} bytes")
        try:
            text = f.content.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"mission file {name} is not UTF-8 text (a binary file?)") from None
        self._set_mission(mission_from_toml(text, source=name))

    def _set_design_speed(self) -> None:
        v = check_range("speed", self.design_speed.value, " m/s")
        m = self.state.requested.mission
        self._set_mission(dataclasses.replace(m, name=edited_name(m.name), design_speed=v), keep_segment=True)

    def _select_segment(self) -> None:
        n = len(self.state.requested.mission.segments)
        value = str(self.seg_select.value)
        if not value.isdigit() or not 1 <= int(value) <= n:
            raise InputError(f"segment {value!r} does not exist: the mission has segments 1 to {n}")
        self._segment = int(value) - 1
        self._sync_gui_from(self.state.requested)

    def _edit_segment(self) -> None:
        fields = {k: h.value for k, h in self.seg_fields.items()}
        fields["kind"] = self.seg_kind.value
        if fields["kind"] == "helix" and fields["yaw_rate_deg"] == 0:
            fields["yaw_rate_deg"] = 10.0
        seg = segment_from_fields(fields)
        m = self.state.requested.mission
        i = min(self._segment, len(m.segments) - 1)
        segs = list(m.segments)
        segs[i] = seg
        self._set_mission(dataclasses.replace(m, name=edited_name(m.name), segments=tuple(segs)), keep_segment=True)

    def _segment_action(self, action: str) -> None:
        m = self.state.requested.mission
        segs = list(m.segments)
        i = min(self._segment, len(segs) - 1)
        if action == "add":
            segs.insert(i + 1, segs[i])
            i += 1
        elif action == "remove":
            if len(segs) == 1:
                raise InputError("a mission needs at least one segment: the last one cannot be removed")
            segs.pop(i)
            i = min(i, len(segs) - 1)
        elif action in ("up", "down"):
            j = i - 1 if action == "up" else i + 1
            if 0 <= j < len(segs):
                segs[i], segs[j] = segs[j], segs[i]
                i = j
        else:
            raise InputError(f"segment action {action!r} is unknown")
        self._segment = i
        self._set_mission(dataclasses.replace(m, name=edited_name(m.name), segments=tuple(segs)), keep_segment=True)

    def _set_base_tick(self) -> None:
        if self.base_tick.value not in BASE_TICKS:
            raise InputError(f"base tick {self.base_tick.value!r} s is not one of {', '.join(BASE_TICKS)}")
        base = float(self.base_tick.value)
        check_ticks(self.state.requested.mission, base)
        ticks = int(np.clip(round(self.state.requested.design.position_period / base), *LIMITS["position_ticks"]))
        self.state.update_design(base_period=base, position_period=round(ticks * base, 12))
        self._sync_gui_from(self.state.requested)

    def _set_position_period(self) -> None:
        base = self.state.requested.design.base_period
        v = float(self.pos_period.value)
        ticks = round(v / base) if math.isfinite(v) else 0
        lo, hi = LIMITS["position_ticks"]
        if not lo <= ticks <= hi or abs(ticks * base - v) > 1e-6 * max(1.0, v):
            raise InputError(f"GPS period = {v!r} s is not {lo} to {hi} base ticks of {base:g} s")
        self.state.update_design(position_period=round(ticks * base, 12))

    def _set_weights(self, weights) -> None:
        self.state.update_design(weights=weights)  # H2Weights names a bad entry, DesignConfig a wrong length later
        self._local.syncing = True
        try:
            self.weights.sync(self.state.requested.design.weights)
        finally:
            self._local.syncing = False

    def _set_alpha_grid(self) -> None:
        grid = parse_floats("alpha grid", self.alpha_grid.value, 3, 40)
        if any(abs(g) >= 80 for g in grid):
            raise InputError(f"alpha grid {self.alpha_grid.value!r}: every angle must lie within (-80, 80) deg")
        check_alpha(self.state.requested.mission, grid)
        self.state.update_design(alpha_grid_deg=tuple(sorted(set(grid))))

    def _set_time(self) -> None:
        t = float(self.time_slider.value)
        if not math.isfinite(t):
            raise InputError(f"time = {self.time_slider.value!r} s is not a finite number")
        self.scene.set_time(t)  # set_time clips to the run
        self._follow_now()
        # the plots' cursor: at most 4 redraws a second while playing (each sends the plots' data)
        if self._series and (not self.play.value or time.monotonic() - self._cursor_drawn > 0.25):
            self._draw_time_plots(t)

    def _follow_now(self) -> None:
        if self.follow.value and self.scene.run is not None:
            self.scene.follow(self.client)

    def _set_gps_visible(self) -> None:
        h = self.scene.handles.get("gps")
        if h is not None:
            h.visible = bool(self.show_gps.value)

    # -- writing the GUI from state (server side; callbacks ignored meanwhile) ----------------------
    def _sync_gui_from(self, s: Settings) -> None:
        self._local.syncing = True
        try:
            m = s.mission
            n = len(m.segments)
            i = min(self._segment, n - 1)
            self.seg_select.options = tuple(str(k + 1) for k in range(n))
            self.seg_select.value = str(i + 1)
            f = segment_fields(m.segments[i])
            self.seg_kind.value = f["kind"]
            for k, h in self.seg_fields.items():
                h.value = round(f[k], 6)
            self.seg_fields["yaw_rate_deg"].disabled = f["kind"] != "helix"
            self.design_speed.value = float(m.design_speed)
            label = mission_label(m)
            options = tuple(BUILTIN_MISSIONS) + (() if label in BUILTIN_MISSIONS else (label,))
            if tuple(self.builtin.options) != options:
                if self.builtin.value not in options:
                    self.builtin.value = next(iter(BUILTIN_MISSIONS))
                self.builtin.options = options
            self.builtin.value = label
            rows = ["| # | kind | T [s] | V [m/s] | gamma [deg] | yaw rate [deg/s] |", "|---|---|---|---|---|---|"]
            for k, seg in enumerate(m.segments):
                g = segment_fields(seg)
                mark = "**" if k == i else ""
                rows.append(f"| {mark}{k + 1}{mark} | {g['kind']} | {g['duration']:g} | {g['speed']:g} | "
                            f"{g['gamma_deg']:.4g} | {g['yaw_rate_deg']:.4g} |")
            self.segments_md.content = f"**{md_text(m.name)}** ({m.duration:g} s)\n\n" + "\n".join(rows)
            d = s.design
            self.base_tick.value = f"{d.base_period:g}" if f"{d.base_period:g}" in BASE_TICKS else self.base_tick.value
            self.pos_period.min = d.base_period
            self.pos_period.step = d.base_period
            self.pos_period.max = round(LIMITS["position_ticks"][1] * d.base_period, 12)
            self.pos_period.value = d.position_period
            self.weights.sync(d.weights)
            self.alpha_grid.value = ", ".join(f"{a:g}" for a in d.alpha_grid_deg)
        finally:
            self._local.syncing = False

    # -- from the dispatcher ---------------------------------------------------------------------
    def notify_error(self, message: str) -> None:
        if self.closed:
            return
        with self.state.cond:
            self.state.last_error = message
        self.client.add_notification("Rejected", message, color="red", auto_close_seconds=10.0)

    def revert_request(self, request_id: int) -> None:
        """The worker refused request ``request_id`` (a synthesis or a flight failed): when it is still the
        newest, the request returns to the last accepted settings and the session's controls with it,
        so that the refused value is not what the next edit (of any field) builds on."""
        with self.state.cond:
            pub = self.state.published
            if pub is None or self.state.request_id != request_id:
                return
            self.state.requested = pub.settings  # no new id: the published result is that request's answer
        self._sync_gui_from(pub.settings)

    def show_progress(self, busy: bool, fraction: float, text: str) -> None:
        if self.closed:
            return
        with self.state.cond:
            self.state.busy, self.state.progress, self.state.progress_text = busy, fraction, text
        pct = float(np.clip(100.0 * fraction, 0.0, 100.0))
        self.progress.visible = busy
        self.progress.value = pct
        self.progress_md.visible = busy
        if busy:
            self.progress_md.content = f"*working: {md_text(text)} ({pct:.0f} %)*"
        self._status_busy = self.progress_md.content if busy else ""
        self._show_status()

    def _show_status(self) -> None:
        """The status line, and while a job runs its progress, in the one block that stays at the top of
        the panel when it is scrolled (STICKY_CSS)."""
        busy = f"  \n{self._status_busy}" if self._status_busy else ""
        self.status.content = STATUS_MARK + self._status_main + busy

    def publish(self, pub: Published) -> None:
        """Show ``pub`` in the scene and the plots, atomically (one batch to the browser)."""
        run = pub.run
        with self._publish_lock, self.client.atomic():
            if self.closed:
                return
            first = self.state.published is None
            self.scene.show_run(run, pub.single_run)
            self._set_gps_visible()
            t_end = float(run.t[-1]) if len(run.t) else 0.0
            self.time_slider.max = max(t_end, 0.02)
            self.time_slider.value = min(float(self.time_slider.value), t_end)
            self.scene.set_time(float(self.time_slider.value))
            snap = self.compare.published(pub, bool(self.show_single.value))
            data = strip_data(run, pub.single_run)
            self.strip.series, self.strip.data = STRIP_SERIES[:len(data)], data
            self._draw_overlays()
            self._analysis_plots(pub.analysis, pub)
            self._status_main = self._status_text(pub)
            self._show_status()
            self.analysis_md.content = self._analysis_text(pub)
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
        self._keep_within_budget()
        bad = failure_text(snap.metrics)
        if bad is not None:  # a diverged run must not pass for an improvement (issue #15, item 5)
            self.client.add_notification("Flight failed", f"flight (truth model): {bad}; the linear design checks "
                                         "do not cover this", color="red", auto_close_seconds=10.0)

    def redraw_overlays(self) -> None:
        """The baseline (pinned, cleared, shown or hidden) redrawn from what the Compare panel holds:
        no design, no flight."""
        with self._publish_lock, self.client.atomic():
            self._draw_overlays()
            self.compare.refresh(bool(self.show_single.value))

    def _draw_overlays(self) -> None:
        """The time plots (current run, baseline dashed, failure mark, playback cursor) and the baseline in 3-D."""
        snap = self.compare.current
        if snap is None:
            return
        base = self.compare.shown_baseline
        if base is not None and base.run is None:  # dropped past the memory budget: its metrics only
            base = None
        self.scene.show_baseline(base.run if base is not None else None)
        self._series = {}
        for (title, handle), (shown, data, series) in zip(
                self.plots.items(), time_plots(snap.run, base, snap.metrics.failure_t_s, SERIES_COLORS)):
            t_end = float(data[0][-1]) if len(data[0]) else 1.0
            handle.scales = dict(PLOT_SCALES, x={"time": False, "range": [0.0, 1.04 * t_end]})
            handle.series = tuple(series) + (CURSOR_SERIES,)
            handle.title = shown
            fixed = tuple(ser.get("scale") == FAILURE_SCALE for ser in series[1:])
            self._series[title] = (thinned_series(data, fixed), fixed)  # kept thinned: the cursor redraws from it
        self._draw_time_plots(float(self.time_slider.value))

    def _restore_settings(self, settings: Settings) -> None:
        """A history entry's settings become the request again (its design is cached)."""
        check_mission(settings.mission)
        check_ticks(settings.mission, settings.design.base_period)
        self.state.request(settings)
        self._segment = 0
        self._sync_gui_from(self.state.requested)
        self._local.syncing = True
        try:  # what _sync_gui_from leaves alone: the simulation options
            s = self.state.requested
            self.noise.value, self.seed.value, self.show_single.value = s.noise, s.seed, s.single_rate
            for (label, to_si), h, level in zip(NOISE_FIELDS, self.noise_fields, s.noise_std):
                h.value = round(level / to_si, 6)
        finally:
            self._local.syncing = False

    def show_analysis(self, design: Any, analysis: dict) -> None:
        """The dense multiplier check and Table 1 of ``design`` arrived (after its run was shown)."""
        pub = self.state.published
        if pub is None or pub.settings.design != design:
            return  # a newer design is on screen; the dispatcher will analyse that one
        pub.analysis = analysis
        with self._publish_lock, self.client.atomic():
            self._analysis_plots(analysis)
            self.analysis_md.content = self._analysis_text(pub)

    def _analysis_plots(self, analysis: dict | None, pub: Published | None = None) -> None:
        if not analysis:
            return
        a, r = (np.asarray(v, dtype=float) for v in analysis["dense"])
        self.mult_plot.data = (np.degrees(a), r, np.ones_like(r))
        periods, norms = (np.asarray(v, dtype=float) for v in analysis["table1"])
        pub = pub or self.state.published
        if pub is None:
            self.table1_plot.data = (periods, norms, np.full_like(norms, np.nan))
            return
        self.table1_plot.data = table1_marked(periods, norms, pub.settings.design.position_period,
                                              level_norm(pub.family))
        top = float(np.nanmax(self.table1_plot.data[1:]))
        right = float(np.max(self.table1_plot.data[0]))
        # room right of the last period and above the top norm: no marker or tick label cut at the edge
        self.table1_plot.scales = {"x": {"time": False, "range": [0.0, 1.08 * right]},
                                   "y": {"range": [0.9 * float(np.nanmin(self.table1_plot.data[1:])), 1.12 * top]}}

    def _draw_time_plots(self, t_now: float) -> None:
        """The Fig. 6 plots of the shown run with the playback cursor at ``t_now`` (thinned for the page)."""
        for title, (data, fixed) in self._series.items():
            self.plots[title].data = with_cursor(data, fixed, t_now)
        self._cursor_drawn = time.monotonic()

    def _status_text(self, pub: Published) -> str:
        s, run, fam = pub.settings, pub.run, pub.family
        d = s.design
        lo, hi = (math.degrees(v) for v in fam.alpha_range)
        single = f" | single-rate: {md_text(pub.single_run.status)}" if pub.single_run is not None else ""
        snap = self.compare.current
        bad = failure_text(snap.metrics) if snap is not None and snap.run is run else None
        flight = (f"run: **{md_text(run.status)}**" if bad is None else
                  f"<span id='flight-failed' style='color:{style.hex_color('failure')}'>"
                  f"**flight (truth model): {md_text(bad)}**</span>")
        return (
            f"**{md_text(s.mission.name)}** | t_s = {d.base_period:g} s, position every {d.position_period:g} s  \n"
            + (tracking_text(snap, d.position_period) + "  \n" if snap is not None and snap.run is run else "")
            + f"H2 norm (alpha = 0): <span id='h2norm'>{level_norm(fam):.6g}</span> | "
            f"{flight}{single}  \n"
            f"alpha range [{lo:.3g}, {hi:.3g}] deg | "
            f"{'redesigned' if pub.designed else 'design cached'}, {pub.elapsed_s:.2f} s | "
            f"result <span id='result'>{pub.request_id}</span>"
        )

    def _analysis_text(self, pub: Published) -> str:
        fam = pub.family
        rows = ["| alpha [deg] | H2 norm |", "|---|---|"]
        rows += [f"| {math.degrees(a):.4g} | {n:.6g} |" for a, n in zip(fam.alphas, fam.norms)]
        theorem = self._theorem_text(fam)
        stable, verdict = "dense multiplier check: running ...\n\n", "stability check running"
        if pub.analysis:
            rmax = float(np.max(pub.analysis["dense"][1]))
            verdict = "stable" if rmax < 1 else "NOT stable"
            stable = f"largest closed-loop multiplier over the alpha range: {rmax:.4f} ({verdict})\n\n"
        passed = "Theorem III.3 pass" if theorem.startswith("conditions") else "Theorem III.3 " + theorem
        snap = self.compare.current
        flight = flight_verdict(snap.metrics) if snap is not None and snap.run is pub.run else "not flown yet"
        failed = snap is not None and snap.run is pub.run and snap.metrics.failure_t_s is not None
        color = style.hex_color("failure") if failed else "inherit"
        # the two kept apart: a linear check passing says nothing about the truth-model flight
        split = (f"<span id='design-verdict'>**design (linear):** {md_text(verdict)}, {md_text(passed)}</span>  \n"
                 f"<span id='flight-verdict' style='color:{color}'>**flight (truth model):** {md_text(flight)}</span>"
                 "\n\n")
        return split + stable + "**Theorem III.3**: " + theorem + "\n\n" + "\n".join(rows)

    @staticmethod
    def _theorem_text(fam: Any) -> str:
        """Summary of the Theorem III.3 reports core wrote per grid point ("(i) ...: pass - evidence" lines)."""
        reports = tuple(getattr(fam, "reports", ()) or ())
        if not reports:
            return "not reported by this design"
        failed = sorted({line.split(":")[0] for r in reports for line in str(r).splitlines() if ": FAIL" in line})
        if not failed:
            return f"conditions (i)-(iv) pass at all {len(reports)} grid points"
        return "FAILED: " + "; ".join(failed)

    # -- exports ---------------------------------------------------------------------------
    def _export(self, event, fn: Callable[[Any], None]) -> None:
        """Start one export for this session's browser on a thread of its own (a render or a wait for the
        export turn never holds one of viser's callback threads, which every session shares); a second
        one while it runs is refused, and any failure is told."""
        if self.closed or event.client is None:
            return
        client = self.client
        if not self._exporting.acquire(blocking=False):
            client.add_notification("Export refused", "an export is being made already: wait for it to finish",
                                    color="red", auto_close_seconds=10.0)
            return
        threading.Thread(target=self._export_in_turn, args=(client, fn), name="mrtrack-export", daemon=True).start()

    def _export_in_turn(self, client, fn: Callable[[Any], None]) -> None:
        """The export thread: wait for the export turn (app.export_runner: one export at a time across the
        sessions), make the export, release this session's export lock."""
        try:
            with self.host.exports.turn(self._export_waiting):
                if not self.closed:
                    fn(client)
        except Exception as exc:  # noqa: BLE001 - the browser is told; a bug is also logged
            if not isinstance(exc, (MRTrackError, TimeoutError, OSError)):
                traceback.print_exc()
            if not self.closed:
                client.add_notification("Export failed", f"{type(exc).__name__}: {exc}" if str(exc) else
                                        type(exc).__name__, color="red", auto_close_seconds=10.0)
        finally:
            self._exporting.release()

    def _export_waiting(self, ahead: int) -> None:
        if not self.closed:
            self.export_md.content = f"*waiting for other sessions' exports ({ahead} ahead)*"

    def _offer(self, client, filename: str, content: bytes) -> Path:
        path = export.save(self.export_dir, filename, content)
        if not self.closed:  # a tab closed during its export gets the file in the folder only
            client.send_file_download(path.name, content, save_immediately=True)  # one click: the file downloads
            self.export_md.content = f"downloaded {md_text(path.name)} (a copy stays in the server's export folder)"
        return path

    def _require_run(self) -> Published:
        pub = self.state.published
        if pub is None:
            raise InputError("nothing to export yet: the first design is still running")
        return pub

    def render_view(self, client, width: int, height: int) -> np.ndarray:
        """This browser's view rendered by the browser, (height, width, 4): the guard takes its reply only
        as a PNG of exactly this size (app.guard.ClientGuard.expect_render)."""
        lo, hi = LIMITS["png_px"]
        w, h = int(width), int(height)
        if not lo <= w <= hi or not lo <= h <= hi:
            raise InputError(f"PNG size {width} x {height} px is outside {lo}-{hi} px")
        if w * h > MAX_RENDER_PIXELS:  # the decoded render's memory: 4 bytes a pixel
            raise InputError(f"PNG size {w} x {h} px = {w * h} pixels exceeds the budget of {MAX_RENDER_PIXELS} pixels")
        with self.guard.expect_render(client.client_id, w, h):
            img = client.get_render(h, w, transport_format="png", timeout=RENDER_TIMEOUT_S)
        if img.shape[:2] != (h, w):
            raise InputError(f"the browser's render is {img.shape[1]} x {img.shape[0]} px, not the {w} x {h} px asked")
        return img

    def _stem(self, pub: Published) -> str:
        return export.file_stem(str(self.export_name.value), pub.settings.mission.name)

    @staticmethod
    def export_title(pub: Published) -> str:
        s = pub.settings
        return (f"{s.mission.name}: GPS every {s.design.position_period:g} s (t_s = {s.design.base_period:g} s), "
                f"run {pub.run.status}")

    def _view_roles(self) -> tuple[str, ...]:
        """The legend entries of what the 3-D view shows now."""
        roles = ["reference", "multirate"]
        if "single" in self.scene.handles:
            roles.append("single")
        if "baseline" in getattr(self.scene, "handles", {}):
            roles.append("baseline")
        if self.show_gps.value and "gps" in self.scene.handles:
            roles.append("gps")
        return tuple(roles)

    def export_view(self, client) -> Path:
        pub = self._require_run()
        img = self.render_view(client, int(self.render_w.value), int(self.render_h.value))
        content = self.host.exports.run(export.view_png, img, self.export_title(pub), self._view_roles(),
                                        self.scene.deviation_text())
        del img  # the decoded render: gone before the file is offered
        return self._offer(client, self._stem(pub) + "-3d.png", content)

    def export_figures(self, client, fmt: str) -> Path:
        pub = self._require_run()
        content = self.host.exports.run(export.figure_bytes, pub.run, fmt, self.export_title(pub), pub.single_run)
        return self._offer(client, self._stem(pub) + f"-fig6.{fmt}", content)

    def export_animation(self, client) -> Path:
        """The maneuver as an animated GIF: GIF_FRAMES frames drawn in an export process (app.maneuver) from
        what the 3-D view draws, the camera following the helicopter (drawn larger) evenly through the run,
        at GIF_FPS; at most GIF_MAX_PX wide. No browser render: the view and its camera stay as they are."""
        pub = self._require_run()
        w, h = int(self.render_w.value), int(self.render_h.value)
        scale = min(1.0, GIF_MAX_PX / max(w, h))
        w, h = max(64, int(w * scale) // 2 * 2), max(64, int(h * scale) // 2 * 2)
        spec = self.scene.maneuver_spec(GIF_FRAMES, w, h)
        try:
            self.export_progress.value, self.export_progress.visible = 0.0, True
            self.export_md.content = f"*drawing the maneuver: {GIF_FRAMES} frames*"
            content = self.host.exports.run(export.maneuver_gif, spec, self.export_title(pub), GIF_FPS)
            return self._offer(client, self._stem(pub) + "-maneuver.gif", content)
        finally:
            self.export_progress.visible = False

    def export_run(self, client) -> list[Path]:
        pub = self._require_run()
        stem = self._stem(pub) + "-run"
        # the JSON records the design settings; the single-rate run, when flown, is saved beside it
        # written in a folder of this export's own, then each file renamed into place (export.save): two
        # sessions exporting one name at once never mix their files, and each browser gets its own bytes
        files = self.host.exports.run(export.run_files, stem, pub.settings, pub.run, pub.single_run)
        out = [export.save(self.export_dir, name, data, within_limit=False) for name, data in files]
        export.prune(self.export_dir, keep=tuple(out))
        for p, (_, data) in zip(out, files):
            client.send_file_download(p.name, data, save_immediately=True)
        self.export_md.content = "downloaded " + ", ".join(md_text(p.name) for p in out)
        return out

    # -- playback ----------------------------------------------------------------------------
    def tick(self, dt: float) -> None:
        """Advance the playback by ``dt`` s of wall time (the dashboard's playback thread calls it)."""
        if self.closed or not self.play.value or self.scene.run is None:
            return
        speed = PLAYBACK_SPEEDS.get(self.play_speed.value, 1.0)  # an unknown value from a client: 1x
        t_end = float(self.time_slider.max)
        t = float(self.time_slider.value) + dt * speed
        self.time_slider.value = round(t if t <= t_end else 0.0, 2)
