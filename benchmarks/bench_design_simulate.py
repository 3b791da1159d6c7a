"""Benchmark: flights on the compiled truth model and loop, batches, the design family, the dashboard.

One command prints every number of the table in docs/benchmarks.md:

- cold start: a fresh process with an empty compile cache (numba compiles the model, the trim,
  the linearization and the loop), then a fresh process with that cache (loads it);
- a 60 s paper-ramp flight, warm (median over --repeats), and its real-time factor;
- the same closed loop integrated by scipy's solve_ivp (RK45, rtol 1e-9) between ticks: ratio and
  path difference;
- the implementation before this change (pure-Python model and loop, git commit --baseline, run from
  a `git archive` of it in a subprocess of this run): its flight time, the ratio, and the largest
  difference of the flown paths on paper-ramp and paper-helix with and without noise (same seeds);
- a batch of --batch noisy paper-ramp flights (simulate_many) on --workers threads and on one;
- the design family for paper-ramp (11 grid points, h = 20), cold (no disk cache), new and baseline,
  with the share of h2syn in it;
- the dashboard's mission-only and redesign latency (benchmarks/bench_dashboard.py, headless chromium).

The load average is printed at the start and the end: the machine is shared.

Usage: python3 benchmarks/bench_design_simulate.py [--repeats N] [--batch N] [--workers N]
       [--baseline COMMIT] [--no-dashboard] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ["MRTRACK_CACHE"] = tempfile.mkdtemp(prefix="mrtrack-bench-cache-")  # nothing designed or compiled yet

import numpy as np  # noqa: E402

#: the last commit of the pure-Python model and loop (before the compiled flights)
BASELINE = "a458c05"
CASES = (("paper-ramp", False, 0), ("paper-ramp", True, 3), ("paper-helix", False, 0), ("paper-helix", True, 1))

# Run in a fresh interpreter with the code tree as cwd: times the first flight (cold or cached compile).
FIRST_FLIGHT = textwrap.dedent("""
    import json, sys, time
    t0 = time.perf_counter()
    sys.path.insert(0, ".")
    from core.flight.mission import load_mission
    from core.rotorcraft.design import DesignConfig, design_family
    from core.flight.simulate import simulate
    t1 = time.perf_counter()
    fam = design_family(DesignConfig(speed=1.0), cache=False)
    t2 = time.perf_counter()
    run = simulate(fam, load_mission("paper-ramp"))
    t3 = time.perf_counter()
    assert run.status == "ok"
    print(json.dumps({"import_s": t1 - t0, "design_s": t2 - t1, "first_flight_s": t3 - t2, "total_s": t3 - t0}))
""")

# Run in the baseline tree: its flight and design-family times, and the flown paths of CASES.
BASELINE_RUN = textwrap.dedent("""
    import json, statistics, sys, time
    import numpy as np
    sys.path.insert(0, ".")
    from core.flight.mission import load_mission
    from core.rotorcraft.design import design_for
    from core.rotorcraft.design import DesignConfig, design_family
    from core.flight.simulate import SimSettings, simulate
    repeats, out = int(sys.argv[1]), sys.argv[2]
    cases = json.loads(sys.argv[3])
    cfg = DesignConfig(speed=1.0)
    td = []
    for _ in range(repeats):
        t = time.perf_counter(); design_family(cfg, cache=False); td.append(time.perf_counter() - t)
    ramp = load_mission("paper-ramp")
    fam = design_for(ramp, "multi")
    tf = [simulate(fam, ramp).simulate_s for _ in range(repeats)]
    paths = {}
    for name, noise, seed in cases:
        m = load_mission(name)
        paths[f"{name}-{int(noise)}-{seed}"] = simulate(design_for(m, "multi"), m, SimSettings(noise=noise, seed=seed)).x
    np.savez(out, **paths)
    print(json.dumps({"design_family_median_s": statistics.median(td), "flight_median_s": statistics.median(tf)}))
