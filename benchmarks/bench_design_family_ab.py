"""Benchmark: the cold paper-ramp design family, this tree against an older commit, interleaved.

The machine is shared, so one number per tree measured minutes apart says little. This script
exports ``--baseline`` (a git commit, default ed146db, the last one before the h2syn speed-up)
with ``git archive``, then runs ``--rounds`` rounds; each round starts one fresh interpreter per
tree (the order alternates between rounds), designs the family twice untimed (imports, numba
cache load) and then ``--per`` times with the design cache off (``design_family(cache=False)``:
trim, linearization and the 11 syntheses). It prints per tree the median and minimum of the wall
time and of the process CPU time (less sensitive to other work on the cores), their ratios, and
the load average at the start and the end; ``--json`` writes the samples too.

Usage: python3 benchmarks/bench_design_family_ab.py [--baseline COMMIT] [--rounds N] [--per N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.threads import BLAS_THREAD_VARIABLES  # noqa: E402

#: the last commit before the h2syn speed-up (Woodbury period map, Cholesky solves, batched checks)
BASELINE = "ed146db"

CHILD = textwrap.dedent("""
    import json, os, sys, tempfile, time
    os.environ["MRTRACK_CACHE"] = sys.argv[2]
    sys.path.insert(0, ".")
    from core.rotorcraft.design import DesignConfig, design_family
    cfg = DesignConfig(speed=1.0)
    for _ in range(2):
        design_family(cfg, cache=False)
    wall, cpu = [], []
    for _ in range(int(sys.argv[1])):
        t, c = time.perf_counter(), time.process_time()
        design_family(cfg, cache=False)
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    print(json.dumps({"wall": wall, "cpu": cpu}))
""")


def export(commit: str) -> Path:
    tmp = Path(tempfile.mkdtemp(prefix="mrtrack-ab-"))
    tar = subprocess.run(["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True, timeout=120)
    (tmp / "src.tar").write_bytes(tar.stdout)
    with tarfile.open(tmp / "src.tar") as tf:
        tf.extractall(tmp / "src", filter="data")
    return tmp / "src"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--per", type=int, default=8)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    trees = {"before": export(args.baseline), "now": ROOT}
    caches = {k: tempfile.mkdtemp(prefix=f"mrtrack-ab-{k}-") for k in trees}  # numba cache per tree, kept across rounds
    samples = {k: {"wall": [], "cpu": []} for k in trees}
    # one BLAS thread, as the entry points set (core.threads): a threaded BLAS on these small matrices measures
    # the hand-off between its threads, not the synthesis
    env = os.environ | {var: "1" for var in BLAS_THREAD_VARIABLES}
    load_start = os.getloadavg()
    print(f"design family, paper-ramp (11 grid points, h = 20), cold design cache; before = {args.baseline}, "
          f"now = this tree; {args.rounds} rounds x {args.per}; load average at start "
          + ", ".join(f"{v:.2f}" for v in load_start))
    for r in range(args.rounds):
        for k in (("before", "now") if r % 2 == 0 else ("now", "before")):
            out = subprocess.run([sys.executable, "-c", CHILD, str(args.per), caches[k]], cwd=trees[k], env=env,
                                 capture_output=True, text=True, check=True, timeout=900)
            got = json.loads(out.stdout.strip().splitlines()[-1])
            for q in ("wall", "cpu"):
                samples[k][q] += got[q]
    load_end = os.getloadavg()
    res = {"baseline": args.baseline, "rounds": args.rounds, "per": args.per, "load_start": load_start,
           "load_end": load_end, "samples": samples}
    for k in trees:
        w, c = samples[k]["wall"], samples[k]["cpu"]
        res[k] = {"wall_median_s": statistics.median(w), "wall_min_s": min(w),
                  "cpu_median_s": statistics.median(c), "cpu_min_s": min(c), "n": len(w)}
        print(f"{k:6s}: wall median {res[k]['wall_median_s']:.4f} s (min {res[k]['wall_min_s']:.4f}), "
              f"CPU median {res[k]['cpu_median_s']:.4f} s (min {res[k]['cpu_min_s']:.4f}), {len(w)} families")
    b, n = res["before"], res["now"]
    res["ratio"] = {q: b[q] / n[q] for q in ("wall_median_s", "wall_min_s", "cpu_median_s", "cpu_min_s")}
    print("before / now: wall median {wall_median_s:.2f}x, wall min {wall_min_s:.2f}x, CPU median {cpu_median_s:.2f}x, "
          "CPU min {cpu_min_s:.2f}x".format(**res["ratio"]))
    print("load average at end " + ", ".join(f"{v:.2f}" for v in load_end))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
