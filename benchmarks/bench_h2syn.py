"""Benchmark: periodic H2 synthesis on a plant the size of the paper's G_a.

28 states, 20 disturbances, 4 controls, 32 performance outputs, 16
measurements, h = 20, with the paper's sampling pattern (3 position rows of
the 12 measured outputs and 3 position errors of the 4 regulated errors
sampled only at k = 0; core.random_plants.paper_sized_plant).

Times, in one run:
- ``h2syn``: the whole synthesis (both Riccati equations, gains, the closed
  loop and its norm);
- the naive route a Python user would take for the Riccati part alone: for
  each of the h phases, scipy's DARE of the lifted problem for X_k and for
  Y_k (2h DAREs), which we check gives the same X_k and Y_k.

Usage: python3 benchmarks/bench_h2syn.py [--repeats N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np
import scipy.linalg as sla

from core.h2 import h2syn, partition
from core.periodic import PeriodicSS
from core.random_plants import paper_sized_plant
from core.riccati import lifted_control_dare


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    P = paper_sized_plant(np.random.default_rng(0))
    nmeas, ncon = 16, 4
    res = h2syn(P, nmeas, ncon)  # warm-up, and the reference solution
    Xn, Yn = naive_riccati(P, nmeas, ncon)
    agree = max(
        np.abs(res.control.X - Xn).max() / np.abs(Xn).max(),
        np.abs(res.filter.Y - Yn).max() / np.abs(Yn).max(),
    )

    t_ours = timed(lambda: h2syn(P, nmeas, ncon), args.repeats)
    t_naive = timed(lambda: naive_riccati(P, nmeas, ncon), max(5, args.repeats // 3))
    med_ours, med_naive = statistics.median(t_ours), statistics.median(t_naive)
    result = {
        "plant": {"n": P.n, "h": P.h, "nw": P.ninputs - ncon, "ncon": ncon, "nz": P.noutputs - nmeas, "nmeas": nmeas},
        "h2syn_median_ms": 1e3 * med_ours,
        "h2syn_min_ms": 1e3 * min(t_ours),
        "naive_per_phase_dare_median_ms": 1e3 * med_naive,
        "speedup": med_naive / med_ours,
        "max_relative_difference_X_Y": agree,
        "closed_loop_norm": res.norm,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
    }
    print(f"plant: n={P.n}, h={P.h}, nw={result['plant']['nw']}, u={ncon}, z={result['plant']['nz']}, y={nmeas}")
    print(f"h2syn (whole synthesis)          median {result['h2syn_median_ms']:7.2f} ms  (min {result['h2syn_min_ms']:.2f})")
    print(f"naive: lifted DARE at each phase median {result['naive_per_phase_dare_median_ms']:7.2f} ms  (Riccati part only)")
    print(f"speed-up {result['speedup']:.1f}x; X_k, Y_k agree to {agree:.1e} relative")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)


if __name__ == "__main__":
    main()
