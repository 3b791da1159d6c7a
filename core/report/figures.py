"""The figures of given runs and payloads (matplotlib Figures, no pyplot state): the Fig. 6-7 time
histories and the Fig. 8 path of a run, Table 1 and the GPS-period sweep."""

from __future__ import annotations

import numpy as np

from core import style
from core.flight.simulate import SimResult
from core.report.payloads import ratio_text
from core.text import plain_title

__all__ = ["FIG6_GROUPS", "time_series", "run_figure", "table1_figure", "sweep_figure"]


#: The Fig. 6 groups: (title, SimResult array, columns, labels, shown in degrees);
#: in the truth state x, v is at 0-2 and omega at 3-5.
FIG6_GROUPS = (
    ("actuation [deg]", "u", slice(0, 4), ("theta_0", "theta_1s", "theta_1c", "theta_0t"), True),
    ("v [m/s]", "x", slice(0, 3), ("u", "v", "w"), False),
    ("omega [deg/s]", "x", slice(3, 6), ("p", "q", "r"), True),
    ("p_E [m]", "p_E", slice(0, 3), ("x", "y", "z"), False),
    ("lambda_E [deg]", "lambda_E", slice(0, 3), ("phi", "theta", "psi"), True),
)


def time_series(run: SimResult) -> list[tuple[str, np.ndarray, list[tuple[str, np.ndarray]]]]:
    """The Fig. 6 groups of ``run``: (title, t, [(label, values)]), degrees where labelled."""
    t = np.asarray(run.t, dtype=float)
    out = []
    for title, attr, sl, labels, deg in FIG6_GROUPS:
        a = np.asarray(getattr(run, attr), dtype=float)[:, sl]
        if deg:
            a = np.degrees(a)
        out.append((title, t, [(lab, a[:, i]) for i, lab in enumerate(labels)]))
    return out


def _time_history(axes, runs: list[tuple[str, SimResult]]) -> None:
    """Fig. 6-7 panels on ``axes`` (one per FIG6_GROUPS entry): the first run in the channel colours, solid;
    a second (the single-rate run) in the same channel colours in its role's dash (core.style), each
    channel's twin beside it, listed once per legend (a line in the marker colour and that dash).
    Each legend sits right of its panel, outside the data (the figure needs a constrained layout)."""
    for r, (name, run) in enumerate(runs):
        for ax, (_title, t, series) in zip(axes, time_series(run)):
            for j, (lab, y) in enumerate(series):
                color = style.CHANNEL_HEX[j % len(style.CHANNEL_HEX)]
                if r == 0:
                    ax.plot(t, y, "-", lw=1.0, color=color, label=f"{lab} ({name})")
                else:  # one legend entry for the whole run, below: its channels lie over the first run's
                    ax.plot(t, y, lw=1.0, color=color, linestyle=style.mpl_linestyle("single"), label="_nolegend_")
            if r > 0:
                ax.plot([], [], lw=1.0, color=style.hex_color("marker"), linestyle=style.mpl_linestyle("single"),
                        label=name)
    for ax, (title, *_rest) in zip(axes, FIG6_GROUPS):
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    axes[-1].set_xlabel("t [s]")


#: the 3-D box of a run's figure drawn at this fraction of its axes (mplot3d fills them at 1): the axis and
#: tick labels, drawn outside the box, then lie within the axes and the figure, not cut at its edge
BOX_ZOOM = 0.8


def _path_3d(ax, runs: list[tuple[str, SimResult]], zoom: float = 1.0, legend_right: bool = False) -> None:
    """Fig. 8 panel: reference, flown paths and the first run's position fixes, north-east-up, equal scales;
    the box drawn at ``zoom`` of the axes, the legend over its top left corner or, ``legend_right``, right of
    the axes."""
    ref = runs[0][1].p_ref
    gps = runs[0][1].gps_p
    ax.computed_zorder = False  # mplot3d's depth sort would put the fixes over the lines again
    if gps.size:  # first and small, hollow, below the lines: the fixes never hide the paths
        ax.scatter(gps[:, 0], gps[:, 1], -gps[:, 2], s=6, marker="o", facecolors="none", linewidths=0.5,
                   edgecolors=style.hex_color("gps"), alpha=0.8, zorder=1, label=style.LABELS["gps"])
    ax.plot(ref[:, 0], ref[:, 1], -ref[:, 2], "--", color=style.hex_color("reference"), lw=1, zorder=2,
            label=style.LABELS["reference"])
    for (name, run), role in zip(runs, ("multirate", "single")):
        ax.plot(run.x[:, 6], run.x[:, 7], -run.x[:, 8], color=style.hex_color(role), lw=1.2, zorder=3,
                linestyle=style.mpl_linestyle(role), label=f"flown ({name})")
    pts = np.column_stack([ref[:, 0], ref[:, 1], -ref[:, 2]])
    mid, half = 0.5 * (pts.max(0) + pts.min(0)), 0.5 * (pts.max(0) - pts.min(0)).max() + 1.0
    ax.set_xlim(mid[0] - half, mid[0] + half)  # equal scales: a path is shown as flown
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=zoom)
    ax.set_xlabel("north [m]")
    ax.set_ylabel("east [m]")
    ax.set_zlabel("up [m]")
    if legend_right:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=True, framealpha=0.9)
    else:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=True, framealpha=0.9)


