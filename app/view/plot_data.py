"""What the dashboard's uPlot plots draw: the Fig. 6 time plots with their overlays, the |p_E|(t) strip,
the playback cursor and the Table 1 mark (pure functions of the runs; the panels send the result).

Every series is thinned to some PLOT_POINTS samples (the page draws some 400 px): a long flight at the
0.01 s tick is 180,000 samples a series. Colours and dashes are core.style's: the run on screen in the
channel colours, solid; the single-rate run in the same channel colours, dashed (each channel's twin
beside it); the baseline in its role's colour, dotted.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from core import style
from core.report import figures

PLOT_POINTS = 1000  # samples per plotted series at most

#: the failure mark's and the cursor's own uPlot scale, fixed at [0, 1] (their values must not widen y)
FAILURE_SCALE = "failure"
PLOT_SCALES = {"x": {"time": False, "auto": True}, FAILURE_SCALE: {"auto": False, "range": [0.0, 1.0]}}
#: the playback cursor: a vertical spike on FAILURE_SCALE at t_now, below the range (clipped away)
#: elsewhere. Finite everywhere: a series on the y scale that starts with NaN blanks a uPlot plot, and one
#: with NaN gaps is dropped where uPlot thins a dense series.
#: uPlot gives a series' legend row its ``class``: rows of this class are hidden (app.session.status_panel.PAGE_CSS),
#: so that an overlaid run is listed once, not once per channel, and the legend fits on one line
NO_LEGEND = "mrtrack-nolegend"
CURSOR_SERIES = {"label": "playback t", "stroke": style.hex_color("marker"), "width": 1.5, "scale": FAILURE_SCALE,
                 "class": NO_LEGEND}
#: the time plots' legend: labels only (no live values), so that it fits on one line
TIME_LEGEND = {"live": False}
#: the overlaid runs of the time plots, by role: (legend label, line width)
OVERLAYS = {"single": ("single-rate", 1.2), "baseline": ("baseline", 1.2)}


def thinned_series(data: tuple[np.ndarray, ...], fixed: tuple[bool, ...]) -> tuple[np.ndarray, ...]:
    """``data`` = (x, *ys) thinned to some PLOT_POINTS samples, keeping the last one and the peak of every
    fixed-scale mark series (``fixed[i]`` True for ys[i]). Thinning thinned data changes nothing."""
    x = np.asarray(data[0], dtype=float)
    ys = [np.asarray(y, dtype=float) for y in data[1:]]
    n = len(x)
    if not n:
        return (x,) + tuple(ys)
    keep: list[np.ndarray | list[int]] = [np.arange(0, n, max(1, n // PLOT_POINTS)), [n - 1]]
    keep += [[int(np.argmax(y))] for y, f in zip(ys, fixed) if f]
    idx = np.unique(np.concatenate(keep))
    return (x[idx],) + tuple(y[idx] for y in ys)


def with_cursor(data: tuple[np.ndarray, ...], fixed: tuple[bool, ...], t_now: float) -> tuple[np.ndarray, ...]:
    """uPlot data (x, *ys, cursor) of one time plot: ``data`` (thinned by :func:`thinned_series`), two samples at
    ``t_now`` inserted (the y-scale series interpolated there, so their lines are unchanged; marks at -1,
    below their range), and the cursor series: 1 (the top of the mark scale) at those two, -1 elsewhere."""
    x, *ys = (np.asarray(d, dtype=float) for d in data)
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


def on_axis(x: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y(t)`` shown on the plot's time axis ``x``: exact where the ticks agree (same base tick),
    NaN (a gap) outside the run's time span."""
    if len(t) == len(x) and np.array_equal(t, x):
        return y
    if len(t) < 2:
        return np.full(len(x), np.nan)
    return np.interp(x, t, y, left=np.nan, right=np.nan)


def strip_data(run: Any, single_run: Any | None) -> tuple[np.ndarray, ...]:
    """The |p_E|(t) strip's data: t and |p_E| of ``run`` and, when flown, on the same ticks, of
    ``single_run`` (a run that stopped early ends in a gap), thinned to PLOT_POINTS samples."""
    t = np.asarray(run.t, dtype=float)
    multi = np.linalg.norm(np.asarray(run.p_E, dtype=float), axis=1)
    if single_run is None:
        return thinned_series((t, multi), (False,))
    ys = np.linalg.norm(np.asarray(single_run.p_E, dtype=float), axis=1)
    return thinned_series((t, multi, on_axis(t, np.asarray(single_run.t, dtype=float), ys)), (False, False))


#: the strip's series: time, the multi-rate and the single-rate |p_E| (and the playback cursor, CURSOR_SERIES)
STRIP_SERIES = ({"label": "t [s]"}, {"label": "multi-rate", "stroke": style.hex_color("multirate"), "width": 1.5},
                {"label": "single-rate", "stroke": style.hex_color("single"), "width": 1.5,
                 "dash": style.uplot_dash("single")})


