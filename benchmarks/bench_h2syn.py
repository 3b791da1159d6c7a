"""Benchmark: periodic H2 synthesis on a plant the size of the paper's G_a.

28 states, 20 disturbances, 4 controls, 32 performance outputs, 16
measurements, h = 20, with the paper's sampling pattern (3 position rows of
the 12 measured outputs and 3 position errors of the 4 regulated errors
sampled only at k = 0; core.periodic.random_plants.paper_sized_plant).

Times, in one run:
- ``h2syn``: the whole synthesis (both Riccati equations, gains, the closed
  loop and its norm);
- the same with the code of an earlier commit (``--baseline``, default
  a458c05, before the Riccati solver's residuals, refinement and fallback): its
  core/periodic/riccati.py and core/periodic/h2.py are loaded from git into
  temporary modules and timed interleaved with the current code, so that the
  ratio holds even when the shared machine is loaded;
- the naive route a Python user would take for the Riccati part alone: for
  each of the h phases, scipy's DARE of the lifted problem for X_k and for
  Y_k (2h DAREs), which we check gives the same X_k and Y_k;
- the fallback path (core.periodic.riccati: the lifted-DARE start when the doubling
  cannot apply) on the same plant with a square D12 (4 performance outputs
  for 4 controls, so C~ = 0; core.periodic.random_plants.square_d12_plant, the
  generator the tests use too), which the baseline refuses; timed
  interleaved with h2syn on the first plant, for the ratio of the two;
- a batch: 11 paper-sized plants (seeds 0-10, the size of a design family's grid) solved
  together by ``h2syns``, against the baseline's ``h2syn`` of each one by one, interleaved,
  per plant; each batched result is checked against ``h2syn`` of the plant alone.

The machine load (``os.getloadavg``) is recorded before and after.

Usage: python3 benchmarks/bench_h2syn.py [--repeats N] [--json PATH] [--baseline REV]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this checkout's core, not an installed one
from core.threads import limit_blas_threads  # noqa: E402

limit_blas_threads()  # one BLAS thread, as the entry points (core.threads): set before numpy loads

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from core.periodic.h2 import h2syn, h2syns, partition  # noqa: E402
from core.periodic.random_plants import paper_sized_plant, square_d12_plant  # noqa: E402
from core.periodic.riccati import lifted_control_dare  # noqa: E402
from core.periodic.systems import PeriodicSS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: plants of the batch timing (the grid points of the paper-ramp design family)
BATCH = 11


#: the imports of an older commit's core/riccati.py and core/h2.py (before commit f648373's layout), as they read in this tree
_MOVED = {"from core.periodic import": "from core.periodic.systems import",
          "from core.plant import": "from core.periodic.plant import"}


def _baseline_source(rev: str, *paths: str) -> tuple[str, str]:
    """(path, text) of the first of ``paths`` that exists at ``rev`` (the files moved in commit f648373)."""
    for path in paths:
        out = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=ROOT, capture_output=True, text=True)
        if out.returncode == 0:
            return path, out.stdout
    raise SystemExit(f"bench_h2syn: none of {paths} exists at {rev}")


def load_baseline(rev: str):
    """h2syn's module of commit ``rev``, importing that commit's Riccati module (both as temporary modules)."""
    mods = {}
    for name, paths in (("_baseline_riccati", ("core/periodic/riccati.py", "core/riccati.py")),
                        ("_baseline_h2", ("core/periodic/h2.py", "core/h2.py"))):
        path, src = _baseline_source(rev, *paths)
        for mod in ("core.periodic.riccati", "core.riccati"):
            src = src.replace(f"from {mod} import", "from _baseline_riccati import")
        if not path.startswith("core/periodic/"):  # written before the move
            for a, b in _MOVED.items():
                src = src.replace(a, b)
        spec = importlib.util.spec_from_loader(name, loader=None)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        exec(compile(src, f"{rev}:{path}", "exec"), mod.__dict__)
        mods[name] = mod
    return mods["_baseline_h2"]


def naive_riccati(P: PeriodicSS, nmeas: int, ncon: int):
    """X_k and Y_k from one lifted DARE per phase and equation (2h DAREs)."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    X, Y = [], []
    for k in range(P.h):
        X.append(lifted_control_dare(A, B2, C1, D12, phase=k))
        Abar, Bbar, Cbar, Dbar = PeriodicSS(P.A, P.B[:, :, :nw], P.C[:, nz:], P.D[:, nz:, :nw]).lift(k)
        keep = np.any(np.hstack([Cbar, Dbar]) != 0, axis=1)
        Cbar, Dbar = Cbar[keep], Dbar[keep]
        Y.append(sla.solve_discrete_are(Abar.T, Cbar.T, Bbar @ Bbar.T, Dbar @ Dbar.T, s=Bbar @ Dbar.T))
    return np.stack(X), np.stack(Y)


