"""Benchmark: the exported C controller's step against the numba Eq. 23 step, and its sizes.

For paper-ramp and paper-helix (weights paper-calibrated, t_sp = 0.4 s, h = 20):

- the C step's cost: tests/c_harness/mrtrack_harness.c replays a flight's recorded controller inputs
  (core.codegen.replay) through ``mrtrack_step`` (the measured state: Eq. 29 in C) and
  ``mrtrack_step_error`` (noisy error coordinates); the median and the minimum over --repeats
  replays of the mean step time, and the median of the single steps' times (each read with clock_gettime, which adds its
  own ~20-40 ns);
- the numba step in the same run: a compiled replay of the same records through the step
  core.flight.loop.fly calls (Eq. 29, then core.flight.controller_tick.eq23_tick), the median and minimum
  over the same number of replays of the mean step time; both replays are checked to return the flight's commands;
- whole flights: simulate() with the numba step and with the C step (median and minimum over
  --repeats: on a shared machine the minimum is the steadier figure), and,
  with --baseline COMMIT, the numba flight of that commit (before the external-controller hook) in a
  subprocess from a ``git archive`` of it: the hook must not slow the compiled loop;
- the sizes: the coefficient and pattern tables [bytes], sizeof(mrtrack_state), the object file of
  ``cc -std=c99 ... -O2 -c`` and its text and data sections (``size``).

The load average is printed at the start and the end: the machine is shared.

Usage: python3 benchmarks/bench_controller.py [--repeats N] [--baseline COMMIT] [--json PATH]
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

import numpy as np  # noqa: E402

HARNESS = ROOT / "tests" / "c_harness" / "mrtrack_harness.c"
#: the last commit before the external-controller hook in core.flight.loop.fly
BASELINE = "6f8ebfa"
MISSIONS = ("paper-ramp", "paper-helix")

BASELINE_FLIGHT = textwrap.dedent("""
    import json, statistics, sys, time
    sys.path.insert(0, ".")
    from core.flight.mission import load_mission
    from core.rotorcraft.design import design_for
    from core.rotorcraft.presets import load_weights
    from core.flight.simulate import simulate
    out = {}
    for name in sys.argv[2].split(","):
        m = load_mission(name)
        fam = design_for(m, "multi", weights=load_weights("paper-calibrated"))
        simulate(fam, m)
        times = []
        for _ in range(int(sys.argv[1])):
            t0 = time.perf_counter()
            simulate(fam, m)
            times.append(time.perf_counter() - t0)
        out[name] = [statistics.median(times), min(times)]
    print(json.dumps(out))
