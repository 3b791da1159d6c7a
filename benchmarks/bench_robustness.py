"""Benchmark: the dashboard's Robustness Monte Carlo of 32 seeds with model error and gusts against today's with
the sensor noise alone (app.session.robustness.robustness_study, in this process, the start design loaded from
the design cache first). Target: within 20 % of the noise-only run.

Interleaved: each round runs the noise-only study, then the one with factors (mass, inertia and drag +-10 %,
gusts up to 1 m/s), for both vehicles' start views; medians over the rounds. Writes
benchmarks/results/robustness.json with --json.

    python3 benchmarks/bench_robustness.py [--rounds 5] [--json benchmarks/results/robustness.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.threads import limit_blas_threads  # noqa: E402

limit_blas_threads()  # one BLAS thread, as the dashboard's processes (core.threads): set before numpy loads

from app.model.state import Settings  # noqa: E402
from app.session.robustness import robustness_study  # noqa: E402
from core.studies.robustness_factors import FactorRanges  # noqa: E402

SEEDS = 32
RANGES = FactorRanges(mass_pct=10, inertia_pct=10, drag_pct=10, turbulence_mps=1.0)
TARGET_RATIO = 1.2


def _timed(settings, ranges) -> float:
    t = time.perf_counter()
    robustness_study(lambda f, s: None, settings, SEEDS, ranges)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    out = {"what": f"robustness_study, {SEEDS} seeds: noise alone against noise with {RANGES}",
           "target_ratio": TARGET_RATIO, "rounds": args.rounds, "cpus": os.cpu_count(),
           "loadavg_before": list(os.getloadavg())}
    for name in ("xcell60", "hummingbird"):
        s = Settings.initial(vehicle=name)
        _timed(s, None), _timed(s, RANGES)  # the design and the compiled loop before the clock
        noise, factors = [], []
        for _ in range(args.rounds):
            noise.append(_timed(s, None))
            factors.append(_timed(s, RANGES))
        a, b = statistics.median(noise), statistics.median(factors)
        out[name] = {"noise_s": noise, "factors_s": factors, "noise_median_s": a, "factors_median_s": b,
                     "ratio": b / a}
        print(f"{name}: {SEEDS} seeds, noise alone {a:.2f} s, with model error and gusts {b:.2f} s: ratio {b / a:.2f} "
              f"(target {TARGET_RATIO:g})")
    out["loadavg_after"] = list(os.getloadavg())
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
