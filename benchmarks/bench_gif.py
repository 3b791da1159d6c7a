"""Benchmark: the maneuver GIF export, click to download, measured with a real server and browser.

A real dashboard (app.server.dashboard.Dashboard, the real core in its worker process) and headless
Debian chromium (playwright, software WebGL). The page's Export tab is opened at the default
PNG size (1280 x 720: the GIF's frames are 640 x 360), "maneuver (GIF)" is clicked (a click in the
page, as a person's: not playwright's actionability waits, which take some animation frames), and
the time runs until the browser has the file (playwright's download event). Each sample checks the GIF:
40 frames, consecutive frames differ (the helicopter moves in the frame).

Where the time goes, measured in the server (the session's methods and the export runner
wrapped with timers, nothing else changed): the browser's renders (``Session.render_view``:
request, WebGL frame, PNG encoding in the page, transfer and decoding; the GIF asks for none since
it is drawn in the export process), and each export process (``ExportRunner.run``: fork, the
pickled arguments in, the work, the result out), by function; and per sample the seconds after the
click at which the click's callback ran on the server (``_export``), the export thread started and
ended, the file was offered (``_offer``) and the browser had it (the download event).

Usage: python3 benchmarks/bench_gif.py [--repeats N] [--json PATH] [--gif PATH] [--screenshot PATH]
(default PATH: benchmarks/results/gif.json; --gif keeps the last GIF, --screenshot the page before the clicks)
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MRTRACK_CACHE", tempfile.mkdtemp(prefix="mrtrack-bench-cache-"))

FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1400, "height": 900}


def instrument(timings: dict, events: list) -> None:
    """Wrap the session's browser render and the export runner's process with timers (seconds into
    ``timings[name]``), and note when the export thread starts and when the file is offered to the browser
    (``events``: (name, perf_counter))."""
    from app.runtime import export_runner
    from app.session import session

    def noted(cls, name):
        orig = getattr(cls, name)

        def wrapper(self, *args, **kwargs):
            events.append((f"{name} start", time.perf_counter()))
            try:
                return orig(self, *args, **kwargs)
            finally:
                events.append((f"{name} end", time.perf_counter()))

        setattr(cls, name, wrapper)

    noted(session.Session, "_export")  # the click's callback on the server
    noted(session.Session, "_export_in_turn")
    noted(session.Session, "_offer")

    def timed(cls, name, key=None):
        orig = getattr(cls, name, None)
        if orig is None:
            return

        def wrapper(self, *args, **kwargs):
            t0 = time.perf_counter()
            try:
                return orig(self, *args, **kwargs)
            finally:
                k = key(args) if key else name
                timings[k].append(time.perf_counter() - t0)

        setattr(cls, name, wrapper)

    timed(session.Session, "render_view")
    timed(session.Session, "export_animation")
    timed(export_runner.ExportRunner, "run", key=lambda a: f"export process: {getattr(a[0], '__name__', a[0])}")


def gif_check(data: bytes) -> dict:
    """Frames, size and whether consecutive frames differ."""
    import numpy as np
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        n, size = im.n_frames, im.size
        frames = []
        for k in range(n):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    same = sum(int(not np.any(a != b)) for a, b in zip(frames, frames[1:]))
    return {"frames": n, "size": list(size), "identical_consecutive_pairs": same, "bytes": len(data)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "gif.json"))
    ap.add_argument("--gif", default=None, help="keep the last GIF here")
    ap.add_argument("--screenshot", default=None, help="a screenshot of the page before the clicks")
    args = ap.parse_args()

    from playwright.sync_api import sync_playwright

    from app.server.dashboard import Dashboard

    timings: dict = defaultdict(list)
    events: list = []
    instrument(timings, events)
    host = Dashboard(host="127.0.0.1", port=free_port(), export_dir=tempfile.mkdtemp(prefix="mrtrack-bench-"))
    samples, checks = [], []
    try:
        host.wait_ready(timeout=120)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=FLAGS)
            page = browser.new_context(viewport=VIEWPORT, accept_downloads=True).new_page()
            page.goto(f"http://127.0.0.1:{host.port}/")
            page.locator("#h2norm").wait_for(timeout=30_000)
            dash = host.wait_session()
            dash.wait_published(timeout=60)
            time.sleep(1.0)
            if args.screenshot:
                page.wait_for_timeout(1500)
                page.screenshot(path=args.screenshot)
            page.get_by_role("tab", name="Export").click()
            button = page.get_by_role("button", name="maneuver (GIF)")
            for i in range(args.repeats):
                events.clear()
                got = []
                page.once("download", lambda d, got=got: got.append(time.perf_counter()))
                handle = button.element_handle()  # found and scrolled to before the clock starts: the click
                handle.scroll_into_view_if_needed()  # itself is the page's (no actionability waits of playwright)
                with page.expect_download(timeout=300_000) as info:
                    t0 = time.perf_counter()
                    handle.evaluate("el => el.click()")
                download = info.value
                path = download.path()
                t_download = got[0] if got else time.perf_counter()
                dt = t_download - t0
                samples.append(dt)
                data = Path(path).read_bytes()
                checks.append(gif_check(data))
                if args.gif:
                    Path(args.gif).write_bytes(data)
                marks = {name: round(t - t0, 3) for name, t in events}
                marks["download event"] = round(dt, 3)
                checks[-1]["seconds_after_click"] = marks
                print(f"  sample {i}: click to download {dt:6.2f} s, {checks[-1]}", file=sys.stderr, flush=True)
                deadline = time.monotonic() + 30
                while dash._exporting.locked() and time.monotonic() < deadline:  # the export thread's end
                    time.sleep(0.05)
                time.sleep(0.5)
            browser.close()
    finally:
        host.stop()

    breakdown = {k: {"calls": len(v), "total_s": sum(v), "median_s": statistics.median(v)}
                 for k, v in sorted(timings.items()) if v}
    result = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
        "what": "maneuver (GIF) export of paper-ramp, 40 frames of 640 x 360: click to download in headless chromium",
        "click_to_download_s": samples,
        "click_to_download_median_s": statistics.median(samples),
        "gif": checks,
        "server_breakdown_all_samples": breakdown,
        "load_average": os.getloadavg(),
    }
    print(f"GIF export ({result['machine']}), {args.repeats} samples: click to download median "
          f"{result['click_to_download_median_s']:.2f} s (target 10 s), max {max(samples):.2f} s")
    for k, v in breakdown.items():
        print(f"  {k:<40} {v['calls']:4d} calls, {v['total_s']:7.2f} s in all, median {v['median_s'] * 1000:7.1f} ms")
    print(f"  load average at the end: {', '.join(f'{v:.2f}' for v in result['load_average'])}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


if __name__ == "__main__":
    sys.exit(main())
