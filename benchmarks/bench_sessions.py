"""Benchmark: many sessions on one dashboard server (a session per browser tab).

A real dashboard (app.server.dashboard.Dashboard, its worker processes running the real core) and N raw
websocket clients (tests/support/viser_wire.py: viser's own protocol, what a browser sends), each its own
session. Measured on the server:

- join: a client connects until its session's first result is published (its GUI and scene built,
  the start mission flown with the design the server made at start);
- memory: the server process's resident set (VmRSS) before and after the N sessions, per session;
- burst of redesigns: every session moves its GPS-period slider at once, each to a period not
  designed before, so N families are designed on the shared pool: per session the time from the
  update sent to its own result published, and the time until all are;
- burst of flights: every session turns its sensor noise on at once (design cached): N flights on the
  shared pool (a control applied at once; a typed box waits for a pause in the typing first).
- freed: the clients close; the sessions are gone.

Run with 1 and with 2 worker processes (--workers). The cap of sessions is N.

Usage: python3 benchmarks/bench_sessions.py [--sessions N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ["MRTRACK_CACHE"] = tempfile.mkdtemp(prefix="mrtrack-bench-cache-")  # every period designed afresh


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def burst(clients, sessions, label: str, type_: str, values) -> dict:
    """Send every session's update at once; per session the seconds until its own result is published."""
    before = [s.state.request_id for s in sessions]
    uuids = [c.uuid_of(type_, label) for c in clients]
    t0 = time.perf_counter()
    for c, u, v in zip(clients, uuids, values):
        c.send("GuiUpdateMessage", uuid=u, updates={"value": v})
    done = [None] * len(sessions)
    deadline = time.monotonic() + 600
    while any(d is None for d in done):
        if time.monotonic() > deadline:
            raise TimeoutError(f"burst {label}: {done}")
        for i, s in enumerate(sessions):
            pub = s.state.published
            if done[i] is None and s.state.request_id > before[i] and pub is not None \
                    and pub.request_id == s.state.request_id:
                done[i] = time.perf_counter() - t0
        time.sleep(0.005)
    return {"per_session_s": done, "median_s": statistics.median(done), "max_s": max(done)}


#: GPS periods in base ticks that no earlier step designed: not the start's 20, nor Table 1's (1, 2, 5, 10,
#: 20: the analyses of the start design made those), each run its own
FRESH_TICKS = tuple(t for t in range(3, 51) if t not in (5, 10, 20))


def run(n: int, workers: int, ticks: tuple[int, ...]) -> dict:
    from app.server.dashboard import Dashboard
    from tests.support.servers import free_port, session_of
    from tests.support.viser_wire import RawClient

    t0 = time.perf_counter()
    host = Dashboard(host="127.0.0.1", port=free_port(), export_dir=tempfile.mkdtemp(prefix="mrtrack-bench-"),
                     max_sessions=n, workers=workers)
    try:
        host.wait_ready(timeout=180)
        ready_s = time.perf_counter() - t0
        rss0 = rss_mb()
        clients, sessions, join = [], [], []
        for _ in range(n):
            t = time.perf_counter()
            c, s = session_of(host, lambda: RawClient(host.port), timeout=120)
            join.append(time.perf_counter() - t)
            clients.append(c)
            sessions.append(s)
        for c in clients:
            c.pump(0.2)
        rss1 = rss_mb()
        base = host.start_settings.design.base_period
        periods = [round(t * base, 6) for t in ticks]  # N periods never designed before, one per session
        redesign = burst(clients, sessions, "GPS period [s]", "GuiSliderMessage", periods)
        assert all(s.state.published.designed for s in sessions), "each burst request was a redesign"
        redesign["server_s"] = [s.state.published.elapsed_s for s in sessions]  # request taken to published
        flights = burst(clients, sessions, "sensor noise", "GuiCheckboxMessage", [True] * n)
        assert not any(s.state.published.designed for s in sessions), \
            [(s.state.published.designed, s.state.published.settings.design.position_period,
              s.state.published.settings.mission.segments[0].duration) for s in sessions]
        rss2 = rss_mb()
        for c in clients:
            c.close()
        t = time.perf_counter()
        while host.live_sessions() and time.perf_counter() - t < 30:
            time.sleep(0.05)
        freed_s = time.perf_counter() - t
        left = len(host.live_sessions())
    finally:
        host.stop()
    return {"sessions": n, "workers": workers, "ready_s": ready_s, "join_s": join,
            "join_median_s": statistics.median(join), "rss_mb": {"ready": rss0, "with_sessions": rss1, "after_bursts": rss2},
            "rss_per_session_mb": (rss1 - rss0) / n, "redesign_burst": redesign, "flight_burst": flights,
            "freed_s": freed_s, "sessions_left": left}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sessions", type=int, default=8)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
           "load_average_start": os.getloadavg(), "runs": []}
    if not 1 <= args.sessions <= len(FRESH_TICKS) // 2:
        ap.error(f"--sessions {args.sessions}: 1 to {len(FRESH_TICKS) // 2}")
    for k, workers in enumerate((1, 2)):
        r = run(args.sessions, workers, FRESH_TICKS[k * args.sessions:(k + 1) * args.sessions])
        out["runs"].append(r)
        print(f"{args.sessions} sessions, {workers} worker process(es) ({out['machine']})")
        print(f"  server ready (start mission designed)   {r['ready_s']:6.1f} s")
        print(f"  join (connect to first result)          median {r['join_median_s']:5.2f} s, max {max(r['join_s']):5.2f} s")
        print(f"  server memory                           {r['rss_mb']['ready']:6.0f} MB ready, "
              f"{r['rss_mb']['with_sessions']:6.0f} MB with the sessions ({r['rss_per_session_mb']:.1f} MB each), "
              f"{r['rss_mb']['after_bursts']:6.0f} MB after the bursts")
        for key, what in (("redesign_burst", "redesigns at once"), ("flight_burst", "flights at once")):
            b = r[key]
            print(f"  {args.sessions} {what:<22}                 each session's own result: median {b['median_s']:5.2f} s, "
                  f"last {b['max_s']:5.2f} s")
        print(f"  tabs closed -> sessions freed           {r['freed_s']:5.2f} s ({r['sessions_left']} left)")
    out["load_average_end"] = os.getloadavg()
    print(f"  load average: start {', '.join(f'{v:.2f}' for v in out['load_average_start'])}, "
          f"end {', '.join(f'{v:.2f}' for v in out['load_average_end'])}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