def run_figure(run: SimResult, single_run: SimResult | None = None, title: str = ""):
    """One figure of a run: the Fig. 6-7 time histories (the single-rate run dashed, if given)
    above the Fig. 8 3-D path. Returns a matplotlib Figure (no pyplot state)."""
    from matplotlib.figure import Figure

    runs = [("multi-rate", run)] + ([("single-rate", single_run)] if single_run is not None else [])
    fig = Figure(figsize=(8.5, 15.0), constrained_layout=True)
    grid = fig.add_gridspec(len(FIG6_GROUPS) + 3, 1)
    _time_history([fig.add_subplot(grid[i, 0]) for i in range(len(FIG6_GROUPS))], runs)
    # the whole box and its labels within the figure (BOX_ZOOM), the legend beside it, off the box
    _path_3d(fig.add_subplot(grid[len(FIG6_GROUPS):, 0], projection="3d"), runs, zoom=BOX_ZOOM, legend_right=True)
    if title:
        fig.suptitle(plain_title(title))  # a user's mission name: drawn as written, never as mathtext
    return fig


def table1_figure(t1: dict):
    """Table 1 (a table1_payload) on normalized axes: each curve divided by its t_sp = 0.02 s value, so
    that the trends compare honestly (the two helicopters' norms differ in scale). The legend sits below
    the axes. Returns a matplotlib Figure."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4.6), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(t1["t_sp"], t1["h2_normalized"], "o-", color=style.hex_color("multirate"), label="this toolkit (X-Cell 60)")
    paper = np.asarray(t1["paper_h2"], dtype=float)
    ax.plot(t1["t_sp"][: len(paper)], paper / paper[0], "s--", color=style.hex_color("reference"),
            label="paper (Vario X-treme)")
    ax.set_xlabel("position sampling period t_sp [s]")
    ax.set_ylabel("H2 norm / H2 norm at t_sp = 0.02 s")
    ax.set_title(f"Table 1: {ratio_text(t1)}", fontsize=10)
    ax.grid(alpha=0.3)
    fig.legend(loc="outside lower center", ncol=2, fontsize=9)
    return fig


def sweep_figure(payload: dict):
    """The GPS-period sweep (core.studies.sweep): RMS and peak |p_E| and the H2 norm against t_sp,
    multi-rate against single-rate, mean +- one standard deviation over the seeds."""
    from matplotlib.figure import Figure

    T = np.array([r["position_period_s"] for r in payload["rows"]])
    fig = Figure(figsize=(7.5, 7.0), constrained_layout=True)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, key, label in zip(axes[:2], ("rms_p_E_m", "peak_p_E_m"), ("RMS |p_E| [m]", "peak |p_E| [m]")):
        for design, marks in (("multi", "o-"), ("single", "s--")):
            mean = np.array([r[design][key]["mean"] for r in payload["rows"]])
            std = np.array([r[design][key]["std"] for r in payload["rows"]])
            ax.errorbar(T, mean, yerr=std, fmt=marks, capsize=3, label=f"{design}-rate")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    axes[2].plot(T, [r["multi"]["h2_norm"] for r in payload["rows"]], "o-", label="multi-rate")
    axes[2].plot(T, [r["single"]["h2_norm"] for r in payload["rows"]], "s--", label="single-rate")
    axes[2].set_ylabel("H2 norm (level flight)")
    axes[2].set_xscale("log")
    axes[2].set_xlabel("position sampling period t_sp [s]")
    axes[2].grid(alpha=0.3)
    axes[2].legend(loc="upper left", fontsize=8)
    noise = f"sensor noise, {payload['seeds']} seed(s)" if payload["noise"] else "noise-free"
    fig.suptitle(plain_title(f"GPS-period sweep: {payload['mission']}, {noise}"), fontsize=11)
    return fig
