"""Benchmark: the design family and a 60 s closed-loop flight.

- the design family for paper-ramp (11 grid points, h = 20), cold (no disk cache);
- paper-ramp (60 s) flown on the truth model with the default fixed-step RK4,
  and the same closed loop integrated the straightforward way, scipy's
  solve_ivp (RK45, rtol 1e-9) between control ticks; their ratio, and how far
  the two flown paths differ.

Usage: python3 benchmarks/bench_design_simulate.py [--repeats N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from core.mission import load_mission
from core.rotorcraft.design import DesignConfig, design_family
from core.simulate import SimSettings, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    cfg = DesignConfig(speed=1.0)
    t_design = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        fam = design_family(cfg, cache=False)
        t_design.append(time.perf_counter() - t0)
    mission = load_mission("paper-ramp")
    runs = [simulate(fam, mission) for _ in range(args.repeats)]
    t_sim = [r.simulate_s for r in runs]
    ref = simulate(fam, mission, SimSettings(integrator="solve_ivp"))
    res = {
        "design_family_cold_median_s": statistics.median(t_design),
        "design_family_cold_min_s": min(t_design),
        "maneuver_s": mission.duration,
        "simulate_rk4_median_s": statistics.median(t_sim),
        "simulate_rk4_min_s": min(t_sim),
        "real_time_factor": mission.duration / statistics.median(t_sim),
        "simulate_solve_ivp_s": ref.simulate_s,
        "solve_ivp_over_rk4": ref.simulate_s / statistics.median(t_sim),
        "max_path_difference_m": float(np.abs(ref.x[:, 6:9] - runs[0].x[:, 6:9]).max()),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
    }
    print(f"design family, 11 points, h = 20, cold: median {res['design_family_cold_median_s']:.3f} s "
          f"(min {res['design_family_cold_min_s']:.3f})")
    print(f"paper-ramp {mission.duration:.0f} s on the truth model, RK4 at 50 Hz: median {res['simulate_rk4_median_s']:.3f} s "
          f"({res['real_time_factor']:.0f}x real time)")
    print(f"same loop with scipy solve_ivp between ticks: {res['simulate_solve_ivp_s']:.2f} s "
          f"({res['solve_ivp_over_rk4']:.1f}x slower); paths differ by {res['max_path_difference_m']:.1e} m")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
