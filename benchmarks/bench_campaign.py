"""Benchmark: campaign throughput on Dask.

- noisy paper-ramp flights (designs cached, compiled code on disk), ``--flights`` of them, as a campaign
  on a LocalCluster of 1 and of 2 worker processes (one thread each), from the first submission to the
  last part file written; cluster start-up and the workers' first imports are excluded (timed apart);
- the scaling efficiency, rate(2 workers) / rate(1 worker);
- the per-case overhead: the worker-seconds not spent flying, (workers x wall - sum of the cases'
  flight times) / cases, as a percentage of the mean flight time (a flight's time is simulate plus
  its metrics, the wall_s column); it holds the scheduling, the transfers, each batch's set-up and
  the client's writes that the workers wait on; and the client's own write time per case, measured apart;
- the CPU seconds a case costs on the workers and on the client (with the scheduler, in the same
  process), read from the processes' own counters: on a shared machine the wall clock holds the
  other users' work too, the CPU seconds do not; from them the rate the cores would give unshared;
- the per-case overhead in CPU seconds: (workers' + client's CPU) / cases against the same cases run
  in process through the campaign's batch function (core.studies.campaign.execute.fly_batch), no Dask;
- the same flights in process, simulate_many on one thread (no Dask): the flight cost alone;
- the expansion of a 375,000-case spec (5 factors x 5 levels x 3 missions x 40 seeds) on
  the client, and from the measured per-flight cost an estimate for it on a 64-core cluster.

The load average is printed at the start and the end: the machine is shared.

Usage: python3 benchmarks/bench_campaign.py [--flights N] [--batch N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.chdir(ROOT)  # the workers import core from this tree
os.environ.setdefault("MRTRACK_CACHE", tempfile.mkdtemp(prefix="mrtrack-bench-cache-"))

IDLE_S = 3.0
SPEC = """name = "bench"
missions = ["paper-ramp"]
[design]
position_period = 0.4
[factors]
seeds = {seeds}
"""

# 3 missions x 5 GPS periods x 5 winds x 5 model errors x 5 start offsets x 5 outage lengths x 40 seeds
BIG = """name = "campaign-375k"
missions = ["paper-ramp", "paper-helix", "{third}"]
[design]
position_period = [0.1, 0.2, 0.4, 1.0, 2.0]
[factors]
seeds = 40
wind_mps = [0.0, 1.0, 2.0, 3.0, 4.0]
model_error = ["", "mass=+10%", "mass=-10%", "Ixx=+15%", "S_x=+0.05"]
start_offset_m = [0.0, 0.5, 1.0, 2.0, 4.0]
gps_outage_start_s = [10.0]
gps_outage_s = [0.0, 1.0, 2.0, 4.0, 8.0]
"""


def load() -> str:
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def campaign(workers: int, seeds: int, batch: int) -> dict:
    from distributed import Client

    from core.studies.campaign.execute import local_cluster, run_campaign
    from core.studies.campaign.spec import spec_from_toml
    from core.studies.campaign.store import read_results

    spec = spec_from_toml(SPEC.format(seeds=seeds))
    warm = spec_from_toml(SPEC.format(seeds=2 * workers))
    t0 = time.perf_counter()
    with local_cluster(workers) as cluster, Client(cluster) as client:
        t1 = time.perf_counter()
        with tempfile.TemporaryDirectory() as d:  # every worker imports core, loads the code and the design
            run_campaign(warm, d, client, batch=1)
        t2 = time.perf_counter()
        # the background work of an idle cluster (heartbeats, monitors): CPU seconds per second, workers and client
        i0, j0, ti = sum(client.run(_cpu).values()), _cpu(), time.perf_counter()
        time.sleep(IDLE_S)
        idle_w = (sum(client.run(_cpu).values()) - i0) / (time.perf_counter() - ti)
        idle_c = (_cpu() - j0) / (time.perf_counter() - ti)
        cpu0 = sum(client.run(_cpu).values())
        own0 = _cpu()
        with tempfile.TemporaryDirectory() as d:
            s = run_campaign(spec, d, client, batch=batch)
            worker_cpu = sum(client.run(_cpu).values()) - cpu0
            client_cpu = _cpu() - own0  # the client, with the LocalCluster's scheduler in the same process
            t = read_results(d)
            flight = sum(t.column("wall_s").to_pylist())
            ok = t.column("status").to_pylist().count("ok")
    wall = s.seconds
    overhead = (workers * wall - flight) / s.written
    return {"workers": workers, "cases": s.written, "ok": ok, "wall_s": wall, "flights_per_s": s.written / wall,
            "mean_flight_s": flight / s.written, "overhead_per_case_s": overhead,
            "overhead_pct": 100 * overhead / (flight / s.written), "cluster_start_s": t1 - t0,
            "worker_warmup_s": t2 - t1, "worker_cpu_per_case_s": worker_cpu / s.written,
            "client_cpu_per_case_s": client_cpu / s.written,
            "idle_cpu_per_s": {"workers": idle_w, "client": idle_c},
            "idle_cpu_per_case_s": (idle_w + idle_c) * wall / s.written,
            # what the cores would give if nothing else ran: every core busy with this campaign's work only
            "cpu_bound_flights_per_s": min(workers, os.cpu_count() or 1) / ((worker_cpu + client_cpu) / s.written)}


def _cpu() -> float:
    """This process's CPU seconds (user + system), all threads."""
    t = os.times()
    return t.user + t.system


