"""The Analysis tab: the design and flight verdicts, the Theorem III.3 report, the plant inputs' margins, the Fig. 6
time plots (the run on screen, the single-rate run and the baseline overlaid, the playback cursor), Table 1 with the
current GPS period marked, the closed-loop multipliers over the alpha range, and the sensitivity and
complementary sensitivity of the loop at the plant input, multi-rate beside single-rate."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from app.session.compare import Snapshot, flight_verdict, level_norm
from app.view.plot_data import (
    CURSOR_SERIES,
    FAILURE_SCALE,
    PLOT_SCALES,
    TIME_LEGEND,
    table1_marked,
    thinned_series,
    time_plots,
    with_cursor,
)
from app.view.text import md_text
from core import style
from core.report import figures

if TYPE_CHECKING:
    from app.model.state import Published

PLOT_HEIGHT = 180


def theorem_text(fam: Any) -> str:
    """Summary of the Theorem III.3 reports core wrote per grid point ("(i) ...: pass - evidence" lines)."""
    reports = tuple(getattr(fam, "reports", ()) or ())
    if not reports:
        return "not reported by this design"
    failed = sorted({line.split(":")[0] for r in reports for line in str(r).splitlines() if ": FAIL" in line})
    if not failed:
        return f"conditions (i)-(iv) pass at all {len(reports)} grid points"
    return "FAILED: " + "; ".join(failed)


def _g(x: float) -> str:
    return "inf" if not math.isfinite(x) else f"{x:.3g}"


def margins_text(m: dict | None) -> str:
    """The plant inputs' margins at level flight, multi-rate / single-rate (app.runtime.jobs.level_margins), the
    worst input (the least multi-rate disk margin) in bold; "" until they arrive."""
    if not m:
        return ""
    worst = min(range(len(m["multi"])), key=lambda i: m["multi"][i]["disk"])
    rows = ["| input | gain margin [lower, upper] | delay margin [ticks (s)] | disk margin alpha |", "|---|---|---|---|"]
    for i, (a, b) in enumerate(zip(m["multi"], m["single"])):
        name = md_text(a["name"])
        cells = (f"[{_g(a['gain'][0])}, {_g(a['gain'][1])}] / [{_g(b['gain'][0])}, {_g(b['gain'][1])}]",
                 f"{_g(a['delay_ticks'])} ({_g(a['delay_s'])}) / {_g(b['delay_ticks'])} ({_g(b['delay_s'])})",
                 f"{_g(a['disk'])} / {_g(b['disk'])}")
        shown = [f"**{c}**" for c in cells] if i == worst else list(cells)
        if i == worst:
            name = f"**<span id='worst-input'>{name}</span>**"
        rows.append(f"| {name} | " + " | ".join(shown) + " |")
    return (f"**Margins at level flight** (gamma = {math.degrees(m['alpha']):.3g} deg, one input at a time, "
            "multi-rate / single-rate; the worst input in bold; inf: none up to the bound; all inputs at once: "
            f"disk margin {_g(m['multi_input_disk'])} / {_g(m['single_input_disk'])}):\n\n" + "\n".join(rows) + "\n\n")


def analysis_text(pub: Published, snap: Snapshot | None) -> str:
    """The tab's text for result ``pub``; ``snap`` its app.session.compare.Snapshot (None: not flown yet)."""
    fam = pub.family
    rows = ["| alpha [deg] | H2 norm |", "|---|---|"]
    rows += [f"| {math.degrees(a):.4g} | {n:.6g} |" for a, n in zip(fam.alphas, fam.norms)]
    theorem = theorem_text(fam)
    stable, verdict = "dense multiplier check: running ...\n\n", "stability check running"
    if pub.analysis:
        rmax = float(np.max(pub.analysis["dense"][1]))
        verdict = "stable" if rmax < 1 else "NOT stable"
        stable = f"largest closed-loop multiplier over the designed alpha (= gamma) range: {rmax:.4f} ({verdict})\n\n"
    passed = "Theorem III.3 pass" if theorem.startswith("conditions") else "Theorem III.3 " + theorem
    ours = snap if snap is not None and snap.run is pub.run else None  # the metrics of this very run, or None
    flight = flight_verdict(ours.metrics) if ours is not None else "not flown yet"
    color = style.hex_color("failure") if ours is not None and ours.metrics.failure_t_s is not None else "inherit"
    # the two kept apart: a linear check passing says nothing about the truth-model flight
    split = (f"<span id='design-verdict'>**design (linear):** {md_text(verdict)}, {md_text(passed)}</span>  \n"
             f"<span id='flight-verdict' style='color:{color}'>**flight (truth model):** {md_text(flight)}</span>"
             "\n\n")
    margins = margins_text(pub.analysis.get("margins") if pub.analysis else None)
    return split + stable + margins + "**Theorem III.3**: " + theorem + "\n\n" + "\n".join(rows)


