"""A first run in a real browser: a dashboard started on a fresh cache folder ($MRTRACK_CACHE: nothing
compiled, no family designed), as a new user's first ``mrtrack serve`` is. Before the first result the
page says what it compiles and how far it is, and shows the mission framed (its reference path drawn and
in view) instead of a close-up of the helicopter; once the first result is there, the numbers of the first
view and of the GPS-period study each say whether they were flown with sensor noise.

The cache folder holds the record of an earlier cold compile on this machine (app.runtime.warm.TIMES_FILE,
as a first run after an upgrade finds it), of 100 s a step: the line's "of about" must come from it.
"""

from __future__ import annotations

import json
import os
import re
import time

import numpy as np
import pytest

from app.runtime.warm import STEPS, TIMES_FILE
from tests.e2e.browser.pages import VIEWPORT
from tests.support.servers import free_port, wait_until

RECORD_S = 100.0  # each recorded step's seconds: an estimate no real step comes near
LINE = re.compile(r"working: (?P<what>[a-z ,-]+), first run only: (?P<s>\d+) s of about (?P<about>\d+) "
                  r"\(step (?P<step>\d) of (?P<n>\d)\)")


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """A dashboard whose workers start on an empty cache folder (with the record of an earlier cold compile),
    the start study precomputed as a user's ``mrtrack serve`` does; not waited for."""
    from app.server.dashboard import Dashboard

    cache = tmp_path_factory.mktemp("cold-cache")
    (cache / TIMES_FILE).write_text(json.dumps({"steps_s": [RECORD_S] * len(STEPS)}))
    before = os.environ["MRTRACK_CACHE"]
    os.environ["MRTRACK_CACHE"] = str(cache)  # read by the worker processes the dashboard spawns now
    try:
        d = Dashboard(host="127.0.0.1", port=free_port(), export_dir=tmp_path_factory.mktemp("exports"),
                      precompute_study=True)
    finally:
        os.environ["MRTRACK_CACHE"] = before
    try:
        yield d
    finally:
        d.stop()


def seen(client, points) -> np.ndarray:
    """Normalized image coordinates of ``points`` (view frame) through the camera ``client``'s browser has."""
    from app.view.scene import project

    cam = client.camera
    return project(points, cam.position, cam.look_at, cam.fov, cam.aspect)


def in_free_view(uv: np.ndarray) -> bool:
    """Inside the window, left of the GUI panel."""
    from app.view.scene import PANEL_PX

    free_x = 1.0 - 2.0 * PANEL_PX / VIEWPORT["width"]
    return bool(np.all(np.isfinite(uv)) and np.all(uv[:, 0] >= -1) and np.all(uv[:, 0] <= free_x)
                and np.all(np.abs(uv[:, 1]) <= 1))


def reference_pixels(page) -> int:
    """Pixels of the screenshot in the reference path's colour, left of the GUI panel and above viser's gizmo."""
    import io

    import matplotlib.image as mpimg

    from core import style

    img = (mpimg.imread(io.BytesIO(page.screenshot()), format="png")[..., :3] * 255).astype(int)
    mask = np.all(np.abs(img - np.array(style.RGB["reference"])) < 12, axis=-1)
    mask[:, VIEWPORT["width"] - 420:] = False
    mask[-80:, :70] = False
    legend = page.locator("#legend3d").bounding_box()
    if legend:
        mask[max(0, int(legend["y"]) - 2): int(legend["y"] + legend["height"]) + 2,
             max(0, int(legend["x"]) - 2): int(legend["x"] + legend["width"]) + 2] = False
    return int(mask.sum())


@pytest.fixture(scope="module")
def cold_page(host, browser):
    """A tab opened at once on the starting dashboard, and what it showed until its first result: the busy
    line's texts (with the page's result marker absent), and the framing checks made meanwhile."""
    from app.view.view_geometry import mission_path, to_view

    page = browser.new_context(viewport=VIEWPORT).new_page()
    page.goto(f"http://127.0.0.1:{host.port}/")
    page.locator("#busy").first.wait_for(timeout=60_000)
    session = host.wait_session(timeout=60)
    client = session.client
    ref = to_view(mission_path(host.start_settings.mission)[1])
    lines, framed, pixels = [], [], []
    up, checks = time.monotonic(), [2.0, 4.0, 6.0]  # s after the page came up: the view framed, and drawn so
    while not page.locator("#h2norm").count():
        assert time.monotonic() - up < 600, "no first result within 10 minutes"
        busy = page.locator("#busy").first.inner_text()
        if session.state.published is None:  # before the first result only
            lines.append(busy)
            if checks and time.monotonic() - up >= checks[0]:
                checks.pop(0)
                framed.append(in_free_view(seen(client, ref)))
                pixels.append(reference_pixels(page))
        page.wait_for_timeout(200)
    page.mrtrack_session = session
    yield page, lines, framed, pixels
    page.context.close()


def test_a_first_run_says_what_it_compiles_and_how_far_it_is_before_the_first_result(host, cold_page):
    page, lines, _framed, _pixels = cold_page
    shown = [m for m in (LINE.search(t) for t in lines) if m]
    assert shown, f"no progress line before the first result; the busy line showed {sorted(set(lines))[:8]}"
    steps = [int(m["step"]) for m in shown]
    assert steps == sorted(steps) and all(int(m["n"]) == len(STEPS) for m in shown)
    for m in shown:
        k, s, about = int(m["step"]), int(m["s"]), int(m["about"])
        assert m["what"] == STEPS[k - 1]
        # from the record: the current step's 100 s less what it ran (never below 0), then 100 s a step left;
        # plus the steps done in their own time, which the seconds so far hold
        left = RECORD_S * (len(STEPS) - k)
        assert left <= about <= s + left + RECORD_S + 1, m.group(0)
    assert len({m["s"] for m in shown}) > 1, "the seconds were not updated while it ran"
    # the first result ends it: the busy line is the session's own again
    wait_until(lambda: "first run only" not in page.locator("#busy").first.inner_text(), 30.0, "the line gone")
    assert not host.dispatcher.warm_ups.text()


def test_before_its_first_flight_the_mission_is_framed_not_the_helicopter(cold_page):
    _page, _lines, framed, pixels = cold_page
    assert len(framed) == 3, "the first result came within 6 s: no first run (was the cache folder fresh?)"
    assert all(framed), framed  # the reference path's points inside the view, left of the panel
    assert max(pixels) > 300, pixels  # and drawn there: the reference line on screen


def test_the_first_view_and_the_study_say_whether_they_flew_with_noise(host, cold_page):
    page = cold_page[0]
    dash = page.mrtrack_session
    assert not dash.state.published.settings.noise
    state = page.locator("#noise-state").first
    state.wait_for(timeout=10_000)
    assert state.inner_text() == "noise-free"
    # the status block holds it next to the tracking numbers
    assert "noise-free" in page.locator("#status").locator("xpath=..").first.inner_text()
    from app.session.gps_study import START_STUDY_SEEDS, study_request

    request = study_request(host.start_settings, START_STUDY_SEEDS)
    wait_until(lambda: host.study_cache.get(request) is not None, 300.0, "the start study cached")
    page.get_by_role("tab", name=re.compile("^GPS")).first.click()  # the GPS-period study's tab
    note = page.locator("#study-noise").first
    note.wait_for(timeout=20_000)
    assert note.inner_text() == f"with sensor noise, {START_STUDY_SEEDS} seeds"
