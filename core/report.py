"""Reproductions of the paper's results: Table 1, run summaries, Figs. 6-8 analogs (matplotlib).

Everything here composes core computations into the payloads the CLI writes
(``mrtrack table1 | simulate | check | figures``) and the figures it saves.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path
from typing import Callable

import numpy as np

from core import style
from core.errors import SynthesisError
from core.lti_h2 import lti_h2_controller
from core.mission import Mission, load_mission
from core.multirate import H2Weights, h2_plant, theorem_iii3, zoh
from core.plant import partition
from core.rotorcraft.design import DesignConfig, DesignFamily, dense_check, design_for, frozen_closed_loops, linearize, table1
from core.rotorcraft.error_space import error_jacobians, regulated_output_matrix
from core.rotorcraft.paper import PAPER_TABLE1, TABLE1_PERIODS, paper_schedule
from core.rotorcraft.trim import trim
from core.simulate import SimResult, SimSettings, simulate
from core.text import plain_title

__all__ = ["FIG6_GROUPS", "time_series", "run_figure", "terminal_progress", "table1_payload", "ratio_text", "lti_h2_norm",
           "run_summary", "check_payload", "figures"]



def terminal_progress(label: str = "design family") -> Callable[[float, str], None]:
    """A progress bar on stderr for design_family's progress callback."""

    def show(frac: float, text: str) -> None:
        n = int(round(30 * frac))
        sys.stderr.write(f"\r{label} [{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  {text[:50]:<50}")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def lti_h2_norm(config: DesignConfig, alpha: float = 0.0) -> float:
    """Closed-loop H2 norm of the single-rate (t_sp = t_s) design as a standard LTI problem.

    Independent of core.h2: the textbook discrete-time H2 controller
    (core.lti_h2, scipy.linalg.solve_discrete_are on the unlifted plant),
    the closed loop assembled by python-control (``control.lft``) and its
    norm from python-control's ``control.norm(sys, 2)``.
    """
    import control

    tr = trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    Ad, Bd = zoh(A_e, B_e, config.base_period)
    sch = paper_schedule(position_period=config.base_period, base_period=config.base_period)
    P = h2_plant(Ad, Bd, np.eye(12), regulated_output_matrix(), sch, config.weights)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (M[0] for M in partition(P, sch.n_outputs, sch.n_inputs))
    AK, BK, CK, DK = lti_h2_controller(A, B1, B2, C1, C2, D12, D21)
    K = control.ss(AK, BK, CK, DK, config.base_period)
    Pss = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), P.D[0], config.base_period)
    # python-control's lft is the lower LFT with positive feedback u = K y, as ours
    cl = Pss.lft(K, ny=sch.n_outputs, nu=sch.n_inputs)
    return float(control.norm(cl, 2))


def table1_payload(config: DesignConfig | None = None, periods=TABLE1_PERIODS) -> dict:
    """Table 1: closed-loop H2 norm against t_sp at V = 1 m/s, gamma = 0, yaw rate 0, psi_CT = 0."""
    config = config or DesignConfig(speed=1.0)
    sweep = table1(config, periods)
    for T, err in zip(sweep.periods, sweep.errors):
        if err:
            raise SynthesisError(f"Table 1 point t_sp = {T} s failed: {err}", "table1 point")
    h2 = [float(v) for v in sweep.norms]
    out = {
        "t_sp": [float(T) for T in sweep.periods],
        "h2": h2,
        "h2_normalized": [v / h2[0] for v in h2],
        "lti_h2": lti_h2_norm(config),
        "ratio_last_first": h2[-1] / h2[0],
        "ratio_periods": [float(sweep.periods[-1]), float(sweep.periods[0])],  # t_sp of the ratio: h2(last) / h2(first)
        "paper_h2": list(PAPER_TABLE1),
        "paper_ratio_last_first": PAPER_TABLE1[-1] / PAPER_TABLE1[0],
    }
    if set(TABLE1_PERIODS) <= set(out["t_sp"]):  # the paper's trend, on its own periods
        ours = np.array([h2[out["t_sp"].index(T)] for T in TABLE1_PERIODS])
        paper = np.asarray(PAPER_TABLE1) / PAPER_TABLE1[0]
        out["paper_normalized"] = paper.tolist()
        out["trend_max_relative_error"] = float(np.max(np.abs(ours / ours[0] / paper - 1.0)))
    return out


