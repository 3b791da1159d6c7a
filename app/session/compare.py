"""Comparing results: the metrics table, the pinned baseline and the history of the last results.

Nothing here computes a metric: every number comes from :func:`core.flight.metrics.flight_metrics`
(peak/RMS |p_E|, RMS |psi_E|, settle time, actuator use, failure time), called once per
published run. A :class:`Snapshot` freezes one published result (its settings, its runs,
their metrics), so pinning it as the baseline or restoring it from the history needs no
recomputation: the overlays are drawn from the arrays it holds.

Differences in the table are current minus baseline, in the row's unit. A value or a difference within the
computation's round-off (core.flight.metrics.ROUND_OFF) is shown as 0, and a note under the table says so.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from app.model.suite_edit import channel_period, gps_row, rows, slower_rows
from app.model.weight_sliders import changed_groups
from app.view.text import md_text
from core import style
from core.flight.metrics import ROUND_OFF, FlightMetrics, above_round_off, flight_metrics

if TYPE_CHECKING:
    from app.model.state import Settings
    from core.flight.simulate import SimResult

HISTORY_SIZE = 10
#: the most ticks a pinned baseline keeps: it is drawn only (over plots of some 2,000 points and the 3-D
#: path), its metrics computed from the full run before thinning
OVERLAY_TICKS = 6000


def metrics_of(run: Any, family: Any, mission: Any) -> FlightMetrics:
    """core.flight.metrics.flight_metrics of ``run``, with the family's actuator limits (its vehicle's upper input
    limits, core.fleet.registry, as the sweeps take them) and the mission's length."""
    from core.fleet.registry import input_max

    return flight_metrics(run, input_max(family), mission.duration)


def level_norm(family: Any) -> float:
    """The family's H2 norm at the grid point nearest alpha = 0 (the status line's number)."""
    a, n = np.asarray(family.alphas, dtype=float), np.asarray(family.norms, dtype=float)
    return float(n[int(np.argmin(np.abs(a)))])


@dataclass(frozen=True)
class Snapshot:
    """One published result, frozen: what the baseline and the history hold."""

    request_id: int
    settings: Settings
    run: SimResult | None  # None in a light() history entry
    single_run: SimResult | None
    metrics: FlightMetrics
    single_metrics: FlightMetrics | None
    h2_norm: float

    @classmethod
    def of(cls, pub: Any) -> Snapshot:
        m = pub.settings.mission
        single = metrics_of(pub.single_run, pub.family, m) if pub.single_run is not None else None
        return cls(pub.request_id, pub.settings, pub.run, pub.single_run, metrics_of(pub.run, pub.family, m),
                   single, level_norm(pub.family))

    def light(self) -> Snapshot:
        """The same result without its runs: settings and metrics only (a history entry; its restore
        flies the settings again)."""
        return dataclasses.replace(self, run=None, single_run=None)

    def overlay(self) -> Snapshot:
        """The same result with its runs thinned to :data:`OVERLAY_TICKS` (a pinned baseline); itself when
        they are that short already."""
        assert self.run is not None  # pinned from the current result, which holds its runs (never a light() one)
        run = self.run.thinned(OVERLAY_TICKS)
        single = None if self.single_run is None else self.single_run.thinned(OVERLAY_TICKS)
        if run is self.run and single is self.single_run:
            return self
        return dataclasses.replace(self, run=run, single_run=single)

    @property
    def nbytes(self) -> int:
        """The bytes its runs' arrays hold."""
        return sum(r.nbytes for r in (self.run, self.single_run) if r is not None)

    def summary(self) -> str:
        """The settings in one line (plain text: escape it before Markdown)."""
        s, d = self.settings, self.settings.design
        w = d.weights
        noise = f"noise seed {s.seed}" if s.noise else "no noise"
        slower = slower_rows(d)
        return (f"{s.mission.name}, t_sp {d.position_period:g} s, t_s {d.base_period:g} s, "
                + (f"{slower}, " if slower else "") + f"{noise}, input-rate weight {float(np.atleast_1d(w.input_rate)[0]):.3g}")


def failure_text(m: FlightMetrics) -> str | None:
    """"saturated-too-long at 7.96 s" for a run that stopped early; None for a complete flight."""
    if m.failure_t_s is None:
        return None
    return f"{m.status} at {m.failure_t_s:.2f} s"


