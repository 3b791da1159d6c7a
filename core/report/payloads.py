"""The JSON payloads of the command line (``mrtrack table1 | simulate | check``): Table 1, run summaries,
the Theorem III.3 and linearization checks, and the common Lyapunov certificate."""

from __future__ import annotations

from typing import Any

import numpy as np

from core.errors import SynthesisError
from core.flight.mission import Mission
from core.flight.simulate import SimResult
from core.multirate.theorem import theorem_iii3
from core.report.lti_check import lti_h2_norm
from core.rotorcraft.design import DesignConfig, DesignFamily, table1
from core.rotorcraft.paper import PAPER_TABLE1, TABLE1_PERIODS

__all__ = ["table1_payload", "ratio_text", "run_summary", "check_payload", "CERTIFY_MAX_STATES", "certificate_payload"]


def table1_payload(config: DesignConfig | None = None, periods=TABLE1_PERIODS) -> dict:
    """Table 1: closed-loop H2 norm against t_sp at V = 1 m/s, gamma = 0, yaw rate 0, psi_CT = 0; ``config``
    default: with the preset of no mission (core.rotorcraft.presets.preset_for), as ``mrtrack table1``."""
    from core.rotorcraft.presets import weights_for

    config = config or DesignConfig(speed=1.0, weights=weights_for(None))
    sweep = table1(config, periods)
    for T, err in zip(sweep.periods, sweep.errors):
        if err:
            raise SynthesisError(f"Table 1 point t_sp = {T} s failed: {err}", "table1 point")
    h2 = [float(v) for v in sweep.norms]
    t_sp = [float(T) for T in sweep.periods]
    out: dict[str, Any] = {
        "t_sp": t_sp,
        "h2": h2,
        "h2_normalized": [v / h2[0] for v in h2],
        "lti_h2": lti_h2_norm(config),
        "ratio_last_first": h2[-1] / h2[0],
        "ratio_periods": [float(sweep.periods[-1]), float(sweep.periods[0])],  # t_sp of the ratio: h2(last) / h2(first)
        "paper_h2": list(PAPER_TABLE1),
        "paper_ratio_last_first": PAPER_TABLE1[-1] / PAPER_TABLE1[0],
    }
    if set(TABLE1_PERIODS) <= set(t_sp):  # the paper's trend, on its own periods
        ours = np.array([h2[t_sp.index(T)] for T in TABLE1_PERIODS])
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
    """The JSON of ``mrtrack simulate``: per-segment steady errors over the last 2 s, peaks, times; an error at
    most ``round_off`` (core.flight.metrics.ROUND_OFF: a noise-free flight's first segment) written as 0."""
    from core.flight.metrics import ROUND_OFF, above_round_off

    segs: list[dict[str, Any]] = []
    for i, seg in enumerate(mission.segments):
        sel = run.segment == i
        if not sel.any():
            segs.append({"kind": seg.kind, "p_e_m": None, "psi_e_deg": None})
            continue
        t_end = run.t[sel].max()
        last = sel & (run.t >= t_end - 2.0)
        segs.append({
            "kind": seg.kind,
            "p_e_m": above_round_off(float(np.linalg.norm(run.x_e[last, 6:9], axis=1).mean())),
            "psi_e_deg": above_round_off(float(np.degrees(np.abs(run.x_e[last, 11]).mean()))),
        })
    return {
        "status": run.status,
        "segments": segs,
        "round_off": ROUND_OFF,
        "peak_p_E_m": above_round_off(float(np.linalg.norm(run.p_E, axis=1).max())),
        "peak_actuator_fraction": [float(v) for v in (np.abs(run.u) / np.asarray(u_max)).max(axis=0)],
        "design_s": float(run.design_s),
        "simulate_s": float(run.simulate_s),
    }