def ratio_text(t1: dict, digits: int = 3) -> str:
    """"ratio h2(T1)/h2(T0) = r (paper ...)" of a table1_payload, with the periods it was computed at; the
    paper's ratio is its 0.4 s over 0.02 s, said so when the periods differ."""
    first, last = t1["t_sp"][0], t1["t_sp"][-1]  # ratio_last_first is h2 at the last over h2 at the first
    paper = (t1.get("paper_ratio_last_first", PAPER_TABLE1[-1] / PAPER_TABLE1[0]), TABLE1_PERIODS[-1], TABLE1_PERIODS[0])
    same = abs(last - paper[1]) < 1e-12 and abs(first - paper[2]) < 1e-12
    ref = f"paper {paper[0]:.{digits}f}" if same else f"paper h2({paper[1]:g})/h2({paper[2]:g}) = {paper[0]:.{digits}f}"
    return f"ratio h2({last:g})/h2({first:g}) = {t1['ratio_last_first']:.{digits}f} ({ref})"


def run_summary(run: SimResult, mission: Mission, u_max) -> dict:
    """The JSON of ``mrtrack simulate``: per-segment steady errors over the last 2 s, peaks, times."""
    segs = []
    for i, seg in enumerate(mission.segments):
        sel = run.segment == i
        if not sel.any():
            segs.append({"kind": seg.kind, "p_e_m": None, "psi_e_deg": None})
            continue
        t_end = run.t[sel].max()
        last = sel & (run.t >= t_end - 2.0)
        segs.append({
            "kind": seg.kind,
            "p_e_m": float(np.linalg.norm(run.x_e[last, 6:9], axis=1).mean()),
            "psi_e_deg": float(np.degrees(np.abs(run.x_e[last, 11]).mean())),
        })
    return {
        "status": run.status,
        "segments": segs,
        "peak_p_E_m": float(np.linalg.norm(run.p_E, axis=1).max()),
        "peak_actuator_fraction": [float(v) for v in (np.abs(run.u) / np.asarray(u_max)).max(axis=0)],
        "design_s": float(run.design_s),
        "simulate_s": float(run.simulate_s),
    }


def check_payload(design: DesignFamily, dense_n: int = 201, certify: bool = False, per_tick: bool = False) -> dict:
    """Theorem III.3 per grid point, the dense-grid multiplier, the linearization mismatches, and the
    velocity implementation against Eq. 23 in single-rate flight (Sec. IV.B; core.rotorcraft.checks,
    on the paper's missions with the single-rate designs of ``design``'s weights)."""
    from core.rotorcraft.checks import linearization_mismatch, velocity_implementation_check

    rows = []
    for a, tr in zip(design.alphas, design.trims):
        Ad, Bd, Cm, Cr, _ = linearize(design.config, float(a), tr)
        rep = theorem_iii3(Ad, Bd, Cm, Cr, design.schedule)
        rows.append({"alpha_deg": float(np.degrees(a)), "conditions": {c.name: bool(c.passed) for c in rep.conditions}})
    _, radii = dense_check(design, dense_n)
    good, naive = linearization_mismatch(design)
    out = {
        "theorem_iii3": rows,
        # per grid point: the relative residuals of the two Riccati solutions (max and per tick), the start
        # each took, Newton steps, and any accuracy warning (core.h2.Residuals)
        "riccati_residuals": [{"alpha_deg": float(np.degrees(a)), **r} for a, r in zip(design.alphas, design.residuals)],
        "dense_grid_max_multiplier": float(radii.max()),
        "linearization_mismatch": float(good),
        "naive_linearization_mismatch": float(naive),
        "velocity_implementation": velocity_implementation_check(design.config.weights),
    }
    if certify:
        out["certificate"] = certificate_payload(design, per_tick=per_tick)
    return out