def flight_verdict(m: FlightMetrics) -> str:
    """The truth-model flight in words: "flew the whole mission" or the failure and its time."""
    bad = failure_text(m)
    return "flew the whole mission" if bad is None else bad


def _num(v: float | None, digits: int = 4) -> str:
    """A metric's cell: 0 for the computation's round-off (core.flight.metrics.ROUND_OFF)."""
    return "n/a" if v is None or not math.isfinite(v) else f"{above_round_off(v):.{digits}g}"


def _diff(a: float | None, b: float | None) -> str:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
        return "n/a"
    return f"{above_round_off(a - b):+.3g}"


def _round_off(v: float | None) -> bool:
    """Whether a cell shows ``v`` as 0 though it is not exactly 0 (:func:`_num`, :func:`_diff`)."""
    return v is not None and math.isfinite(v) and v != 0.0 and above_round_off(v) == 0.0


#: the table's note when a cell shows round-off as 0
ROUND_OFF_NOTE = (f"*0: at most {ROUND_OFF:g} in the row's unit, the computation's round-off (a noise-free flight "
                  "starts on its reference)*")


#: the table's whole-run rows: label, getter of the FlightMetrics
RUN_ROWS = (
    ("peak |p_E| [m]", lambda m: m.peak_p_E_m),
    ("RMS |p_E| [m]", lambda m: m.rms_p_E_m),
    ("RMS |psi_E| [deg]", lambda m: m.rms_psi_E_deg),
    ("peak actuator use [%]", lambda m: max(m.peak_actuator_pct)),
)


def _segment_rows(columns: list[FlightMetrics]) -> list[tuple[str, list[float | None]]]:
    n = max((len(m.segments) for m in columns), default=0)
    rows = []
    for i in range(n):
        def seg(m: FlightMetrics, i=i):
            return m.segments[i] if i < len(m.segments) else None
        rows.append((f"seg {i + 1} RMS |p_E| [m]", [getattr(seg(m), "rms_p_E_m", None) for m in columns]))
        rows.append((f"seg {i + 1} peak |p_E| [m]", [getattr(seg(m), "peak_p_E_m", None) for m in columns]))
        rows.append((f"seg {i + 1} settle to 5 cm [s]", [getattr(seg(m), "settle_s", None) for m in columns]))
    return rows


def preset_of(weights: Any) -> str:
    """The shipped preset ``weights`` are, or "edited weights"."""
    from core.rotorcraft.presets import preset_matching

    return preset_matching(weights) or "edited weights"


def describe(snap: Snapshot) -> str:
    """A result's identity in one line: mission, GPS period, sensors, weights (plain text)."""
    s, d = snap.settings, snap.settings.design
    sensors = "multi-rate" + (" + single-rate" if snap.single_metrics is not None else "")
    slower = slower_rows(d)
    return f"{s.mission.name}, t_sp {d.position_period:g} s, " + (f"{slower}, " if slower else "") + \
        f"{sensors}, {preset_of(d.weights)}"


def settings_changes(new: Any, old: Any) -> str:
    """What differs from ``old`` to ``new`` (two Settings), in a few words; "" when nothing does."""
    out = []
    if new.mission != old.mission:
        out.append(f"mission {old.mission.name} -> {new.mission.name}" if new.mission.name != old.mission.name
                   else "mission segments")
    a, b = new.design, old.design
    for name, unit in (("position_period", "s"), ("base_period", "s")):
        if getattr(a, name) != getattr(b, name):
            label = "t_sp" if name == "position_period" else "t_s"
            out.append(f"{label} {getattr(b, name):g} -> {getattr(a, name):g} {unit}")
    if [(x.name, x.channels) for x in a.sensor_suite.sensors] != [(x.name, x.channels) for x in b.sensor_suite.sensors]:
        out.append("sensor suite")  # other sensors: their rows are not comparable one by one
    elif a.base_period == b.base_period:  # a row's period (a tick change moves them all: t_s says it)
        for kind, name in rows(a):
            if (kind, name) != gps_row(a) and channel_period(a, kind, name) != channel_period(b, kind, name):
                out.append(f"{name} period {channel_period(b, kind, name):g} -> {channel_period(a, kind, name):g} s")
    if a.weights != b.weights:  # in the Design tab's words: which slider, from what to what
        out.extend(changed_groups(a.weights, b.weights) or ["weights"])
    if a.alpha_grid_deg != b.alpha_grid_deg:
        out.append("alpha grid")
    if (new.noise, new.seed, new.noise_std) != (old.noise, old.seed, old.noise_std):
        out.append(("noise on" if new.noise else "noise off") if new.noise != old.noise else
                   f"seed {old.seed} -> {new.seed}" if new.seed != old.seed else "noise levels")
    if new.single_rate != old.single_rate:
        out.append("single-rate " + ("on" if new.single_rate else "off"))
    return "; ".join(out)


