"""``mrtrack serve``: run the dashboard until interrupted (Ctrl-C or SIGTERM)."""

from __future__ import annotations

import signal
import threading
import time


def serve(host: str = "127.0.0.1", port: int = 8080, export_dir: str = "exports", **session_options) -> int:
    """``session_options``: max_sessions, idle_timeout_s, workers (app.dashboard.Dashboard)."""
    from app.dashboard import Dashboard

    t0 = time.perf_counter()
    dash = Dashboard(host=host, port=port, export_dir=export_dir, **session_options)
    done = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: done.set())
    print(f"mrtrack serve: http://{host}:{dash.port} (exports in {dash.export_dir}; up to {dash.max_sessions} "
          f"sessions, idle ones freed after {dash.idle_timeout_s / 60:g} min); Ctrl-C stops", flush=True)
    try:
        pub = dash.wait_ready(timeout=120.0)
        print(f"mrtrack serve: {pub.settings.mission.name} designed and flown "
              f"{time.perf_counter() - t0:.1f} s after launch", flush=True)
    except TimeoutError as exc:
        print(f"mrtrack serve: {exc}", flush=True)
    try:
        while not done.wait(0.5):
            pass
    finally:
        dash.stop()
    return 0