def timed(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def interleaved(fns: list, repeats: int) -> tuple[list[list[float]], list[list[float]]]:
    """Wall and CPU (process) times of each function, ``repeats`` each, in turn and in alternating order
    (A B, B A, ...), so that a change of the machine's load hits all of them alike."""
    wall = [[] for _ in fns]
    cpu = [[] for _ in fns]
    for r in range(repeats):
        order = range(len(fns)) if r % 2 == 0 else reversed(range(len(fns)))
        for i in order:
            t0, c0 = time.perf_counter(), time.process_time()
            fns[i]()
            wall[i].append(time.perf_counter() - t0)
            cpu[i].append(time.process_time() - c0)
    return wall, cpu


def _doubling_step_flops(n: int) -> int:
    """One doubling step (core.periodic.riccati_doubling._compose of a map with itself): I + G H, its LU solve with 2n
    right-hand sides, and the four products of the new A, G and H."""
    return 2 * n**3 + (2 * n**3 // 3 + 4 * n**3) + 2 * n**3 + 4 * n**3 + 4 * n**3


def _equation_flops(n: int, m: list[int], p: list[int]) -> int:
    """Floating-point operations of one Riccati equation on the fast path without its doubling steps (counted
    apart, :func:`_doubling_step_flops`) and without a Newton step, counted from the products and
    factorizations core.periodic.riccati performs: per-tick inputs m[k] and cost rows p[k]. A product
    (a x b)(b x c) counts 2abc; a Cholesky of order m, m^3 / 3; its triangular
    inverse m^3 / 3; an LU solve of order n with r right-hand sides, 2n^3 / 3 + 2 n^2 r."""
    h = len(m)
    total = 0
    for k in range(h):
        mk, pk = m[k], p[k]
        # condensation: QR of D, B R^-1, Q'C, the projected C, At, H = Cp'Cp
        total += 2 * pk * mk * mk + mk * mk * n + 4 * mk * pk * n + 2 * n * n * mk + 2 * n * n * pk
        if k < h - 1:  # the period map: one Woodbury composition per tick
            total += 6 * n**3 + 10 * n * n * mk + 6 * n * mk * mk + 2 * mk**3 // 3
        # the backward pass (Joseph form) and the plain-form evaluation with its residual
        total += 4 * n**3 + 6 * n * n * mk + 2 * n * n * pk + 6 * n * mk * mk + 2 * pk * mk * n + 2 * mk**3 // 3
        total += 4 * n**3 + 8 * n * n * mk + 2 * pk * n * n + 2 * pk * mk * mk + 2 * pk * n * mk + 2 * mk * mk * n
        total += 2 * n**3  # the closed loop's one-period product (its spectral radius)
    return total + 10 * n**3  # + the eigenvalues of the period product (about 10 n^3)


def synthesis_flops(P, nmeas: int, ncon: int, res) -> dict:
    """The FLOP count of one h2syn on P (both equations, :func:`_equation_flops`; the doubling steps counted
    while running it) and of the gains and the norm."""
    import core.periodic.riccati_doubling as ric  # where the doubling calls _compose

    calls = [0]
    compose = ric._compose

    def counting(*a):
        calls[0] += 1
        return compose(*a)

    ric._compose = counting
    try:
        h2syn(P, nmeas, ncon)
    finally:
        ric._compose = compose
    n, h = P.n, P.h
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    ys = [int(v) for v in res.sampled.sum(axis=1)]
    steps = calls[0]  # both equations' doubling steps together
    control = _equation_flops(n, [ncon] * h, [nz] * h)
    filt = _equation_flops(n, ys, [nw] * h)
    doubling = steps * _doubling_step_flops(n)
    gains = h * (2 * ncon * n * n + 2 * n * nmeas * n + 2 * n * ncon * nmeas + 2 * ncon * nmeas * n + 2 * n * n * nw
                 + 2 * ncon * n * nw + 2 * ncon * n * n)
    return {"control_equation": control, "filter_equation": filt, "doubling_steps": steps, "doubling": doubling,
            "gains_and_norm": gains, "total": control + filt + doubling + gains}


def dgemm_rate(n: int, repeats: int = 2000) -> float:
    """This machine's speed [FLOP/s] for one numpy product of two n x n matrices (the best of five batches)."""
    a, b = np.random.default_rng(1).standard_normal((2, n, n))
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats):
            a @ b
        best = min(best, (time.perf_counter() - t0) / repeats)
    return 2 * n**3 / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--json", default=None)
    ap.add_argument("--baseline", default="a458c05", help="git revision whose h2syn is timed alongside")
    args = ap.parse_args()
    load_before = os.getloadavg()
    base = load_baseline(args.baseline)

    P = paper_sized_plant(np.random.default_rng(0))
    nmeas, ncon = 16, 4
    res = h2syn(P, nmeas, ncon)  # warm-up, and the reference solution
    Xn, Yn = naive_riccati(P, nmeas, ncon)
    agree = max(
        np.abs(res.control.X - Xn).max() / np.abs(Xn).max(),
        np.abs(res.filter.Y - Yn).max() / np.abs(Yn).max(),
    )

    base_res = base.h2syn(P, nmeas, ncon)
    assert abs(base_res.norm - res.norm) <= 1e-9 * res.norm, (base_res.norm, res.norm)
    rel = lambda a, b: float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(np.asarray(b)).max(), 1e-300))  # noqa: E731
    same = {"X": rel(res.control.X, base_res.control.X), "Y": rel(res.filter.Y, base_res.filter.Y),
            "A_K": rel(res.controller.A, base_res.controller.A), "B_K": rel(res.controller.B, base_res.controller.B),
            "C_K": rel(res.controller.C, base_res.controller.C), "D_K": rel(res.controller.D, base_res.controller.D),
            "norm": abs(res.norm - base_res.norm) / base_res.norm}

    (t_ours, t_base), (c_ours, c_base) = interleaved(
        [lambda: h2syn(P, nmeas, ncon), lambda: base.h2syn(P, nmeas, ncon)], args.repeats)
    t_naive = timed(lambda: naive_riccati(P, nmeas, ncon), max(3, args.repeats // 10))
    med_ours, med_base, med_naive = statistics.median(t_ours), statistics.median(t_base), statistics.median(t_naive)
    cpu_ours, cpu_base = statistics.median(c_ours), statistics.median(c_base)

    # the fallback path: square D12
    Q = square_d12_plant(np.random.default_rng(0))
    qres = h2syn(Q, nmeas, ncon)
    try:
        base.h2syn(Q, nmeas, ncon)
        base_q = "solved"
    except Exception as exc:  # the baseline's SynthesisError
        base_q = f"refused: {exc}"
    Xq, Yq = naive_riccati(Q, nmeas, ncon)
    agree_q = max(np.abs(qres.control.X - Xq).max() / np.abs(Xq).max(), np.abs(qres.filter.Y - Yq).max() / np.abs(Yq).max())
    # interleaved with the fast path on the paper-sized plant, so that their ratio survives a changing load
    (t_fb, t_fast), _ = interleaved([lambda: h2syn(Q, nmeas, ncon), lambda: h2syn(P, nmeas, ncon)],
                                    max(5, args.repeats // 3))
    med_fb = statistics.median(t_fb)
    # a batch: 11 paper-sized plants (a design family's grid) solved together, against the baseline one by one
    family = [paper_sized_plant(np.random.default_rng(seed)) for seed in range(BATCH)]
    together = h2syns(family, nmeas, ncon)
    batch_agree = max(rel(getattr(r.controller, m), getattr(h2syn(Pi, nmeas, ncon).controller, m))
                      for Pi, r in zip(family, together) for m in "ABCD")
    (t_batch, t_batch_base), _ = interleaved(
        [lambda: h2syns(family, nmeas, ncon), lambda: [base.h2syn(Pi, nmeas, ncon) for Pi in family]],
        max(5, args.repeats // 4))
    flops = synthesis_flops(P, nmeas, ncon, res)
    rate = {str(n): dgemm_rate(n) for n in (P.n, 2 * P.n)}
    load_after = os.getloadavg()
    result = {
        "plant": {"n": P.n, "h": P.h, "nw": P.ninputs - ncon, "ncon": ncon, "nz": P.noutputs - nmeas, "nmeas": nmeas},
        "h2syn_median_ms": 1e3 * med_ours,
        "h2syn_min_ms": 1e3 * min(t_ours),
        "baseline": args.baseline,
        "baseline_h2syn_median_ms": 1e3 * med_base,
        "baseline_h2syn_min_ms": 1e3 * min(t_base),
        "ratio_new_over_baseline_median": med_ours / med_base,
        "ratio_new_over_baseline_min": min(t_ours) / min(t_base),
        "h2syn_cpu_median_ms": 1e3 * cpu_ours,
        "baseline_h2syn_cpu_median_ms": 1e3 * cpu_base,
        "ratio_new_over_baseline_cpu_median": cpu_ours / cpu_base,
        "naive_per_phase_dare_median_ms": 1e3 * med_naive,
        "speedup": med_naive / med_ours,
        "max_relative_difference_X_Y": agree,
        "max_relative_difference_vs_baseline": same,
        "residuals": res.residuals.as_dict() | {"control": None, "filter": None},
        "closed_loop_norm": res.norm,
        "fallback": {
            "plant": "same sizes and sampling, nz = 4 (square D12)",
            "methods": list(qres.residuals.methods),
            "h2syn_median_ms": 1e3 * med_fb,
            "h2syn_min_ms": 1e3 * min(t_fb),
            "fast_path_interleaved_median_ms": 1e3 * statistics.median(t_fast),
            "ratio_fallback_over_fast_median": med_fb / statistics.median(t_fast),
            "ratio_fallback_over_fast_min": min(t_fb) / min(t_fast),
            "residual_max": max(qres.residuals.control_max, qres.residuals.filter_max),
            "max_relative_difference_X_Y_vs_lifted_DAREs": agree_q,
            "baseline": base_q,
        },
        "batch": {
            "plants": BATCH,
            "h2syns_per_plant_median_ms": 1e3 * statistics.median(t_batch) / BATCH,
            "baseline_one_by_one_per_plant_median_ms": 1e3 * statistics.median(t_batch_base) / BATCH,
            "ratio_median": statistics.median(t_batch) / statistics.median(t_batch_base),
            "max_relative_difference_vs_alone": batch_agree,
        },
        "flops": flops,
        "gflops_reached_median": flops["total"] / med_ours / 1e9,
        "dgemm_gflops": {k: v / 1e9 for k, v in rate.items()},
        "share_of_dgemm_rate": flops["total"] / med_ours / rate[str(P.n)],
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
    }
    print(f"load average before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
          f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f} ({os.cpu_count()} cores)")
    print(f"plant: n={P.n}, h={P.h}, nw={result['plant']['nw']}, u={ncon}, z={result['plant']['nz']}, y={nmeas}")
    print(f"h2syn (whole synthesis)          median {result['h2syn_median_ms']:7.2f} ms  (min {result['h2syn_min_ms']:.2f})")
    print(f"h2syn of {args.baseline} (interleaved)  median {result['baseline_h2syn_median_ms']:7.2f} ms  (min "
          f"{result['baseline_h2syn_min_ms']:.2f}); ratio new/old {result['ratio_new_over_baseline_median']:.3f} "
          f"(medians), {result['ratio_new_over_baseline_min']:.3f} (minima)")
    print(f"against {args.baseline}: largest relative difference " + ", ".join(f"{k} {v:.1e}" for k, v in same.items()))
    print(f"CPU time (process): new median {1e3 * cpu_ours:.2f} ms, {args.baseline} {1e3 * cpu_base:.2f} ms, "
          f"ratio {cpu_ours / cpu_base:.3f}")
    b = result["batch"]
    print(f"h2syns of {BATCH} paper-sized plants together: {b['h2syns_per_plant_median_ms']:.2f} ms a plant (median), "
          f"{args.baseline}'s h2syn one by one (interleaved) {b['baseline_one_by_one_per_plant_median_ms']:.2f} ms; ratio "
          f"{b['ratio_median']:.3f}; each agrees with h2syn alone to {b['max_relative_difference_vs_alone']:.1e}")
    print(f"FLOPs of one synthesis: {flops['total'] / 1e6:.1f} M (control {flops['control_equation'] / 1e6:.1f} M, filter "
          f"{flops['filter_equation'] / 1e6:.1f} M, {flops['doubling_steps']} doubling steps {flops['doubling'] / 1e6:.1f} M, "
          f"gains and norm {flops['gains_and_norm'] / 1e6:.1f} M): {result['gflops_reached_median']:.2f} GFLOP/s at the "
          f"median, {100 * result['share_of_dgemm_rate']:.0f} % of one {P.n} x {P.n} numpy product's "
          f"{result['dgemm_gflops'][str(P.n)]:.1f} GFLOP/s ({2 * P.n} x {2 * P.n}: "
          f"{result['dgemm_gflops'][str(2 * P.n)]:.1f})")
    print(f"naive: lifted DARE at each phase median {result['naive_per_phase_dare_median_ms']:7.2f} ms  (Riccati part only)")
    print(f"speed-up {result['speedup']:.1f}x; X_k, Y_k agree to {agree:.1e} relative; residuals "
          f"{res.residuals.control_max:.1e} / {res.residuals.filter_max:.1e} ({', '.join(res.residuals.methods)})")
    fb = result["fallback"]
    print(f"fallback (square D12, {fb['methods'][0]} / {fb['methods'][1]}): median {fb['h2syn_median_ms']:7.2f} ms "
          f"(min {fb['h2syn_min_ms']:.2f}); X_k, Y_k agree with the lifted DAREs to {agree_q:.1e}; residual "
          f"{fb['residual_max']:.1e}; {args.baseline}: {base_q[:90]}")
    print(f"fallback / fast path, interleaved: {fb['ratio_fallback_over_fast_median']:.2f} (medians; fast path "
          f"{fb['fast_path_interleaved_median_ms']:.2f} ms), {fb['ratio_fallback_over_fast_min']:.2f} (minima)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)


if __name__ == "__main__":
    main()