def metrics_table(current: Snapshot, baseline: Snapshot | None = None, show_single: bool = True) -> str:
    """The compact metrics table (Markdown): current, single-rate (when flown), baseline, current - baseline.
    The baseline's header names its mission, GPS period, sensors and weights; a baseline of another
    mission is compared on whole-run metrics only (its segments are not this mission's), and says so."""
    cols: list[tuple[str, FlightMetrics]] = [("current", current.metrics)]
    if show_single and current.single_metrics is not None:
        cols.append(("single-rate", current.single_metrics))
    if baseline is not None:
        cols.append((f"baseline #{baseline.request_id} ({describe(baseline)})", baseline.metrics))
    other_mission = baseline is not None and baseline.settings.mission != current.settings.mission
    head = "| metric | " + " | ".join(md_text(c) for c, _ in cols) + (" | current - baseline |" if baseline else " |")
    sep = "|---" * (len(cols) + 1 + (baseline is not None)) + "|"
    ms = [m for _, m in cols]
    lines = [head, sep]
    rounded = []  # the cells shown as 0 that are round-off

    def row(label: str, values: list, cur, base) -> None:
        cells = [md_text(label)] + list(values)
        if baseline is not None:
            cells.append(_diff(cur, base))
            if cur is not None and base is not None:
                rounded.append(_round_off(cur - base))
        lines.append("| " + " | ".join(cells) + " |")

    def metric_row(label: str, vals: list) -> None:
        rounded.extend(_round_off(v) for v in vals)
        row(label, [_num(v) for v in vals], vals[0], vals[-1] if baseline is not None else None)

    row("status", [_status_cell(m) for m in ms], None, None)
    for label, get in RUN_ROWS:
        metric_row(label, [get(m) for m in ms])
    if other_mission:
        assert baseline is not None  # other_mission: there is one
        lines.append("")
        lines.append(f"*the baseline flew another mission ({md_text(baseline.settings.mission.name)}): "
                     "whole-run metrics only, no segment is compared*")
    else:
        for label, vals in _segment_rows(ms):
            metric_row(label, vals)
    if any(rounded):
        lines += ["", ROUND_OFF_NOTE]
    return "\n".join(lines)


def _status_cell(m: FlightMetrics) -> str:
    bad = failure_text(m)
    if bad is None:
        return md_text(m.status)
    return f"<span style='color:{style.hex_color('failure')}'>**{md_text(bad)}**</span>"


class History:
    """The last :data:`HISTORY_SIZE` results, newest first; one entry per distinct settings. Entries
    hold settings and metrics, never runs (:meth:`Snapshot.light`): a restore flies again, from the
    design cache, so the history costs a session kilobytes whatever the missions' length."""

    def __init__(self, size: int = HISTORY_SIZE) -> None:
        self._items: deque[Snapshot] = deque(maxlen=size)

    def add(self, snap: Snapshot) -> None:
        for old in list(self._items):
            if old.settings == snap.settings:
                self._items.remove(old)
        self._items.appendleft(snap.light())

    def __iter__(self):
        return iter(tuple(self._items))

    def __len__(self) -> int:
        return len(self._items)

    def keys(self) -> tuple[str, ...]:
        """The restore buttons' labels: one per entry, "#<result id>"."""
        return tuple(f"#{s.request_id}" for s in self._items)

    def get(self, key: str) -> Snapshot | None:
        for s in self._items:
            if f"#{s.request_id}" == key:
                return s
        return None

    def table(self) -> str:
        """Markdown: each entry's settings summary and headline metrics."""
        if not self._items:
            return "*no results yet*"
        lines = ["| result | settings | changed from the row below | H2 norm | RMS &#124;p_E&#124; [m] | flight |",
                 "|---|---|---|---|---|---|"]
        items = list(self._items)
        for s, older in zip(items, items[1:] + [None]):
            changed = "" if older is None else (settings_changes(s.settings, older.settings) or "nothing")
            lines.append(f"| {md_text('#' + str(s.request_id))} | {md_text(s.summary())} | {md_text(changed)} | "
                         f"{_num(s.h2_norm)} | {_num(s.metrics.rms_p_E_m)} | {_status_cell(s.metrics)} |")
        return "\n".join(lines)


