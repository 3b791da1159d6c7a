"""Screenshots of the dashboard's 3-D view (camera framing, grid, legend) and the README's picture.

    python3 docs/polish/make_screenshots.py docs/polish after [--readme docs/dashboard.png]

Starts a real dashboard and headless Debian chromium (tests/e2e/browser's flags), takes paper-ramp at its
first result and paper-helix after switching to it (the "before" pictures were taken at commit a797a3b,
before the dashboard polish; the helix was then off screen), and with --readme the README's picture: paper-ramp
with sensor noise, the single-rate run shown beside the multi-rate one, and the Compare tab's metrics
of both (what the slow GPS costs).

Every picture is taken once the page shows what it is a picture of, read from the page (no sleep): the
|p_E|(t) strip over the run's span and the scene drawn with the run's paths through the server's camera
(tests/e2e/browser/capture.py). Beside each PNG, ``<stem>.capture.json`` records what the page showed when
it was taken (the strip's x range and labels, the run's span, the picture's sha256);
tests/project/test_pictures.py checks the records against the pictures and the missions.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))


def close_notes(page, timeout: float = 10.0) -> None:
    """Every notification closed (software WebGL's warning would cover the legend): their close buttons
    clicked until the page shows none (at most ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    notes = page.locator(".mantine-Notification-root")
    while notes.count() and time.monotonic() < deadline:
        for button in notes.locator("button").all():
            try:
                button.click(timeout=1000)
            except Exception:  # closed meanwhile
                pass
        page.wait_for_timeout(100)  # the page's next state, polled


def main() -> None:
    from playwright.sync_api import sync_playwright

    from tests.e2e.browser.capture import capture
    from tests.e2e.browser.pages import CHROMIUM, FLAGS, VIEWPORT, choose, label_of, open_folder, tab
    from tests.support.servers import running_dashboard

    out, tag = Path(sys.argv[1]), sys.argv[2]
    readme = Path(sys.argv[sys.argv.index("--readme") + 1]) if "--readme" in sys.argv else None
    out.mkdir(parents=True, exist_ok=True)
    gen = running_dashboard(tempfile.mkdtemp())
    host = next(gen)
    try:
        with sync_playwright() as pw:
            b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = b.new_context(viewport=VIEWPORT).new_page()
            page.goto(f"http://127.0.0.1:{host.port}/")
            page.locator("#h2norm").wait_for(timeout=30_000)
            dash = host.wait_session()  # each tab is its own session
            dash.wait_published(timeout=120)
            close_notes(page)
            capture(page, dash, out / f"{tag}-paper-ramp.png")
            rid = dash.state.request_id
            choose(page, "built-in mission", "paper-helix")
            dash.wait_published(rid + 1, timeout=120)
            close_notes(page)
            capture(page, dash, out / f"{tag}-paper-helix.png")
            page.context.close()
            if readme is not None:
                before = [s.client.client_id for s in host.live_sessions()]
                big = b.new_context(viewport={"width": 1400, "height": 900}).new_page()
                big.goto(f"http://127.0.0.1:{host.port}/")
                big.locator("#h2norm").wait_for(timeout=30_000)
                dash = host.wait_session(exclude=before)  # a new session: on paper-ramp
                dash.wait_published(timeout=120)
                tab(big, "Sensors")
                rid = dash.state.request_id
                label_of(big, "sensor noise").click()
                dash.wait_published(rid + 1, timeout=180)
                open_folder(big, "Playback")  # (it starts closed)
                if not dash.playback.show_single.value:  # the single-rate run beside the multi-rate one
                    rid = dash.state.request_id
                    label_of(big, "single-rate run").click()
                    dash.wait_published(rid + 1, timeout=180)
                assert dash.state.published.single_run is not None and dash.state.published.settings.noise
                tab(big, "Compare")
                big.locator("th", has_text="single-rate").first.wait_for(timeout=10_000)  # the metrics of both
                big.get_by_role("button", name="fit view").click()
                close_notes(big)
                capture(big, dash, readme)
            b.close()
    finally:
        try:
            next(gen)
        except StopIteration:
            pass


if __name__ == "__main__":
    main()