def write_cost(rows_per_batch: int, batches: int = 40) -> float:
    """The client's time to write one case's row (part files of ``rows_per_batch`` rows)."""
    from core.studies.campaign.execute import case_row
    from core.studies.campaign.spec import spec_from_toml
    from core.studies.campaign.store import ResultStore

    spec = spec_from_toml(SPEC.format(seeds=rows_per_batch * batches))
    rows = [case_row(c, None, None, None, 0.01, "") for c in spec.cases()]
    with tempfile.TemporaryDirectory() as d:
        store = ResultStore(d, spec.metrics)
        store.prepare(spec, len(rows))
        t0 = time.perf_counter()
        for i in range(0, len(rows), rows_per_batch):
            store.write(rows[i: i + rows_per_batch])
        return (time.perf_counter() - t0) / len(rows)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--flights", type=int, default=600)
    ap.add_argument("--batch", type=int, default=50)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    from core.flight.mission import load_mission
    from core.flight.simulate import SimSettings, simulate, simulate_many
    from core.rotorcraft.design import design_for
    from core.studies.campaign.spec import spec_from_toml

    out = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
           "load_start": load(), "flights": args.flights, "batch": args.batch}
    print(f"{out['machine']}; load average {out['load_start']}")
    m = load_mission("paper-ramp")
    fam = design_for(m, "multi")  # compiled and designed into the disk cache the workers read
    simulate(fam, m, SimSettings(noise=True))
    t0 = time.perf_counter()
    runs = simulate_many(fam, m, [SimSettings(noise=True, seed=s) for s in range(args.flights)], workers=1)
    serial = (time.perf_counter() - t0) / args.flights
    assert all(r.status == "ok" for r in runs)
    out["in_process_flight_s"] = serial
    print(f"in process, simulate_many on 1 thread: {1e3 * serial:.1f} ms a flight ({1 / serial:.0f} flights/s)")
    # the same cases through the campaign's own batch function, no Dask: a case's CPU cost without overhead
    from core.studies.campaign.execute import fly_batch

    cases = spec_from_toml(SPEC.format(seeds=args.flights)).cases()
    c0, t0 = _cpu(), time.perf_counter()
    for i in range(0, len(cases), args.batch):
        fly_batch(fam, m, cases[i: i + args.batch])
    flight_cpu, flight_wall = (_cpu() - c0) / len(cases), (time.perf_counter() - t0) / len(cases)
    out["batch_cpu_per_case_s"], out["batch_wall_per_case_s"] = flight_cpu, flight_wall
    print(f"in process, fly_batch (flight + metrics + row), batches of {args.batch}: {1e3 * flight_cpu:.1f} ms CPU, "
          f"{1e3 * flight_wall:.1f} ms wall a case")
    for w in (1, 2):
        r = campaign(w, args.flights, args.batch)
        r["cpu_overhead_pct"] = 100 * ((r["worker_cpu_per_case_s"] + r["client_cpu_per_case_s"]) / flight_cpu - 1)
        r["cpu_overhead_net_of_idle_pct"] = 100 * ((r["worker_cpu_per_case_s"] + r["client_cpu_per_case_s"]
                                                    - r["idle_cpu_per_case_s"]) / flight_cpu - 1)
        out[f"workers_{w}"] = r
        print(f"campaign, {w} worker(s), {r['cases']} noisy paper-ramp flights in batches of {args.batch}: "
              f"{r['wall_s']:.2f} s, {r['flights_per_s']:.1f} flights/s; mean flight {1e3 * r['mean_flight_s']:.1f} ms; "
              f"overhead {1e3 * r['overhead_per_case_s']:.2f} ms a case ({r['overhead_pct']:.1f} % of a flight); "
              f"cluster start {r['cluster_start_s']:.1f} s, worker warm-up {r['worker_warmup_s']:.1f} s; load {load()}")
        print(f"  CPU a case: workers {1e3 * r['worker_cpu_per_case_s']:.1f} ms, client and scheduler "
              f"{1e3 * r['client_cpu_per_case_s']:.2f} ms: overhead {r['cpu_overhead_pct']:.1f} % of the in-process case, "
              f"{r['cpu_overhead_net_of_idle_pct']:.1f} % net of the idle cluster's background work "
              f"({1e3 * r['idle_cpu_per_case_s']:.2f} ms a case: {100 * r['idle_cpu_per_s']['workers']:.1f} % of a core on the "
              f"workers, {100 * r['idle_cpu_per_s']['client']:.1f} % on the client); "
              f"{r['cpu_bound_flights_per_s']:.0f} flights/s on {w} free core(s)")
    eff = out["workers_2"]["flights_per_s"] / out["workers_1"]["flights_per_s"]
    out["scaling_1_to_2"] = eff
    cpu_eff = out["workers_2"]["cpu_bound_flights_per_s"] / out["workers_1"]["cpu_bound_flights_per_s"]
    out["cpu_bound_scaling_1_to_2"] = cpu_eff
    print(f"scaling 1 -> 2 workers: {eff:.2f}x measured, {cpu_eff:.2f}x from the CPU seconds")
    wc = write_cost(args.batch)
    out["client_write_per_case_s"] = wc
    print(f"client writes: {1e3 * wc:.3f} ms a case in parts of {args.batch} rows "
          f"({100 * wc / out['workers_1']['mean_flight_s']:.2f} % of a flight)")

    with tempfile.TemporaryDirectory() as d:
        third = Path(d) / "ramp-long.toml"  # a third mission: paper-ramp twice as long
        third.write_text(m.to_toml().replace('"paper-ramp"', '"ramp-long"').replace("duration = 20.0", "duration = 40.0"))
        t0 = time.perf_counter()
        big = spec_from_toml(BIG.format(third=third))
        cases = big.cases()
        expand = time.perf_counter() - t0
    n = len(cases)
    out["big_cases"], out["big_expand_s"] = n, expand
    # per-flight cost from the CPU seconds (the wall clock of a shared machine holds others' work), scaled by
    # the missions' lengths: paper-ramp 60 s, paper-helix 70 s, the long ramp 120 s
    durations = [60.0, load_mission("paper-helix").duration, 120.0]
    per_s = out["batch_cpu_per_case_s"] / 60.0  # CPU seconds per simulated second, in process
    w1 = out["workers_1"]
    over = max(w1["cpu_overhead_net_of_idle_pct"], 0.0) / 100 + (w1["idle_cpu_per_s"]["workers"])
    cost = n / 3 * sum(durations) * per_s * (1 + over)
    designs = 3 * 5
    cpu_eff = min(1.0, out["cpu_bound_scaling_1_to_2"] / 2)
    t64 = cost / (64 * cpu_eff)
    gross = w1["client_cpu_per_case_s"]  # with the client's background work: an upper bound
    net = max(gross - w1["idle_cpu_per_s"]["client"] * w1["wall_s"] / w1["cases"], 0.0)
    out["big_estimate"] = {"core_seconds": cost, "minutes_on_64_cores": t64 / 60, "designs": designs,
                           "client_cpu_per_case_s": {"gross": gross, "net_of_idle": net},
                           "client_limit_flights_per_s_at_least": 1 / gross, "flights_per_s_on_64_cores": n / t64}
    print(f"the 375,000-case campaign: {n} cases (expanded on the client in {expand:.1f} s), {designs} designs; "
          f"{cost / 3600:.1f} core-hours of flights (CPU, overhead {100 * over:.1f} %) -> {t64 / 60:.1f} min on 64 cores "
          f"at the 1->2 efficiency from the CPU seconds ({100 * cpu_eff:.0f} %), {n / t64:.0f} flights/s; the client "
          f"(with the local scheduler, one process) takes {1e3 * gross:.2f} ms CPU a case ({1e3 * net:.2f} ms net of its "
          f"idle background): it saturates at {1 / gross:.0f} flights/s or more")
    out["load_end"] = load()
    print(f"load average {out['load_end']}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