""")


def load() -> str:
    return "load average " + ", ".join(f"{v:.2f}" for v in os.getloadavg())


def first_flight(code_dir: Path, cache: str) -> dict:
    """FIRST_FLIGHT in a fresh interpreter, with the CPU time it used (less sensitive to the load than wall time)."""
    import resource

    env = dict(os.environ, MRTRACK_CACHE=cache)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([sys.executable, "-c", FIRST_FLIGHT], cwd=code_dir, env=env, capture_output=True, text=True,
                         timeout=600, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return res


def baseline(commit: str, repeats: int) -> tuple[dict, dict] | None:
    """Times and paths of the implementation at ``commit`` (None when git cannot produce it)."""
    tmp = Path(tempfile.mkdtemp(prefix="mrtrack-baseline-"))
    try:
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True, timeout=120)
    except (OSError, subprocess.SubprocessError) as exc:
        print(f"baseline {commit}: not available ({exc}); ratios against solve_ivp only")
        return None
    (tmp / "src.tar").write_bytes(tar.stdout)
    with tarfile.open(tmp / "src.tar") as tf:
        tf.extractall(tmp / "src", filter="data")
    env = dict(os.environ, MRTRACK_CACHE=str(tmp / "cache"))
    out = subprocess.run([sys.executable, "-c", BASELINE_RUN, str(repeats), str(tmp / "paths.npz"), json.dumps(CASES)],
                         cwd=tmp / "src", env=env, capture_output=True, text=True, timeout=900, check=True)
    with np.load(tmp / "paths.npz") as data:
        paths = {k: data[k] for k in data.files}
    return json.loads(out.stdout.strip().splitlines()[-1]), paths


def dashboard(repeats: int) -> dict | None:
    js = Path(tempfile.mkdtemp(prefix="mrtrack-bench-dash-")) / "dashboard.json"
    try:
        subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_dashboard.py"), "--repeats", str(repeats),
                        "--json", str(js), "--screenshot", ""], check=True, timeout=900, cwd=ROOT)
    except (OSError, subprocess.SubprocessError) as exc:
        print(f"dashboard benchmark did not run: {exc}")
        return None
    return json.loads(js.read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline", default=BASELINE, help="git commit of the implementation to compare with")
    ap.add_argument("--no-dashboard", action="store_true")
    ap.add_argument("--dashboard-repeats", type=int, default=10)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    res: dict = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
                            f"numpy {np.__version__}", "load_start": os.getloadavg()}
    print(f"{res['machine']}; {load()}")

    # --- cold start and cached start, each in a fresh process
    cache = tempfile.mkdtemp(prefix="mrtrack-bench-cold-")
    cold = first_flight(ROOT, cache)
    cached = first_flight(ROOT, cache)
    res["cold"], res["cached"] = cold, cached
    print(f"cold start (empty compile cache): import {cold['import_s']:.2f} s, design family {cold['design_s']:.2f} s "
          f"(compiles trim and linearization), first flight {cold['first_flight_s']:.2f} s (compiles the loop); "
          f"process start to first flight done {cold['total_s']:.2f} s wall, {cold['cpu_s']:.2f} s CPU")
    print(f"cached start (fresh process, compiled code on disk): import {cached['import_s']:.2f} s, design family "
          f"{cached['design_s']:.2f} s, first flight {cached['first_flight_s']:.3f} s; total {cached['total_s']:.2f} s wall, "
          f"{cached['cpu_s']:.2f} s CPU")

    from core.flight.mission import load_mission
    from core.flight.simulate import SimSettings, simulate, simulate_many
    from core.rotorcraft.design import DesignConfig, design_family, design_for

    # --- this process: warm
    ramp = load_mission("paper-ramp")
    fam = design_for(ramp, "multi")
    simulate(fam, ramp)
    t_sim = [simulate(fam, ramp).simulate_s for _ in range(args.repeats)]
    res["flight_warm_median_s"] = statistics.median(t_sim)
    res["flight_warm_min_s"] = min(t_sim)
    res["real_time_factor"] = ramp.duration / res["flight_warm_median_s"]
    ref = simulate(fam, ramp, SimSettings(integrator="solve_ivp"))
    rk4 = simulate(fam, ramp)
    res["solve_ivp_s"] = ref.simulate_s
    res["solve_ivp_over_compiled"] = ref.simulate_s / res["flight_warm_median_s"]
    res["solve_ivp_path_difference_m"] = float(np.abs(ref.x[:, 6:9] - rk4.x[:, 6:9]).max())
    print(f"paper-ramp {ramp.duration:.0f} s, RK4 at 50 Hz, warm: median {1e3 * res['flight_warm_median_s']:.1f} ms "
          f"(min {1e3 * res['flight_warm_min_s']:.1f}; {res['real_time_factor']:.0f}x real time)")
    print(f"same loop with scipy solve_ivp between ticks (same compiled right-hand side): {res['solve_ivp_s']:.2f} s "
          f"({res['solve_ivp_over_compiled']:.0f}x slower); paths differ by {res['solve_ivp_path_difference_m']:.1e} m")

    # --- batch
    variants = [SimSettings(noise=True, seed=s) for s in range(args.batch)]
    simulate_many(fam, ramp, variants[: args.workers], workers=args.workers)
    for workers in (args.workers, 1):
        t0 = time.perf_counter()
        runs = simulate_many(fam, ramp, variants, workers=workers)
        dt = time.perf_counter() - t0
        assert all(r.status == "ok" for r in runs), [r.status for r in runs]
        res[f"batch_{workers}_workers_flights_per_s"] = args.batch / dt
        print(f"batch of {args.batch} noisy paper-ramp flights (simulate_many), {workers} thread(s): {dt:.2f} s, "
              f"{args.batch / dt:.0f} flights/s")

    # --- design family (cold: no disk cache), with h2syn's share
    import core.periodic.h2 as h2

    cfg = DesignConfig(speed=1.0)
    inner = h2.h2syn
    spent = [0.0]

    def timed(*a, **k):
        t = time.perf_counter()
        try:
            return inner(*a, **k)
        finally:
            spent[0] += time.perf_counter() - t

    t_design, share = [], []
    import core.multirate.local_design as mr

    for _ in range(args.repeats):
        spent[0] = 0.0
        mr.h2syn, h2.h2syn = timed, timed
        try:
            t0 = time.perf_counter()
            design_family(cfg, cache=False)
            t_design.append(time.perf_counter() - t0)
        finally:
            mr.h2syn, h2.h2syn = inner, inner
        share.append(spent[0] / t_design[-1])
    res["design_family_median_s"] = statistics.median(t_design)
    res["h2syn_share"] = statistics.median(share)
    print(f"design family, 11 points, h = 20, cold (no disk cache): median {res['design_family_median_s']:.3f} s "
          f"(min {min(t_design):.3f}); h2syn {100 * res['h2syn_share']:.0f} % of it")

    # --- the implementation before: times, ratios, flown paths
    base = baseline(args.baseline, args.repeats)
    if base is not None:
        times, paths = base
        res["baseline"] = {"commit": args.baseline, **times}
        worst = 0.0
        for name, noise, seed in CASES:
            m = load_mission(name)
            x = simulate(design_for(m, "multi"), m, SimSettings(noise=noise, seed=seed)).x
            old = paths[f"{name}-{int(noise)}-{seed}"]
            assert old.shape == x.shape, (name, old.shape, x.shape)
            d = float(np.abs(old[:, 6:9] - x[:, 6:9]).max())
            res["baseline"][f"path_difference_m {name} noise={noise}"] = d
            worst = max(worst, d)
        res["baseline"]["path_difference_max_m"] = worst
        res["baseline"]["flight_ratio"] = times["flight_median_s"] / res["flight_warm_median_s"]
        res["baseline"]["design_family_ratio"] = times["design_family_median_s"] / res["design_family_median_s"]
        print(f"before (commit {args.baseline}, pure-Python model and loop): flight median "
              f"{1e3 * times['flight_median_s']:.0f} ms -> {res['baseline']['flight_ratio']:.0f}x faster now; "
              f"design family {times['design_family_median_s']:.3f} s -> {res['baseline']['design_family_ratio']:.2f}x")
        print(f"flown paths, paper-ramp and paper-helix with and without noise: largest difference to before "
              f"{worst:.1e} m (bound 1e-7 m)")

    # --- dashboard
    if not args.no_dashboard:
        dash = dashboard(args.dashboard_repeats)
        if dash is not None:
            res["dashboard"] = dash
            print(f"dashboard: mission-only median {dash['mission_only_median_ms']:.0f} ms, redesign median "
                  f"{dash['redesign_median_ms']:.0f} ms ({args.dashboard_repeats} samples each)")
    res["load_end"] = os.getloadavg()
    print(load())
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2, default=float) + "\n")


if __name__ == "__main__":
    main()