#: The largest closed-loop state size for which the per-tick certificate is searched with cvxpy + Clarabel
#: (core.lmi.certify_family). Measured here: the lifted 56-state LMI of the paper-size G_a loops alone
#: passed 19 GB in Clarabel (benchmarks/bench_certificate.py --clarabel); 16-state periodic families take
#: seconds (tests/test_lmi.py). Larger loops get core.common_lyapunov: the lifted certificate, bisected
#: (about 45 s for the helicopter), or with ``per_tick`` one matrix per tick, not bisected (minutes).
CERTIFY_MAX_STATES = 24


def certificate_payload(design: DesignFamily, max_states: int = CERTIFY_MAX_STATES, tol: float = 1e-4,
                        per_tick: bool = False) -> dict:
    """Common Lyapunov certificate over the grid and its midpoints.

    Loops of at most ``max_states`` states: one Lyapunov matrix per tick,
    cvxpy + Clarabel (core.lmi.certify_family). Larger: the lifted
    certificate, one Lyapunov matrix per period, by core.common_lyapunov
    (which also proves, by multipliers, the rates below which none exists).
    ``tol``: the bisection tolerance on the per-tick rate. ``per_tick``
    asks core.common_lyapunov for one Lyapunov matrix per tick instead
    (switching allowed at every tick; one feasibility solve at rho = 1, not
    bisected: about 5 min for the helicopter's loops). The payload
    carries the certificate itself (``P``, blocks x n x n, in the closed
    loops' coordinates: G_a's states, then C_K's) so that it can be checked
    independently, and the alphas of the loops it covers.
    """
    from core import common_lyapunov, lmi

    g = design.alphas
    alphas = np.sort(np.concatenate([g, 0.5 * (g[1:] + g[:-1])]))
    loops = frozen_closed_loops(design, alphas)
    n_cl = loops[0].n
    clarabel = n_cl <= max_states and not per_tick
    if clarabel:
        res = lmi.certify_family(loops, tol=tol)
    elif per_tick:
        res = common_lyapunov.common_certificate(loops, blocks=loops[0].h, bisect=False)
    else:
        res = common_lyapunov.common_certificate(loops, blocks=1, tol=tol)
    return {"systems": int(alphas.size), "states": int(n_cl), "blocks": res.blocks, "found": bool(res.found),
            "rho": res.rho, "rate": res.rate, "margin": res.margin, "lower_bound": float(res.lower_bound),
            "excluded_below": res.excluded_below, "kappa": res.kappa, "message": res.message,
            "route": "cvxpy + Clarabel" if clarabel else "core.common_lyapunov",
            "alphas_deg": [float(a) for a in np.degrees(alphas)],
            "P": None if res.P is None else res.P.tolist()}


# -- figures -----------------------------------------------------------------------------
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
    a second (the single-rate run) in its role's colour and dash (core.style), listed once per legend.
    Each legend sits right of its panel, outside the data (the figure needs a constrained layout)."""
    for r, (name, run) in enumerate(runs):
        for ax, (_title, t, series) in zip(axes, time_series(run)):
            for j, (lab, y) in enumerate(series):
                if r == 0:
                    ax.plot(t, y, "-", lw=1.0, color=style.CHANNEL_HEX[j % len(style.CHANNEL_HEX)],
                            label=f"{lab} ({name})")
                else:  # one legend entry for the whole run: its channels lie over the first run's
                    ax.plot(t, y, lw=1.0, color=style.hex_color("single"), linestyle=style.mpl_linestyle("single"),
                            label=name if j == 0 else "_nolegend_")
    for ax, (title, *_rest) in zip(axes, FIG6_GROUPS):
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    axes[-1].set_xlabel("t [s]")


def _path_3d(ax, runs: list[tuple[str, SimResult]]) -> None:
    """Fig. 8 panel: reference, flown paths and the first run's position fixes, north-east-up, equal scales."""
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
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("north [m]")
    ax.set_ylabel("east [m]")
    ax.set_zlabel("up [m]")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=True, framealpha=0.9)