""")


def _numba_replay():
    import numba

    from core.flight.controller_tick import eq23_tick
    from core.rotorcraft.error_space import error_coordinates_into

    @numba.njit(nogil=True)
    def replay(records, raw, u_trim, stacked, gz, g, gm, om, omega, u_lo, u_hi, a_lo, a_hi, C_er, U):
        """core.flight.loop.fly's controller part (Eq. 29 when ``raw``, then eq23_tick) over recorded inputs
        (core.codegen.replay)."""
        n = records.shape[0]
        nym, ne, nu = 12, C_er.shape[0], u_trim.size
        nK = stacked.shape[2] // 3 - nu
        xK, xD, xI, xY = np.zeros(nK), np.zeros(nym), np.empty(nu), np.zeros(nym + ne)
        xK1, xD1, xI1, u = np.empty(nK), np.empty(nym), np.empty(nu), np.empty(nu)
        y, e, held = np.empty(nym), np.empty(ne), np.empty(nym + ne)
        meas, fresh = np.empty(nym), np.empty(nym, dtype=np.uint8)
        for k in range(n):
            rec = records[k]
            if raw:
                for i in range(nym):
                    meas[i] = rec[i]
                error_coordinates_into(meas, rec[24:27], rec[27:30], rec[30:33], rec[33:36], y)
            else:
                for i in range(nym):
                    y[i] = rec[i]
            for i in range(nym):
                fresh[i] = rec[nym + i] != 0.0
            eq23_tick(k == 0, k % gz.shape[0], y, fresh, C_er, rec[27], rec[28], rec[30:33], u_trim,
                      stacked, gz, g, gm, om, omega, a_lo, a_hi, u_lo, u_hi, xK, xD, xI, xY, e, held, xK1, xD1, xI1, u)
            for i in range(nu):
                U[k, i] = u[i]

    return replay


def _size_sections(obj: Path) -> dict:
    try:
        out = subprocess.run(["size", str(obj)], capture_output=True, text=True, timeout=60).stdout.splitlines()
        text, data, bss = (int(v) for v in out[1].split()[:3])
        return {"text_bytes": text, "data_bytes": data, "bss_bytes": bss}
    except (OSError, IndexError, ValueError):
        return {}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--baseline", default=BASELINE, help="commit whose numba flight is timed too ('' for none)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    os.environ.setdefault("MRTRACK_CACHE", tempfile.mkdtemp(prefix="mrtrack-bench-cache-"))

    from core.codegen import export_controller
    from core.codegen.build import STRICT_FLAGS, CController, check_compiles, find_compiler
    from core.codegen.replay import recorded_inputs, write_step_input
    from core.flight.mission import load_mission
    from core.flight.simulate import SimSettings, simulate
    from core.multirate.gain_scheduling import GainScheduledController
    from core.rotorcraft.design import design_for
    from core.rotorcraft.presets import load_weights

    cc = find_compiler()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; load {os.getloadavg()}")
    print(f"compiler: {subprocess.run([cc, '--version'], capture_output=True, text=True).stdout.splitlines()[0]}")
    replay = _numba_replay()
    results: dict = {"repeats": args.repeats, "load_start": os.getloadavg(), "missions": {}}
    work = Path(tempfile.mkdtemp(prefix="mrtrack-bench-ctl-"))
    for name in MISSIONS:
        m = load_mission(name)
        fam = design_for(m, "multi", weights=load_weights("paper-calibrated"))
        folder = work / name
        folder.mkdir()
        tables, _ = export_controller(fam, m, folder, "paper-calibrated", name)
        exe = folder / "harness"
        subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-I", str(folder), str(HARNESS),
                        str(folder / "mrtrack_controller.c"), "-o", str(exe), "-lm"], check=True)
        obj_bytes = check_compiles(folder)
        obj = folder / "o.o"
        subprocess.run([cc, *STRICT_FLAGS, "-c", str(folder / "mrtrack_controller.c"), "-o", str(obj)], check=True)
        row: dict = {"table_bytes": tables.table_bytes, "object_bytes": obj_bytes, **_size_sections(obj),
                     "sizes": dict(zip(("nK", "n_measured", "n_regulated", "n_inputs", "h"), tables.sizes))}
        sch = fam.schedule
        u_max = np.asarray(fam.trims[0].params.u_max)
        ctrl = GainScheduledController(fam.fit, sch.gamma_pattern[:, :12], sch.gamma_pattern[:, 12:], sch.omega_pattern,
                                       alpha_of=None, u_min=-u_max, u_max=u_max)
        stacked, gz, g, gm, om, omega, u_lo, u_hi, a_lo, a_hi = ctrl.tick_arrays()
        from core.rotorcraft.error_space import regulated_output_matrix

        C_er = regulated_output_matrix()
        for entry, settings in (("mrtrack_step (measured state)", SimSettings()),
                                ("mrtrack_step_error (noisy error coordinates)", SimSettings(noise=True, seed=1))):
            records, raw, u_trim, run = recorded_inputs(fam, m, settings)
            n = len(records)
            inp = write_step_input(folder / "in.bin", records, raw, u_trim)
            out = subprocess.run([str(exe), "bench", str(inp), str(args.repeats)], capture_output=True, text=True,
                                 check=True).stdout
            c_stats = dict(line.split() for line in out.splitlines())
            U = np.empty((n, 4))
            replay(records, raw, u_trim, stacked, gz, g, gm, om, omega, u_lo, u_hi, a_lo, a_hi, C_er, U)  # compile
            assert np.array_equal(U, run.u), "the numba replay is not the flight's step"
            times = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                replay(records, raw, u_trim, stacked, gz, g, gm, om, omega, u_lo, u_hi, a_lo, a_hi, C_er, U)
                times.append((time.perf_counter() - t0) / n * 1e9)
            subprocess.run([str(exe), "step", str(inp), str(folder / "out.bin")], check=True)
            from core.codegen.replay import read_step_output

            _st, u_c, _a = read_step_output(folder / "out.bin")
            assert np.array_equal(u_c, run.u), "the C replay is not the flight's step"
            row[entry] = {"ticks": n, "c_mean_step_ns": float(c_stats["mean_step_ns_median"]),
                          "c_mean_step_ns_min": float(c_stats["mean_step_ns_min"]),
                          "c_single_step_ns_median": float(c_stats["single_step_ns_median"]),
                          "numba_mean_step_ns": statistics.median(times), "numba_mean_step_ns_min": min(times),
                          "state_bytes": int(c_stats["state_bytes"])}
            r = row[entry]
            print(f"{name}, {entry}, median (min) over {args.repeats} replays of {n} ticks: C {r['c_mean_step_ns']:.0f} "
                  f"({r['c_mean_step_ns_min']:.0f}) ns/step (single steps: median {r['c_single_step_ns_median']:.0f} ns), "
                  f"numba {r['numba_mean_step_ns']:.0f} ({r['numba_mean_step_ns_min']:.0f}) ns/step")
        c = CController(folder)
        flights = {}
        for label, ctl in (("numba", None), ("C", c)):
            simulate(fam, m, SimSettings(), controller=ctl)
            ts = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                simulate(fam, m, SimSettings(), controller=ctl)
                ts.append(time.perf_counter() - t0)
            flights[label] = statistics.median(ts)
            flights[label + "_min"] = min(ts)
        row["flight_s"] = flights
        row["state_struct_bytes"] = c.state_bytes
        print(f"{name}: the whole flight ({m.duration:g} s, {m.ticks(0.02)} ticks), median (min): numba step "
              f"{flights['numba'] * 1e3:.2f} ({flights['numba_min'] * 1e3:.2f}) ms, C step {flights['C'] * 1e3:.2f} "
              f"({flights['C_min'] * 1e3:.2f}) ms; tables {tables.table_bytes} B, state {c.state_bytes} B, object "
              f"{obj_bytes} B ({row.get('text_bytes', '?')} text, {row.get('data_bytes', '?')} data)")
        results["missions"][name] = row
    if args.baseline:
        with tempfile.TemporaryDirectory(prefix="mrtrack-bench-base-") as tmp:
            tar = Path(tmp) / "base.tar"
            subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(tar), args.baseline], check=True)
            with tarfile.open(tar) as tf:
                tf.extractall(Path(tmp) / "tree", filter="data")
            env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
            env["MRTRACK_CACHE"] = str(Path(tmp) / "cache")
            out = subprocess.run([sys.executable, "-c", BASELINE_FLIGHT, str(args.repeats), ",".join(MISSIONS)],
                                 cwd=Path(tmp) / "tree", env=env, capture_output=True, text=True, check=True)
            base = json.loads(out.stdout.strip().splitlines()[-1])
        results["baseline"] = {"commit": args.baseline, "flight_s": base}
        for name in MISSIONS:
            now = results["missions"][name]["flight_s"]
            print(f"{name}: the numba flight at {args.baseline} (before the hook), median (min) {base[name][0] * 1e3:.2f} "
                  f"({base[name][1] * 1e3:.2f}) ms, now {now['numba'] * 1e3:.2f} ({now['numba_min'] * 1e3:.2f}) ms")
    results["load_end"] = os.getloadavg()
    print(f"load {os.getloadavg()}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