def strip_scales(t_end: float) -> dict:
    """The strip's uPlot scales: x fixed at the run's span [0, ``t_end``] (at least 0.02 s) and the cursor's
    own fixed scale (FAILURE_SCALE)."""
    return {"x": {"time": False, "range": [0.0, max(float(t_end), 0.02)]}, FAILURE_SCALE: PLOT_SCALES[FAILURE_SCALE]}


def failure_spike(x: np.ndarray, failure_t: float) -> np.ndarray:
    """A vertical line at ``failure_t`` on the failure scale: 1 (its top) at that tick, -1 (below its
    range, clipped away) elsewhere. Finite everywhere: uPlot thins a dense series per pixel column
    and a NaN in a column drops the point."""
    mark = np.full(len(x), -1.0)
    mark[int(np.argmin(np.abs(x - failure_t)))] = 1.0
    return mark


def _overlay_series(role: str, k: int, channel: str = "") -> dict:
    """The uPlot series of channel ``k`` (labelled ``channel``) of an overlaid run, in its role's dash: the
    single-rate run in the channel's own colour (each channel's twin beside it), its legend row hidden
    (NO_LEGEND: :func:`legend_series` names the run once); the baseline in its role's colour, the legend
    listing its first channel only (the run's name), the others' rows hidden."""
    label, width = OVERLAYS[role]
    if role == "single":
        return {"label": f"{channel or k + 1} {label}", "stroke": style.CHANNEL_HEX[k % len(style.CHANNEL_HEX)],
                "width": width, "dash": style.uplot_dash(role), "class": NO_LEGEND}
    ser = {"label": label if k == 0 else f"{label} {k + 1}", "stroke": style.hex_color(role), "width": width,
           "dash": style.uplot_dash(role)}
    return ser if k == 0 else dict(ser, **{"class": NO_LEGEND})


#: the class of a legend row whose marker is drawn dashed (app.session.status_panel.PAGE_CSS)
DASHED_LEGEND = "mrtrack-dashed"


def legend_series(role: str) -> dict:
    """A series drawn nowhere (on FAILURE_SCALE, below its range: give it -1 everywhere) that names the
    overlaid run ``role`` once in the legend, its marker in the marker colour and dashed: the run's
    channels are drawn in the channels' colours."""
    return {"label": OVERLAYS[role][0], "stroke": style.hex_color("marker"), "width": OVERLAYS[role][1],
            "scale": FAILURE_SCALE, "class": DASHED_LEGEND}


def time_plots(run: Any, overlays: dict[str, Any], failure_t: float | None) -> list[tuple[str, tuple, tuple]]:
    """Per Fig. 6 group: (title, uPlot data, uPlot series) of ``run`` (channel colours, solid), the
    overlaid runs ``overlays`` (role -> SimResult; "single" and/or "baseline") in their role's colour and
    dash, and, for a flight that stopped early, the failure mark (a spike at the time it stopped)."""
    cur = figures.time_series(run)
    others = {role: figures.time_series(r) for role, r in overlays.items() if r is not None}
    out = []
    for g, (title, t, series) in enumerate(cur):
        x = max([t] + [o[g][1] for o in others.values()], key=len)  # the longest run's ticks
        data = [x] + [on_axis(x, t, y) for _, y in series]
        ser = [{"label": "t [s]"}] + [{"label": lab, "stroke": style.CHANNEL_HEX[i % len(style.CHANNEL_HEX)],
                                       "width": 1.5} for i, (lab, _) in enumerate(series)]
        for role, groups in others.items():
            for k, (lab, y) in enumerate(groups[g][2]):
                data.append(on_axis(x, groups[g][1], y))
                ser.append(_overlay_series(role, k, lab))
            if role == "single":  # its one legend row
                data.append(np.full(len(x), -1.0))
                ser.append(legend_series(role))
        if failure_t is not None and len(x):
            data.append(failure_spike(x, failure_t))
            ser.append({"label": "flight failure", "stroke": style.hex_color("failure"), "width": 2,
                        "scale": FAILURE_SCALE, "class": NO_LEGEND})  # the plot's title says it
        shown = title if failure_t is None else f"{title}: flight stopped at {failure_t:.2f} s"
        out.append((shown, tuple(np.asarray(d, dtype=float) for d in data), tuple(ser)))
    return out


def table1_marked(periods: np.ndarray, norms: np.ndarray, current: float, current_norm: float):
    """Table 1 plot data (periods, norms, marker): the marker series is NaN except at the current GPS
    period (inserted when it is not one of Table 1's periods, the norms NaN there), where it is the
    current design's H2 norm at alpha = 0."""
    p, n = np.asarray(periods, dtype=float), np.asarray(norms, dtype=float)
    hit: np.ndarray | list[int] = np.flatnonzero(np.isclose(p, current, rtol=0, atol=1e-9))
    if not len(hit):
        k = int(np.searchsorted(p, current))
        p, n = np.insert(p, k, current), np.insert(n, k, np.nan)
        hit = [k]
    mark = np.full(len(p), np.nan)
    mark[hit[0]] = current_norm
    return p, n, mark
