"""Benchmark: the cold start to the first flight, this tree against an older commit, interleaved.

A cold start is a fresh interpreter with an empty compile and design cache ($MRTRACK_CACHE a new
folder) that imports core, designs the paper-ramp family and flies paper-ramp once: numba compiles
every kernel of the trim, the linearization and the flight loop on the way. The script exports
``--baseline`` with ``git archive`` and runs ``--rounds`` rounds, each one cold start per tree, the
order alternating, so that a changing machine load falls on both alike. It prints, per tree, the
median and the minimum wall time and their difference (the live-redesign work's bound: the cold start may not grow by
more than 5 s), and the load average at the start and the end; ``--json`` writes the samples.

Usage: python3 benchmarks/bench_cold_start_ab.py [--baseline COMMIT] [--rounds N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_design_family_ab import export  # noqa: E402  (the same git-archive export of a commit)

from core.threads import BLAS_THREAD_VARIABLES  # noqa: E402

#: the commit before the batched synthesis and the design ahead (docs/benchmarks.md, Live redesign)
BASELINE = "dc4841e"

# imports that hold in both layouts (before and after commit f648373 moved the flight modules into core/flight/)
CHILD = textwrap.dedent("""
    import time
    t0 = time.perf_counter()
    try:
        from core.flight.mission import load_mission
        from core.flight.simulate import SimSettings, simulate
    except ImportError:
        from core.mission import load_mission
        from core.simulate import SimSettings, simulate
    from core.rotorcraft.design import design_for
    ramp = load_mission("paper-ramp")
    simulate(design_for(ramp, "multi"), ramp, SimSettings())
    print(time.perf_counter() - t0)
""")


def cold_start(tree: Path) -> float:
    cache = tempfile.mkdtemp(prefix="mrtrack-cold-cache-")
    env = os.environ | {var: "1" for var in BLAS_THREAD_VARIABLES} | {"MRTRACK_CACHE": cache, "MRTRACK_CACHE_SEED": "",
                                                                       "PYTHONPATH": str(tree)}
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD], cwd=tree, env=env, capture_output=True, text=True, check=True,
                         timeout=900)
    wall = time.perf_counter() - t0
    float(out.stdout.strip().splitlines()[-1])  # the child finished its flight
    return wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    trees = {"before": export(args.baseline), "now": ROOT}
    samples: dict[str, list[float]] = {k: [] for k in trees}
    load_start = os.getloadavg()
    print(f"cold start to the first paper-ramp flight (empty compile and design cache); before = {args.baseline}, "
          f"now = this tree; {args.rounds} rounds; load average at start " + ", ".join(f"{v:.2f}" for v in load_start))
    for r in range(args.rounds):
        for k in (("before", "now") if r % 2 == 0 else ("now", "before")):
            samples[k].append(cold_start(trees[k]))
            print(f"  round {r + 1} {k:6s} {samples[k][-1]:6.2f} s", flush=True)
    load_end = os.getloadavg()
    stats = {k: {"median_s": statistics.median(v), "min_s": min(v), "n": len(v)} for k, v in samples.items()}
    for k, st in stats.items():
        print(f"{k:6s}: median {st['median_s']:.2f} s (min {st['min_s']:.2f} s)")
    grow = stats["now"]["median_s"] - stats["before"]["median_s"]
    print(f"now - before: {grow:+.2f} s on the medians (limit +5 s); load average at end "
          + ", ".join(f"{v:.2f}" for v in load_end))
    if args.json:
        Path(args.json).write_text(json.dumps({"baseline": args.baseline, "rounds": args.rounds, "samples": samples,
                                               "stats": stats, "growth_median_s": grow, "load_start": load_start,
                                               "load_end": load_end}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
