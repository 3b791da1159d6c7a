"""The sensor-period study, on its own tab next to the Mission tab: core.studies.sweep.position_period_sweep of
the current design, with the period of the chosen sensor swept (the GPS by default), run in the background
(app.runtime.study_runner.StudyRunner), plotted as RMS |p_E| and the H2 norm against that period for the
multi-rate and the single-rate design, the current period marked.

The sweep flies the session's design (its weights, base tick, alpha grid and every other sensor's and
actuator's period) with the Sensors tab's noise levels, over the chosen number of seeds (the mean over
the seeds is plotted); the periods are core.studies.sweep.SWEEP_PERIODS that are whole multiples of the
base tick (at most MAX_TICKS of them) and that the Sensors tab would accept (app.model.suite_edit: the
schedule's h within its limit), plus the current period. The app plots what core returns.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any, Callable

import numpy as np

from app.model.noise_levels import per_channel
from app.model.suite_edit import channel_period, gps_row, rows, with_channel_period
from app.runtime.study_runner import StudyEvent, StudyOwner, StudyRunner
from app.session.study_panel import PanelStudy, StudyPanel
from app.view.text import md_text, noise_state
from core import style
from core.errors import InputError

SEED_CHOICES = ("1", "3", "5")
START_STUDY_SEEDS = 3  # the seeds of the study computed at server start (the dropdown's first value)
MAX_TICKS = 100  # the longest period the study flies, in base ticks (2 s at 0.02 s: past the slider, to show the trend)
NAME = "GPS-period study"


def study_periods(base_period: float, current: float, design: Any = None, sensor: str = "gps") -> tuple[float, ...]:
    """The sweep's periods [s] of ``sensor``: SWEEP_PERIODS on the base-tick grid (1 to MAX_TICKS ticks) and
    ``current``; with ``design``, only those its Sensors tab accepts for that sensor (the schedule's h within
    app.model.suite_edit's limit, with every other period as it is)."""
    from core.errors import InputError
    from core.studies.sweep import SWEEP_PERIODS

    out = set()
    for T in tuple(SWEEP_PERIODS) + (float(current),):
        k = round(T / base_period)
        if 1 <= k <= MAX_TICKS and abs(k * base_period - T) < 1e-9 * max(1.0, T):
            period = round(k * base_period, 12)
            if design is not None and period != current:
                try:
                    with_channel_period(design, "sensor", sensor, period)
                except InputError:  # an h past the tab's limit with the other periods: not studied
                    continue
            out.add(period)
    return tuple(sorted(out))


def study_sensors(design: Any) -> tuple[str, ...]:
    """The sensors whose period the study can sweep: the design's, GPS first (the study's default)."""
    names = [name for kind, name in rows(design) if kind == "sensor"]
    gps = gps_row(design)[1]
    return tuple(sorted(names, key=lambda n: n != gps))


def gps_period_study(progress: Callable[[float, str], None], mission: Any, weights: Any, base_period: float,
                     periods: tuple[float, ...], seeds: int, noise_std: tuple[float, ...] | None = None,
                     alpha_grid_deg: tuple[float, ...] | None = None, suite: Any = None, sensor: str = "gps",
                     vehicle: str = "xcell60") -> dict:
    """The study function (runs in the study worker): the noisy sweep of ``sensor``'s period in ``suite``
    (None: the paper's, the GPS moved by the design's position_period) on ``vehicle``, as ``mrtrack sweep``
    writes it."""
    from core.studies.sweep import position_period_sweep

    return position_period_sweep(mission, periods, weights=weights, base_period=base_period, noise=True,
                                 seeds=seeds, progress=progress, noise_std=noise_std, alpha_grid_deg=alpha_grid_deg,
                                 suite=suite, sensor=None if sensor == "gps" else sensor, vehicle=vehicle)


def study_request(settings: Any, seeds: int, sensor: str = "gps") -> dict:
    """The study function's arguments for the settings on screen (app.model.state.Settings), ``seeds`` and
    the swept ``sensor``. A GPS study of the paper's suite asks exactly what it asked before sensor rows
    existed (its key in the cache, the study at server start)."""
    d = settings.design
    current = channel_period(d, "sensor", sensor)
    out = dict(mission=settings.mission, weights=d.weights, base_period=d.base_period,
               periods=study_periods(d.base_period, current, d, sensor), seeds=int(seeds),
               noise_std=tuple(settings.noise_std), alpha_grid_deg=tuple(d.alpha_grid_deg))
    if d.suite is not None or sensor != "gps":
        out.update(suite=d.suite, sensor=sensor)
    if settings.vehicle != "xcell60":  # the helicopter's requests (and their cache keys) as before vehicles
        out.update(vehicle=settings.vehicle)
    return out


def study_key(request: dict) -> tuple:
    """What a study result depends on, as a dictionary key (every argument is a frozen value)."""
    return tuple(sorted(request.items()))


class StudyCache:
    """The dashboard's finished GPS-period studies, shared by its sessions: the newest MAX_ENTRIES by
    their arguments (the start design's is computed at server start). A result is the sweep payload
    core returned (plain numbers and text, some kilobytes)."""

    MAX_ENTRIES = 16

    def __init__(self) -> None:
        self._results: OrderedDict[tuple, dict] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, request: dict) -> dict | None:
        with self._lock:
            key = study_key(request)
            if key in self._results:
                self._results.move_to_end(key)
            return self._results.get(key)

    def put(self, request: dict, result: dict) -> None:
        with self._lock:
            key = study_key(request)
            self._results[key] = result
            self._results.move_to_end(key)
            while len(self._results) > self.MAX_ENTRIES:
                self._results.popitem(last=False)


