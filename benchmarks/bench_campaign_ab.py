"""Is a case slower on a Dask worker than in process? The same batches of noisy paper-ramp cases through
core.studies.campaign.execute.fly_batch, in this process and then on a one-process LocalCluster (the design made
on the worker, and sent from here), one after the other in one run: wall and CPU ms a case.

    python3 benchmarks/bench_campaign_ab.py [--cases 200]

bench_campaign.py's CPU-overhead figure compares a worker's CPU a case with an in-process number measured
at another moment of the run; this script measures both within a minute, on the same cases.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

SPEC = """name = "ab"
missions = ["paper-ramp"]
[design]
weights = "default"
position_period = [0.4]
[factors]
seeds = {seeds}
"""


def batch(fam, n: int, per: int = 50) -> tuple[float, float]:
    """(wall, CPU) ms a case of ``n`` cases flown in batches of ``per`` (after a 5-case warm-up)."""
    from core.flight.mission import load_mission
    from core.studies.campaign.execute import fly_batch
    from core.studies.campaign.spec import spec_from_toml

    m = load_mission("paper-ramp")
    cases = spec_from_toml(SPEC.format(seeds=n)).cases()
    fly_batch(fam, m, cases[:5])
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(0, n, per):
        fly_batch(fam, m, cases[i: i + per])
    return 1e3 * (time.perf_counter() - t0) / n, 1e3 * (time.process_time() - c0) / n


def design():
    from core.flight.mission import load_mission
    from core.rotorcraft.design import design_for

    return design_for(load_mission("paper-ramp"), "multi")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=200)
    n = ap.parse_args().cases
    from distributed import Client

    from core.studies.campaign.execute import local_cluster

    print(f"load average {os.getloadavg()}")
    fam = design()
    print("in process: {:.1f} ms wall, {:.1f} ms CPU a case".format(*batch(fam, n)))
    with local_cluster(1) as cl, Client(cl) as c:
        made = c.submit(design, pure=False)
        print("on a worker, design made there: {:.1f} ms wall, {:.1f} ms CPU a case".format(
            *c.submit(batch, made, n, pure=False).result()))
        print("on a worker, design sent: {:.1f} ms wall, {:.1f} ms CPU a case".format(
            *c.submit(batch, fam, n, pure=False).result()))
    print("in process again: {:.1f} ms wall, {:.1f} ms CPU a case".format(*batch(fam, n)))
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