def run_figure(run: SimResult, single_run: SimResult | None = None, title: str = ""):
    """One figure of a run: the Fig. 6-7 time histories (the single-rate run dashed, if given)
    above the Fig. 8 3-D path. Returns a matplotlib Figure (no pyplot state)."""
    from matplotlib.figure import Figure

    runs = [("multi-rate", run)] + ([("single-rate", single_run)] if single_run is not None else [])
    fig = Figure(figsize=(8.5, 14.0), constrained_layout=True)
    grid = fig.add_gridspec(len(FIG6_GROUPS) + 2, 1)
    _time_history([fig.add_subplot(grid[i, 0]) for i in range(len(FIG6_GROUPS))], runs)
    _path_3d(fig.add_subplot(grid[len(FIG6_GROUPS):, 0], projection="3d"), runs)
    if title:
        fig.suptitle(plain_title(title))  # a user's mission name: drawn as written, never as mathtext
    return fig


def figures(out_dir: str | Path, progress=None, weights: H2Weights | None = None,
            position_period: float = 0.4, helix_weights: H2Weights | None = None,
            formats: tuple[str, ...] = ("png", "pdf")) -> list[Path]:
    """Fig. 6-8 analogs and Table 1 (plot and CSV) as PNG and PDF files in out_dir, designed with
    ``weights`` (default: DesignConfig's) and the GPS period ``position_period`` [s]; the second
    flight (paper-helix, Fig. 7) with ``helix_weights`` when given (the paper retunes its weights for
    it), else ``weights``; each figure in every one of ``formats``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def save(fig, stem):
        for ext in formats:
            p = out / f"{stem}.{ext}"
            fig.savefig(p, dpi=120)
            written.append(p)
        plt.close(fig)

    ramp, helix = load_mission("paper-ramp"), load_mission("paper-helix")
    fam_m = design_for(ramp, "multi", progress, position_period, weights)
    fam_s = design_for(ramp, "single", progress, position_period, weights)
    multi, single = simulate(fam_m, ramp), simulate(fam_s, ramp)
    fig = plt.figure(figsize=(9.5, 11), layout="constrained")
    _time_history(fig.subplots(len(FIG6_GROUPS), 1, sharex=True), [("multi-rate", multi), ("single-rate", single)])
    fig.suptitle("Fig. 6 analog: paper-ramp, multi-rate (solid) vs single-rate (dashed)")
    save(fig, "fig6_paper_ramp")

    fam_h = design_for(helix, "multi", progress, position_period, weights if helix_weights is None else helix_weights)
    hel = simulate(fam_h, helix, SimSettings(noise=True, seed=1))
    fig = plt.figure(figsize=(9.5, 11), layout="constrained")
    _time_history(fig.subplots(len(FIG6_GROUPS), 1, sharex=True), [("multi-rate, noise", hel)])
    fig.suptitle("Fig. 7 analog: paper-helix with sensor noise")
    save(fig, "fig7_paper_helix_noise")

    fig = plt.figure(figsize=(11, 5))
    for i, (name, run) in enumerate((("paper-ramp", multi), ("paper-helix (noise)", hel))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        _path_3d(ax, [("multi-rate", run)])
        ax.set_title(name)
    fig.suptitle("Fig. 8 analog: the two maneuvers")
    save(fig, "fig8_maneuvers_3d")

    t1 = table1_payload(None if weights is None else DesignConfig(speed=1.0, weights=weights))
    save(table1_figure(t1), "table1")
    csv_path = out / "table1.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_sp_s", "h2", "paper_h2"])
        for row in zip(t1["t_sp"], t1["h2"], t1["paper_h2"]):
            w.writerow(row)
    written.append(csv_path)
    return written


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
    """The GPS-period sweep (core.sweep): RMS and peak |p_E| and the H2 norm against t_sp,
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