def curves(result: dict) -> dict[str, np.ndarray]:
    """The plotted arrays of a sweep payload: t_sp, multi/single mean RMS |p_E| and H2 norm."""
    rows = result["rows"]
    return {
        "t_sp": np.array([r.get("period_s", r["position_period_s"]) for r in rows], dtype=float),
        "rms_multi": np.array([r["multi"]["rms_p_E_m"]["mean"] for r in rows], dtype=float),
        "rms_single": np.array([r["single"]["rms_p_E_m"]["mean"] for r in rows], dtype=float),
        "h2_multi": np.array([r["multi"]["h2_norm"] for r in rows], dtype=float),
        "h2_single": np.array([r["single"]["h2_norm"] for r in rows], dtype=float),
    }


#: the current-t_sp mark's own uPlot scale, fixed at [0, 1]: a vertical line from its bottom to its top
#: (a series on the y scale with NaN first would blank the plot: uPlot starts its min/max at a series'
#: first value; on its own scale NaN only leaves a gap)
MARK_SCALE = "mark"


def with_mark(t_sp: np.ndarray, ys: tuple[np.ndarray, ...], current: float) -> tuple[np.ndarray, ...]:
    """uPlot data (x, *ys, mark) with the current t_sp as a vertical line: two samples at ``current``
    inserted (each y interpolated there on the log axis, so the curves are unchanged; at a study
    period they are its values) where the mark is 0 and 1; NaN (no line) elsewhere. Without the
    current t_sp in the study's range, no mark."""
    x = np.asarray(t_sp, dtype=float)
    ys = tuple(np.asarray(y, dtype=float) for y in ys)
    if not len(x) or not x[0] <= current <= x[-1]:
        return (x,) + ys + (np.full(len(x), np.nan),)
    k = int(np.searchsorted(x, current))
    lx = np.log(x)
    out = [np.concatenate([x[:k], [current, current], x[k:]])]
    for y in ys:
        v = float(np.interp(np.log(current), lx, y))
        out.append(np.concatenate([y[:k], [v, v], y[k:]]))
    mark = np.full(len(out[0]), np.nan)
    mark[k], mark[k + 1] = 0.0, 1.0
    return tuple(out) + (mark,)


def x_range(t_sp: np.ndarray) -> list[float]:
    """The study plots' x range: the periods studied, from the first to the last (uPlot's own log range
    rounds out to whole decades, 10 s for data ending at 2 s; a margin would start the axis, and its first
    label, at a period nobody studied: 0.018 s for 0.02 s). A single period: 10 % either side of it."""
    lo, hi = float(np.min(t_sp)), float(np.max(t_sp))
    return [lo, hi] if hi > lo else [lo / 1.1, hi * 1.1]


def period_name(sensor: str) -> str:
    """A swept period's name in the study's words: t_sp for the GPS (the paper's), "T <sensor>" otherwise."""
    return "t_sp" if sensor == "gps" else f"T {sensor}"