class AnalysisPanel:
    def __init__(self, gui: Any) -> None:
        self.analysis_md = gui.add_markdown("")
        x_scale = {"x": {"time": False, "auto": True}}
        self.plots = {}
        self._series: dict = {}  # plot title -> (thinned data, fixed-scale flags) of the runs shown
        self._sent: dict = {}  # (plot title, property) -> the scales, series or title last given to the plot
        for title, _, _, labels, _ in figures.FIG6_GROUPS:
            series = ({"label": "t [s]"},) + tuple(
                {"label": lab, "stroke": style.CHANNEL_HEX[i % len(style.CHANNEL_HEX)], "width": 1.5}
                for i, lab in enumerate(labels)) + (CURSOR_SERIES,)
            data = (np.zeros(2),) + tuple(np.zeros(2) for _ in labels) + (np.full(2, -1.0),)
            # PLOT_SCALES: x, and the fixed scale of the failure mark and the cursor (app.view.plot_data)
            self.plots[title] = gui.add_uplot(data, series, title=title, scales=PLOT_SCALES, legend=TIME_LEGEND,
                                              height=PLOT_HEIGHT)
        self.table1_plot = gui.add_uplot(
            (np.array([0.02, 0.4]), np.zeros(2), np.full(2, np.nan)),
            ({"label": "GPS period [s]"}, {"label": "H2 norm", "stroke": style.hex_color("multirate"), "width": 2,
                                           "points": {"show": True, "size": 7}, "spanGaps": True},
             {"label": "this design", "stroke": "#111111", "width": 0,
              "points": {"show": True, "size": 13, "fill": style.hex_color("multirate"), "stroke": "#111111"}}),
            title="Table 1: H2 norm vs GPS period", scales=x_scale, legend=TIME_LEGEND, height=PLOT_HEIGHT)
        self.mult_plot = gui.add_uplot(
            (np.zeros(2), np.zeros(2), np.ones(2)),
            ({"label": "alpha [deg]"}, {"label": "largest |multiplier|", "stroke": "#286ed6", "width": 2},
             {"label": "stability limit", "stroke": "#888888", "width": 1, "dash": [5, 5]}),
            title="largest closed-loop multiplier vs alpha", scales=x_scale, legend=TIME_LEGEND, height=PLOT_HEIGHT)
        multi, single = style.hex_color("multirate"), style.hex_color("single")
        self.resp_plot = gui.add_uplot(
            (np.array([0.01, 1.0]),) + tuple(np.ones(2) for _ in range(4)),
            ({"label": "omega [rad/s]"},
             {"label": "S multi-rate", "stroke": multi, "width": 2},
             {"label": "S single-rate", "stroke": single, "width": 2, "dash": [6, 4]},
             {"label": "T multi-rate", "stroke": multi, "width": 1},
             {"label": "T single-rate", "stroke": single, "width": 1, "dash": [6, 4]}),
            title="S and T at the plant input (largest singular value)",
            scales={"x": {"time": False, "distr": 3}, "y": {"distr": 3}}, legend=TIME_LEGEND, height=PLOT_HEIGHT)

    def show(self, pub: Published, snap: Snapshot | None) -> None:
        """Result ``pub``: its text and, when they arrived, its analyses (inside the caller's atomic())."""
        self.show_analysis(pub)
        self.analysis_md.content = analysis_text(pub, snap)

    def draw_runs(self, run: Any, overlays: dict[str, Any], failure_t: float | None, t_now: float) -> None:
        """The time plots of ``run`` with ``overlays`` (role -> run) and the failure mark, cursor at t_now."""
        self._series = {}
        for title, (shown, data, series) in zip(self.plots, time_plots(run, overlays, failure_t)):
            t_end = float(data[0][-1]) if len(data[0]) else 1.0
            self._set(title, "scales", dict(PLOT_SCALES, x={"time": False, "range": [0.0, 1.04 * t_end]}))
            self._set(title, "series", tuple(series) + (CURSOR_SERIES,))
            self._set(title, "title", shown)
            fixed = tuple(ser.get("scale") == FAILURE_SCALE for ser in series[1:])
            self._series[title] = (thinned_series(data, fixed), fixed)  # kept thinned: the cursor redraws from it
        self.draw_cursor(t_now)

    def _set(self, title: str, name: str, value: Any) -> None:
        """The plot's ``name`` set to ``value`` unless it is that already: viser casts a tuple of series
        element by element and sends it again even when it is equal (some 1 ms a publish over the plots)."""
        if self._sent.get((title, name)) != value:
            setattr(self.plots[title], name, value)
            self._sent[(title, name)] = value

    def draw_cursor(self, t_now: float) -> None:
        for title, (data, fixed) in self._series.items():
            self.plots[title].data = with_cursor(data, fixed, t_now)

    def show_analysis(self, pub: Any) -> None:
        """The dense multiplier check and Table 1 of ``pub`` (app.model.state.Published), when they arrived."""
        analysis = pub.analysis
        if not analysis:
            return
        if "responses" in analysis:
            r = analysis["responses"]
            self.resp_plot.data = (np.asarray(r["omega"], float), r["multi"]["S_max"], r["single"]["S_max"],
                                   r["multi"]["T_max"], r["single"]["T_max"])
        a, r = (np.asarray(v, dtype=float) for v in analysis["dense"])
        self.mult_plot.data = (np.degrees(a), r, np.ones_like(r))
        periods, norms = (np.asarray(v, dtype=float) for v in analysis["table1"])
        self.table1_plot.data = table1_marked(periods, norms, pub.settings.design.position_period,
                                              level_norm(pub.family))
        top = float(np.nanmax(self.table1_plot.data[1:]))
        right = float(np.max(self.table1_plot.data[0]))
        # room right of the last period and above the top norm: no marker or tick label cut at the edge
        self.table1_plot.scales = {"x": {"time": False, "range": [0.0, 1.08 * right]},
                                   "y": {"range": [0.9 * float(np.nanmin(self.table1_plot.data[1:])), 1.12 * top]}}
