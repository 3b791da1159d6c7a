"""Benchmark: the Riccati route against the LMI route (cvxpy + Clarabel) at the paper's size.

Plant: core.periodic.random_plants.paper_sized_plant, a random stand-in with the sizes
and sampling pattern of the paper's G_a (28 states, 20 disturbances, 4
controls, 32 performance outputs, 16 measurements, h = 20), or with
--plant ga the helicopter's own H2 design plant on G_a.

With --start (the default for --plant ga), the state-feedback SDP is solved in
the coordinates of a start gain (core.periodic.lmi.h2syn_state_feedback_lmi, ``start``):
the gain of scipy's DARE of the lifted problem at every phase
(core.periodic.riccati.lifted_control_dare, independent of the SDA route), and, to show
that the SDP optimizes rather than reproduces its start, again from a start
gain scaled by 0.8 (a stabilizing gain with a clearly worse norm). Without it
(--no-start) the SDP runs in the plant's own coordinates.

Timed in one run:
- state-feedback synthesis: Riccati (core.periodic.riccati.solve_control_riccati, the
  gains, the closed loop A + B2 F, C1 + D12 F, B1 and its Lyapunov norm)
  against core.periodic.lmi.h2syn_state_feedback_lmi;
- norm: core.periodic.systems.h2norm (Lyapunov) against core.periodic.lmi.h2norm_lmi, on the
  Riccati state-feedback closed loop (28 states);
- with --full-norm, also the LMI norm of the Riccati output-feedback closed
  loop (h2syn, 56 states; minutes and GBs: see the printed sizes);
- with --output-feedback, core.periodic.lmi.h2syn_lmi at this size (not advised:
  the cones are 4n + nw = 132 wide, far beyond what Clarabel's dense cone
  algebra does in minutes).

For each LMI solve: cvxpy's compile time (problem.compilation_time),
Clarabel's solve time (solver_stats.solve_time), iterations, and the peak
resident memory of the process after the step.

Usage: python3 benchmarks/bench_lmi.py [--repeats N] [--json PATH] [--plant random|ga] [--start | --no-start]
       [--full-norm] [--output-feedback]

Recorded: benchmarks/results/lmi.json / lmi.txt (default run) and
lmi.full.json / lmi.full.txt (--full-norm; that run shared the 2 cores with
a test run during its state-feedback step, so its timings there are ~10-40%
high). Memory: the default run peaks near 7 GB, --full-norm near 12 GB; run
it under `ulimit -v` on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import time

import numpy as np

from core.periodic import lmi
from core.periodic.h2 import h2syn, partition
from core.periodic.random_plants import paper_sized_plant
from core.periodic.riccati import lifted_control_dare, solve_control_riccati
from core.periodic.systems import PeriodicSS, h2norm


def peak_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # KiB on Linux


def timed(fn, repeats: int):
    out, val = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        val = fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out), val


def riccati_state_feedback(P: PeriodicSS, nmeas: int, ncon: int):
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    F = np.stack(solve_control_riccati(A, B2, C1, D12).F)
    cl = PeriodicSS(A + B2 @ F, B1, C1 + D12 @ F, np.zeros((P.h, C1.shape[1], B1.shape[2])))
    return cl, h2norm(cl)


def lifted_dare_gain(P: PeriodicSS, nmeas: int, ncon: int) -> np.ndarray:
    """The optimal state-feedback gain from scipy's DARE of the lifted problem at every phase."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    h = P.h
    X = [lifted_control_dare(list(A), list(B2), list(C1), list(D12), phase=k) for k in range(h)]
    return np.stack([-np.linalg.solve(D12[k].T @ D12[k] + B2[k].T @ X[(k + 1) % h] @ B2[k],
                                      B2[k].T @ X[(k + 1) % h] @ A[k] + D12[k].T @ C1[k]) for k in range(h)])