def run_label(sensor: str) -> str:
    """The study button's label for ``sensor``: "run GPS-period study", "run attitude-period study"."""
    return f"run {'GPS' if sensor == 'gps' else sensor}-period study"


def rms_title(sensor: str) -> str:
    return f"RMS |p_E| [m] vs {'GPS' if sensor == 'gps' else sensor} period (with sensor noise, mean over the seeds)"


def h2_title(sensor: str) -> str:
    return f"H2 norm (alpha = 0) vs {'GPS' if sensor == 'gps' else sensor} period"


class GpsStudyPanel(StudyPanel):
    """The study's controls and plots; ``settings()`` gives the dashboard's current request."""

    def __init__(self, gui: Any, edit: Callable, settings: Callable[[], Any], height: int = 180,
                 runner: StudyRunner | StudyOwner | None = None, cache: StudyCache | None = None) -> None:
        """``runner``: the session's share of the dashboard's study runner (a StudyOwner: one study at a
        time across the sessions and tabs), or, when None, a runner of this panel's own. ``cache``: the
        dashboard's finished studies (a study asked again is shown from it, at once)."""
        self._settings = settings
        self.cache = cache if cache is not None else StudyCache()
        self._request: dict | None = None  # the arguments of the study under way
        self.result: dict | None = None
        self.study_id = 0
        self._shown = PanelStudy()
        self.state = "idle"  # idle, running, done, cancelled, error
        self._own_runner = runner is None
        self.runner = StudyRunner(self.on_event) if runner is None else runner
        sensors = study_sensors(settings().design)
        with gui.add_folder("sensor-period study"):
            self.sensor = gui.add_dropdown("study sensor", sensors, initial_value=sensors[0],
                                           hint="the sensor whose period the study sweeps (Sensors tab's rows), "
                                           "every other period kept")
            self.seeds = gui.add_dropdown("study seeds", SEED_CHOICES, initial_value=str(START_STUDY_SEEDS),
                                          hint="noisy flights per period (at the Sensors tab's noise levels)")
            self.run = gui.add_button(run_label("gps"), hint="fly the current design at every period of the sensor")
            self.cancel = gui.add_button("cancel study", disabled=True)
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status_md = gui.add_markdown("*not run yet: the sweep flies the current design at the sensor's "
                                              "period from the base tick to 2 s, multi- and single-rate*")
            x = {"x": {"time": False, "distr": 3, "auto": True}, MARK_SCALE: {"auto": False, "range": [0.0, 1.0]}}
            pts = {"show": True, "size": 6}
            self._series = (
                {"label": "period [s]"},
                {"label": "multi-rate", "stroke": style.hex_color("multirate"), "width": 2, "points": pts},
                {"label": "single-rate", "stroke": style.hex_color("single"), "width": 2, "dash": [4, 4]},
                {"label": "current period", "stroke": style.hex_color("marker"), "width": 1.5,
                 "points": {"show": False}, "scale": MARK_SCALE})
            self.rms_plot = gui.add_uplot(
                (np.array([0.02, 2.0]),) + (np.ones(2),) * 3, self._series,
                title=rms_title("gps"), scales=x, height=height, visible=False)
            self.h2_plot = gui.add_uplot(
                (np.array([0.02, 2.0]),) + (np.ones(2),) * 3, self._series,
                title=h2_title("gps"), scales=x, height=height, visible=False)
        self.sensor.on_update(lambda e: edit(e, self._pick_sensor))
        self.run.on_click(lambda e: edit(e, self.start))
        self.cancel.on_click(lambda e: edit(e, self.stop_study))

    def _chosen(self) -> str:
        """The study sensor's dropdown value, checked against the choices it offers (a client can send any)."""
        choices = study_sensors(self._settings().design)
        if self.sensor.value not in choices:
            raise InputError(f"study sensor = {self.sensor.value!r} is not one of {', '.join(choices)}")
        return str(self.sensor.value)

    def _pick_sensor(self) -> None:
        """Another study sensor: the button says which, and its study is shown when one is cached."""
        name = self._chosen()
        self.run.label = run_label(name)
        if self.result is not None and self.result.get("sensor", "gps") != name:
            self.result, self.state = None, "idle"
        self.redraw()
        if self.result is None:  # no study of this sensor yet: no plot of another's
            self.rms_plot.visible = self.h2_plot.visible = False
            self.status_md.content = (f"*not run yet for {md_text(name)}: the sweep flies the current design at its "
                                      "period from the base tick to 2 s, multi- and single-rate*")

    def _asked(self) -> dict:
        if self.seeds.value not in SEED_CHOICES:
            raise InputError(f"study seeds = {self.seeds.value!r} is not one of {', '.join(SEED_CHOICES)}")
        return study_request(self._settings(), int(self.seeds.value), self._chosen())

    def start(self) -> int:
        """Run the study of the design on screen; one already done (by any session) is shown at once."""
        request = self._asked()
        done = self.cache.get(request)
        if done is not None:
            self.result, self.state = done, "done"
            self.redraw()
            return self.study_id
        self._request = request
        return self._submit(f"*queued: {len(request['periods'])} periods x {request['seeds']} seeds ...*", NAME,
                            gps_period_study, **request)

    def show_cached(self) -> bool:
        """With no result of its own yet, show the cached study of the design on screen (the start
        design's, computed at server start); True when one is shown."""
        if self.result is not None or self.state == "running":
            return False
        done = self.cache.get(self._asked())
        if done is None:
            return False
        self.result, self.state = done, "done"
        self.redraw()
        return True

    def stop_study(self) -> None:
        self.runner.cancel()

    def on_event(self, ev: StudyEvent) -> None:
        """From the runner's thread."""
        if not self._ended(ev):
            return
        if ev.kind == "done":
            self.result = ev.result
            if self._request is not None:
                self.cache.put(self._request, ev.result)
            self.redraw()
        elif ev.kind == "cancelled":
            self.status_md.content = f"<span id='study-state'>study cancelled</span> ({md_text(ev.text)}); " + \
                ("the plots show the previous study" if self.result else "no result")
        else:
            self.status_md.content = (f"<span id='study-state' style='color:{style.hex_color('failure')}'>"
                                      f"study failed: {md_text(ev.text)}</span>")

    def _follow_suite(self) -> None:
        """The study sensor's choices of the design on screen: another suite (a loaded file) brings other
        sensors; a study of a sensor it lacks is dropped."""
        choices = study_sensors(self._settings().design)
        if tuple(self.sensor.options) == choices:
            return
        if self.sensor.value not in choices:
            self.sensor.value = choices[0]
            self.run.label = run_label(choices[0])
        self.sensor.options = choices
        if self.result is not None and self.result.get("sensor", "gps") not in choices:
            self.result, self.state = None, "idle"
            self.rms_plot.visible = self.h2_plot.visible = False

    def redraw(self) -> None:
        """Plot the last result, the current t_sp marked (called again when the period changes)."""
        self._follow_suite()
        if self.result is None and not self.show_cached():
            return
        assert self.result is not None  # ours, or the cached one show_cached put there
        c = curves(self.result)
        r = self.result
        name = str(r.get("sensor", "gps"))
        current = float(channel_period(self._settings().design, "sensor", name))
        for plot, multi, single, title in ((self.rms_plot, c["rms_multi"], c["rms_single"], rms_title(name)),
                                           (self.h2_plot, c["h2_multi"], c["h2_single"], h2_title(name))):
            plot.data = with_mark(c["t_sp"], (multi, single), current)
            plot.title = title
            plot.scales = {"x": {"time": False, "distr": 3, "range": x_range(c["t_sp"])},
                           MARK_SCALE: {"auto": False, "range": [0.0, 1.0]}}
            plot.visible = True  # hidden until the first result
        marked = "marked" if np.any(np.abs(c["t_sp"] - current) < 1e-9) else "not in this study: run it again"
        self.status_md.content = (
            f"<span id='study-state'>study done</span>, <span id='study-noise'>{noise_state(r['noise'], r['seeds'])}"
            f"</span>: {len(c['t_sp'])} periods x {r['seeds']} seeds, "
            f"{r['seconds']:.1f} s; {md_text(r['mission'])}; GPS noise {per_channel(r['noise_std'])[6]:g} m; "
            f"current {md_text(period_name(name))} = {current:g} s {md_text(marked)}")

    def stop(self) -> None:
        if self._own_runner and isinstance(self.runner, StudyRunner):  # its own is a StudyRunner
            self.runner.stop()

