"""Benchmark: slider release to updated scene, measured in the browser.

A real dashboard (app.dashboard.Dashboard, the real core in its worker process)
and headless Debian chromium (playwright). In the page, one keyboard step on a
control is dispatched (a slider step is a slider release: Mantine fires its
change-end at once) and the time runs until the browser has applied the
published result: the scene and the status are sent in one ``server.atomic()``
batch, and a MutationObserver sees the status's result number change.

- redesign: one step of the position-period slider to a period not designed
  before (fresh design cache), so a family is designed and the mission re-flown;
- mission only: one step of the first segment's duration (design cached), so
  only the simulation runs.

Between samples the dashboard is left idle (its follow-up analyses done).
Also saves a screenshot of the dashboard to docs/dashboard.png (--screenshot).

Usage: python3 benchmarks/bench_dashboard.py [--repeats N] [--json PATH] [--screenshot PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ["MRTRACK_CACHE"] = tempfile.mkdtemp(prefix="mrtrack-bench-cache-")  # every period designed afresh

FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]

# Dispatch one keydown on `el` and resolve with the ms until #result changes.
STEP_JS = """async (el, key) => {
    const res = document.getElementById('result');
    const before = res.textContent;
    const t0 = performance.now();
    const done = new Promise(resolve => {
        const obs = new MutationObserver(() => {
            const r = document.getElementById('result');
            if (r && r.textContent !== before) { obs.disconnect(); resolve(performance.now() - t0); }
        });
        obs.observe(document.body, {subtree: true, childList: true, characterData: true});
    });
    el.dispatchEvent(new KeyboardEvent('keydown', {key: key, bubbles: true}));
    return await done;
}"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_idle(dash, quiet_s: float = 1.0, timeout: float = 60.0) -> None:
    """Until the dispatcher has been idle for quiet_s (the analyses of the last design done)."""
    deadline = time.monotonic() + timeout
    quiet_since = time.monotonic()
    while time.monotonic() < deadline:
        if dash.state.busy:
            quiet_since = time.monotonic()
        elif time.monotonic() - quiet_since > quiet_s:
            return
        time.sleep(0.05)
    raise TimeoutError("the dashboard did not go idle")


def row_input(page, label: str, selector: str):
    lab = page.locator("label", has_text=label).first
    return lab.locator("xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]").locator(selector).first


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    ap.add_argument("--screenshot", default=str(ROOT / "docs" / "dashboard.png"))
    args = ap.parse_args()

    from playwright.sync_api import sync_playwright

    from app.dashboard import Dashboard

    t_launch = time.perf_counter()
    dash = Dashboard(host="127.0.0.1", port=free_port(), export_dir=tempfile.mkdtemp(prefix="mrtrack-bench-"))
    try:
        dash.wait_published(timeout=120)
        startup_s = time.perf_counter() - t_launch
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=FLAGS)
            page = browser.new_context(viewport={"width": 1400, "height": 900}).new_page()
            t0 = time.perf_counter()
            page.goto(f"http://127.0.0.1:{dash.port}/")
            page.locator("#result").wait_for(timeout=30_000)
            page_s = time.perf_counter() - t0
            wait_idle(dash)
            if args.screenshot:
                dash.time_slider.value = 27.0  # the helicopter half-way up the ramp
                close = page.locator(".mantine-Notification-root button")  # viser's software-WebGL notice
                if close.count():
                    close.first.click()
                page.wait_for_timeout(1500)
                Path(args.screenshot).parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=args.screenshot)

            page.get_by_role("tab", name="Sensors").click()
            thumb = row_input(page, "position period [s]", "[role=slider]")
            redesign, server = [], {"redesign": [], "mission": [], "sim": []}
            for i in range(args.repeats):
                wait_idle(dash)
                redesign.append(thumb.evaluate(STEP_JS, "ArrowLeft"))
                assert dash.state.published.designed, "expected a redesign"
                server["redesign"].append(1000 * dash.state.published.elapsed_s)
                server["sim"].append(1000 * dash.state.published.run.simulate_s)

            page.get_by_role("tab", name="Mission").click()
            box = row_input(page, "duration [s]", "input:not([type=hidden])")
            mission = []
            for i in range(args.repeats):
                wait_idle(dash)
                mission.append(box.evaluate(STEP_JS, "ArrowUp"))
                assert not dash.state.published.designed, "expected the cached design"
                server["mission"].append(1000 * dash.state.published.elapsed_s)
                server["sim"].append(1000 * dash.state.published.run.simulate_s)
            browser.close()
    finally:
        dash.stop()

    result = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
        "startup_to_first_result_s": startup_s,
        "page_load_s": page_s,
        "redesign_ms": redesign,
        "mission_only_ms": mission,
        "server_request_to_publish_ms": server,
        "redesign_median_ms": statistics.median(redesign),
        "mission_only_median_ms": statistics.median(mission),
    }
    print(f"dashboard ({result['machine']}), {args.repeats} samples each, slider release to updated scene in the browser")
    print(f"  launch to paper-ramp designed and flown   {startup_s:7.2f} s")
    print(f"  page load to first scene                  {page_s:7.2f} s")
    print(f"  redesign + re-simulation (paper-ramp)     median {result['redesign_median_ms']:7.0f} ms, "
          f"max {max(redesign):7.0f} ms (target 1500 ms)")
    print(f"  mission-only change (simulation)          median {result['mission_only_median_ms']:7.0f} ms, "
          f"max {max(mission):7.0f} ms (target 500 ms)")
    print(f"  of which on the server (request to publish): redesign median "
          f"{statistics.median(server['redesign']):.0f} ms, mission-only {statistics.median(server['mission']):.0f} ms; "
          f"core simulate() alone median {statistics.median(server['sim']):.0f} ms")
    if args.screenshot:
        print(f"  screenshot: {args.screenshot}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
