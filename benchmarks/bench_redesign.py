"""Benchmark: the dashboard's redesign and mission-only requests through its worker, without a browser.

The dispatcher of the dashboard (app.runtime.worker.Dispatcher, one worker process with the real
core, analyses off) serves one session whose sink records what is published. After the first
view, each sample is one request, timed from the session's update to the publish call:

- redesign: a position-period step to a period not designed before (the multi-rate family
  designed and flown, the unchanged single-rate flight reused);
- mission-only: the first segment's duration changed (both runs flown, design cached).

This is the server-side part of ``bench_dashboard.py``'s slider numbers without headless
Chromium rendering the page on the same cores, so the two together say what the browser's load
costs. The design cache is a new folder (no family designed before).

Usage: python3 benchmarks/bench_redesign.py [--repeats N] [--json PATH]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


class _Sink:
    def __init__(self) -> None:
        self.published: list = []
        self.errors: list[str] = []

    def publish(self, pub) -> None:
        self.published.append((time.perf_counter(), pub))

    def notify_error(self, message: str) -> None:
        self.errors.append(message)

    def show_progress(self, *args) -> None:
        pass

    def show_analysis(self, *args) -> None:
        pass

    def revert_request(self, *args) -> None:
        pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    os.environ["MRTRACK_CACHE_SEED"] = ""
    os.environ["MRTRACK_CACHE"] = tempfile.mkdtemp(prefix="mrtrack-bench-redesign-")  # no family designed before
    from core.threads import limit_blas_threads

    limit_blas_threads()
    from app.model.state import Settings
    from app.runtime.worker import Dispatcher

    load_start = os.getloadavg()
    d = Dispatcher(workers=1, analyses=False)
    state, sink = d.new_state(Settings.initial()), _Sink()
    d.attach(state, sink)
    d.start()

    def request(update):
        """(milliseconds from ``update()`` to the publish of its request, the Published)."""
        n = len(sink.published)
        t0 = time.perf_counter()
        rid = update()
        while not any(p.request_id == rid for _t, p in sink.published[n:]):
            if sink.errors:
                raise SystemExit(f"bench_redesign: {sink.errors}")
            time.sleep(0.001)
        t1, pub = next((t, p) for t, p in sink.published[n:] if p.request_id == rid)
        return 1e3 * (t1 - t0), pub

    try:
        first_ms, _ = request(lambda: state.update(mission=state.requested.mission))
        base = state.requested.design.position_period
        redesign, mission = [], []
        for i in range(args.repeats):
            period = round(base - 0.02 * (i + 1), 6)
            ms, pub = request(lambda period=period: state.update_design(position_period=period))
            assert pub.designed, "expected a redesign"
            redesign.append(ms)
        m0 = state.requested.mission
        for i in range(args.repeats):
            seg = dataclasses.replace(m0.segments[0], duration=m0.segments[0].duration + 0.5 * (i + 1))
            changed = dataclasses.replace(m0, segments=(seg, *m0.segments[1:]))
            ms, pub = request(lambda changed=changed: state.update(mission=changed))
            assert not pub.designed, "expected a mission-only change"
            mission.append(ms)
    finally:
        d.stop()
    result = {
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0]},
        "first_view_ms": first_ms,
        "redesign_ms": redesign, "redesign_median_ms": statistics.median(redesign),
        "mission_only_ms": mission, "mission_only_median_ms": statistics.median(mission),
        "load_average_start": load_start, "load_average_end": os.getloadavg(),
    }
    print(f"dashboard worker without a browser, {args.repeats} samples each (load average at start "
          + ", ".join(f"{v:.2f}" for v in load_start) + ")")
    print(f"  first view (designs both families, flies both runs) {first_ms:8.0f} ms")
    print(f"  redesign (position-period step)   median {result['redesign_median_ms']:6.0f} ms, "
          f"min {min(redesign):6.0f}, max {max(redesign):6.0f}")
    print(f"  mission-only change               median {result['mission_only_median_ms']:6.0f} ms, "
          f"min {min(mission):6.0f}, max {max(mission):6.0f}")
    print("  load average at the end " + ", ".join(f"{v:.2f}" for v in result["load_average_end"]))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