class ComparePanel:
    """The Compare tab: metrics table, pin/clear baseline, baseline overlay toggle, history.

    Built inside the caller's tab; ``on_restore(settings)`` is called (from a guarded GUI
    callback) when a history entry is clicked; ``redraw()`` asks the dashboard to redraw the
    overlays (scene and plots) from what this panel holds, with no recomputation."""

    def __init__(self, gui: Any, edit, on_restore, redraw) -> None:
        self.current: Snapshot | None = None
        self.baseline: Snapshot | None = None
        self.history = History()
        self._on_restore, self._redraw = on_restore, redraw
        self.metrics_md = gui.add_markdown("*metrics appear with the first run*")
        self.pin = gui.add_button("pin as baseline", hint="freeze this design and run to compare against")
        self.clear = gui.add_button("clear baseline", disabled=True)
        # off and disabled until a result is pinned (nothing to show before), ticked by the pin
        self.show = gui.add_checkbox("show baseline", False, disabled=True,
                                     hint="the pinned baseline dotted in 3-D and in every time plot")
        self._setting_show = False  # the panel itself ticks or clears the box: its callback redraws nothing
        self.pin.on_click(lambda e: edit(e, self.pin_current))
        self.clear.on_click(lambda e: edit(e, self.clear_baseline))
        self.show.on_update(lambda e: edit(e, self._show_toggled))
        with gui.add_folder("History (last 10 results)"):
            self.history_md = gui.add_markdown(self.history.table())
            # never disabled: viser's button group does not take a later enable
            self.restore = gui.add_button_group("restore result", ("no results yet",),
                                                hint="a click restores that result's settings")
            self.restore.on_click(lambda e: edit(e, lambda: self._restore(e.target.value)))

    @property
    def shown_baseline(self) -> Snapshot | None:
        return self.baseline if self.show.value else None

    def published(self, pub: Any, show_single: bool) -> Snapshot:
        """A new result: metrics, history; the table. Returns its snapshot."""
        self.current = Snapshot.of(pub)
        self.history.add(self.current)
        self.refresh(show_single)
        self.restore.options = self.history.keys()
        self.history_md.content = self.history.table()
        return self.current

    def refresh(self, show_single: bool) -> None:
        if self.current is not None:
            self.metrics_md.content = metrics_table(self.current, self.shown_baseline, show_single)

    def pin_current(self) -> None:
        from core.errors import InputError

        if self.current is None:
            raise InputError("nothing to pin yet: the first run is still being flown")
        self.baseline = self.current.overlay()
        self.clear.disabled = False
        self._set_show(True)
        self._redraw()

    def clear_baseline(self) -> None:
        self.baseline = None
        self.clear.disabled = True
        self._set_show(False)
        self._redraw()

    def _set_show(self, pinned: bool) -> None:
        """"show baseline" ticked and enabled once a baseline is pinned, cleared and disabled without one."""
        self._setting_show = True
        try:
            self.show.value = pinned
            self.show.disabled = not pinned
        finally:
            self._setting_show = False

    def _show_toggled(self) -> None:
        if not self._setting_show:
            self._redraw()

    def _restore(self, key: str) -> None:
        from core.errors import InputError

        snap = self.history.get(str(key))
        if snap is None:
            raise InputError(f"result {key!r} is no longer in the history (it keeps the last {HISTORY_SIZE})")
        self._on_restore(snap.settings)