def check_payload(design: DesignFamily, dense_n: int = 201, certify: bool = False, per_tick: bool = False) -> dict:
    """Theorem III.3 per grid point, the dense-grid multiplier, the linearization mismatches, and the
    velocity implementation against Eq. 23 in single-rate flight (Sec. IV.B; core.studies.checks,
    on the paper's missions with the single-rate designs of ``design``'s weights). Any vehicle's family
    (core.fleet.registry); the velocity implementation is the helicopter's only (its check flies the paper's
    missions), so another vehicle's payload has none."""
    from core.fleet.registry import vehicle_of
    from core.studies.checks import linearization_mismatch, velocity_implementation_check

    v = vehicle_of(design.config)
    rows = []
    for a, tr in zip(design.alphas, design.trims):
        Ad, Bd, Cm, Cr, _ = v.linearize(design.config, float(a), tr)
        rep = theorem_iii3(Ad, Bd, Cm, Cr, design.schedule)
        rows.append({"alpha_deg": float(np.degrees(a)), "conditions": {c.name: bool(c.passed) for c in rep.conditions}})
    _, radii = v.dense_check(design, dense_n)
    good, naive = linearization_mismatch(design)
    out = {
        "theorem_iii3": rows,
        # per grid point: the relative residuals of the two Riccati solutions (max and per tick), the start
        # each took, Newton steps, and any accuracy warning (core.periodic.h2.Residuals)
        "riccati_residuals": [{"alpha_deg": float(np.degrees(a)), **r} for a, r in zip(design.alphas, design.residuals)],
        "dense_grid_max_multiplier": float(radii.max()),
        "linearization_mismatch": float(good),
        "naive_linearization_mismatch": float(naive),
    }
    if v.name == "xcell60":
        out["velocity_implementation"] = velocity_implementation_check(design.config.weights)
    if certify:
        out["certificate"] = certificate_payload(design, per_tick=per_tick)
    return out


#: The largest closed-loop state size for which the per-tick certificate is searched with cvxpy + Clarabel
#: (core.periodic.lmi.certify_family). Measured here: the lifted 56-state LMI of the paper-size G_a loops alone
#: passed 19 GB in Clarabel (benchmarks/bench_certificate.py --clarabel); 16-state periodic families take
#: seconds (tests/core/periodic/test_lmi.py). Larger loops get core.periodic.common_lyapunov: the lifted certificate, bisected
#: (about 45 s for the helicopter), or with ``per_tick`` one matrix per tick, not bisected (minutes).
CERTIFY_MAX_STATES = 24


def certificate_payload(design: DesignFamily, max_states: int = CERTIFY_MAX_STATES, tol: float = 1e-4,
                        per_tick: bool = False) -> dict:
    """Common Lyapunov certificate over the grid and its midpoints.

    Loops of at most ``max_states`` states: one Lyapunov matrix per tick,
    cvxpy + Clarabel (core.periodic.lmi.certify_family). Larger: the lifted
    certificate, one Lyapunov matrix per period, by core.periodic.common_lyapunov
    (which also proves, by multipliers, the rates below which none exists).
    ``tol``: the bisection tolerance on the per-tick rate. ``per_tick``
    asks core.periodic.common_lyapunov for one Lyapunov matrix per tick instead
    (switching allowed at every tick; one feasibility solve at rho = 1, not
    bisected: about 5 min for the helicopter's loops). The payload
    carries the certificate itself (``P``, blocks x n x n, in the closed
    loops' coordinates: G_a's states, then C_K's) so that it can be checked
    independently, and the alphas of the loops it covers.
    """
    from core.fleet.registry import vehicle_of
    from core.multirate.grid_design import frozen_loop
    from core.periodic import common_lyapunov, lmi

    g = design.alphas
    alphas = np.sort(np.concatenate([g, 0.5 * (g[1:] + g[:-1])]))
    v = vehicle_of(design.config)  # the frozen loops on the vehicle's own linearization
    loops = [frozen_loop(tuple(v.linearize(design.config, float(a))[:4]), design.schedule,
                         design.fit.controller(float(a))) for a in alphas]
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
            "route": "cvxpy + Clarabel" if clarabel else "core.periodic.common_lyapunov",
            "alphas_deg": [float(a) for a in np.degrees(alphas)],
            "P": None if res.P is None else res.P.tolist()}