def info_dict(info: lmi.SolveInfo) -> dict:
    return {
        "status": info.status,
        "total_s": info.total_s,
        "cvxpy_compile_s": info.compile_s,
        "clarabel_solve_s": info.solve_s,
        "other_s (problem construction, result extraction)": info.total_s - info.compile_s - info.solve_s,
        "iterations": info.iterations,
        "cvxpy_variables": info.variables,
        "psd_constraints": info.constraints,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--json", default=None)
    ap.add_argument("--full-norm", action="store_true")
    ap.add_argument("--output-feedback", action="store_true")
    ap.add_argument("--plant", choices=("random", "ga"), default="random",
                    help="random: paper_sized_plant(default_rng(0)); ga: the helicopter's H2 plant on G_a at "
                    "V = 1 m/s, gamma = 0, t_sp = 0.4 s (core.rotorcraft.design)")
    ap.add_argument("--start", dest="start", action="store_true", default=None,
                    help="solve the state-feedback SDP in a start gain's coordinates (default for --plant ga)")
    ap.add_argument("--no-start", dest="start", action="store_false")
    args = ap.parse_args()
    if args.start is None:
        args.start = args.plant == "ga"

    if args.plant == "ga":
        from core.multirate.structure import h2_plant
        from core.rotorcraft.design import DesignConfig, linearize

        cfg = DesignConfig()
        Ad, Bd, Cm, Cr, _ = linearize(cfg, 0.0)
        P = h2_plant(Ad, Bd, Cm, Cr, cfg.schedule, cfg.weights)
        label = "the helicopter's H2 design plant on G_a (Eq. 17), V = 1 m/s, gamma = 0, t_sp = 0.4 s"
    else:
        P = paper_sized_plant(np.random.default_rng(0))
        label = "core.periodic.random_plants.paper_sized_plant(default_rng(0)): a random plant with G_a's sizes and sampling"
    nmeas, ncon = 16, 4
    out: dict = {
        "plant": label,
        "sizes": {"n": P.n, "h": P.h, "nw": P.ninputs - ncon, "ncon": ncon, "nz": P.noutputs - nmeas, "nmeas": nmeas},
        "solver_options": lmi.SOLVER_OPTIONS,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}, "
        f"numpy {np.__version__}",
    }

    # -- Riccati route ------------------------------------------------------------------------
    t_sf_ric, (cl_sf, ref_sf) = timed(lambda: riccati_state_feedback(P, nmeas, ncon), args.repeats)
    t_norm_lyap, _ = timed(lambda: h2norm(cl_sf), args.repeats)
    t_h2syn, res = timed(lambda: h2syn(P, nmeas, ncon), max(3, args.repeats // 4))
    print(f"Riccati state feedback (gains + closed loop + norm) median {1e3 * t_sf_ric:8.2f} ms, norm {ref_sf:.10g}")
    print(f"Lyapunov h2norm of that closed loop               median {1e3 * t_norm_lyap:8.2f} ms")
    print(f"h2syn (output feedback)                           median {1e3 * t_h2syn:8.2f} ms, norm {res.norm:.10g}")
    out["riccati"] = {
        "state_feedback_median_s": t_sf_ric,
        "state_feedback_norm": ref_sf,
        "lyapunov_norm_median_s": t_norm_lyap,
        "h2syn_median_s": t_h2syn,
        "h2syn_norm": res.norm,
    }

    # -- LMI route ------------------------------------------------------------------------------
    nl = lmi.h2norm_lmi(cl_sf)
    rel_norm = abs(nl.norm - ref_sf) / ref_sf
    print(f"LMI norm of the SF closed loop: {nl.info.total_s:8.2f} s (compile {nl.info.compile_s:.2f}, "
          f"Clarabel {nl.info.solve_s:.2f}, {nl.info.iterations} it), rel. diff {rel_norm:.2e}, peak {peak_gb():.2f} GB")
    out["lmi_norm_state_feedback_closed_loop"] = {
        **info_dict(nl.info), "norm": nl.norm, "relative_difference": rel_norm,
        "speedup_lyapunov_vs_lmi": nl.info.total_s / t_norm_lyap, "peak_rss_gb_after": peak_gb(),
    }

    starts = [("plant coordinates", None)]
    if args.start:
        F0 = lifted_dare_gain(P, nmeas, ncon)
        A, B1, B2, C1, _, _, D12, _, _ = partition(P, nmeas, ncon)
        half = 0.8 * F0
        cl_half = PeriodicSS(A + B2 @ half, B1, C1 + D12 @ half, np.zeros((P.h, C1.shape[1], B1.shape[2])))
        print(f"start gain: scipy lifted DARE, |F0 - F_riccati| / |F| = "
              f"{np.abs(F0 - np.stack(solve_control_riccati(A, B2, C1, D12).F)).max() / np.abs(F0).max():.1e}; "
              f"0.8 F0 has norm {h2norm(cl_half):.6g} ({h2norm(cl_half) / ref_sf - 1:+.1%})")
        starts = [("start: lifted-DARE gain", F0), ("start: 0.8 x lifted-DARE gain", half)]
    out["lmi_state_feedback"] = {}
    first = None
    for name, F_start in starts:
        sf = lmi.h2syn_state_feedback_lmi(P, ncon, nmeas=nmeas, start=F_start)
        rel_sf, rel_bound = abs(sf.norm - ref_sf) / ref_sf, abs(sf.bound - ref_sf) / ref_sf
        print(f"LMI state feedback ({name}): {sf.info.total_s:8.2f} s (compile {sf.info.compile_s:.2f}, "
              f"Clarabel {sf.info.solve_s:.2f}, {sf.info.iterations} it, {sf.info.status}), norm rel. diff {rel_sf:.2e}, "
              f"bound rel. diff {rel_bound:.2e}, peak {peak_gb():.2f} GB")
        out["lmi_state_feedback"][name] = {
            **info_dict(sf.info), "norm": sf.norm, "bound": sf.bound,
            "relative_difference_norm": rel_sf, "relative_difference_bound": rel_bound,
            "speedup_riccati_vs_lmi": sf.info.total_s / t_sf_ric, "peak_rss_gb_after": peak_gb(),
        }
        first = first or sf
    print(f"speed-up of the Riccati route: state feedback {first.info.total_s / t_sf_ric:.0f}x, "
          f"norm {nl.info.total_s / t_norm_lyap:.0f}x")

    if args.full_norm:
        nf = lmi.h2norm_lmi(res.closed_loop)
        rel_full = abs(nf.norm - res.norm) / res.norm
        print(f"LMI norm of the h2syn closed loop (56 states): {nf.info.total_s:8.2f} s (Clarabel {nf.info.solve_s:.2f}, "
              f"{nf.info.iterations} it), rel. diff {rel_full:.2e}, peak {peak_gb():.2f} GB")
        out["lmi_norm_output_feedback_closed_loop"] = {
            **info_dict(nf.info), "norm": nf.norm, "relative_difference": rel_full, "peak_rss_gb_after": peak_gb(),
        }
    if args.output_feedback:
        of = lmi.h2syn_lmi(P, nmeas, ncon)
        rel_of = abs(of.norm - res.norm) / res.norm
        print(f"LMI output feedback: {of.info.total_s:8.2f} s, rel. diff {rel_of:.2e}, peak {peak_gb():.2f} GB")
        out["lmi_output_feedback"] = {**info_dict(of.info), "norm": of.norm, "bound": of.bound,
                                      "relative_difference_norm": rel_of, "peak_rss_gb_after": peak_gb()}

    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
