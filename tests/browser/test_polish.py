"""Dashboard correctness and polish (issue 16) in a real browser: headless Debian chromium, a real server.

One server and one browser for the module, as tests/browser/test_dashboard.py (whose helpers these tests
reuse); the tests run in file order and each leaves the dashboard in a valid state for the next.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from tests.browser.test_dashboard import (VIEWPORT, browser, by_label, choose, input_of, label_of,  # noqa: F401
                                          open_page, set_number, shown_norm, tab)
from tests.servers import running_dashboard, wait_until


@pytest.fixture(scope="module")
def dash(tmp_path_factory):
    yield from running_dashboard(tmp_path_factory.mktemp("exports"))


@pytest.fixture(scope="module")
def page(dash, browser):  # noqa: F811
    p = open_page(browser, dash)
    yield p
    p.context.close()


def box_value(page, label: str) -> float:
    return float(input_of(page, label).input_value())


def wait_box(page, label: str, value: float, timeout: float = 10.0) -> None:
    wait_until(lambda: abs(box_value(page, label) - value) < 1e-9, timeout, f"the {label} box shows {value}",
               lambda: f" (shows {input_of(page, label).input_value()!r})")


def notification(page, pattern: str):
    note = page.get_by_text(re.compile(pattern)).first
    note.wait_for(timeout=15_000)
    return note.inner_text()


def close_notifications(page) -> None:
    for b in page.locator(".mantine-Notification-closeButton, .mantine-Notifications-root button").all():
        try:
            b.click(timeout=500)
        except Exception:
            pass


# -- item 1: one range table ---------------------------------------------------------------------
def test_every_control_range_is_the_server_limit(dash):
    from app.state import LIMITS, NOISE_FIELDS

    base = dash.state.requested.design.base_period
    lo, hi = LIMITS["position_ticks"]
    assert (dash.pos_period.min, dash.pos_period.max) == pytest.approx((lo * base, hi * base))
    for key, h in dash.seg_fields.items():
        assert (h.min, h.max) == LIMITS[key], key
    assert (dash.design_speed.min, dash.design_speed.max) == LIMITS["speed"]
    for (label, _), h in zip(NOISE_FIELDS, dash.noise_fields):
        assert (h.min, h.max) == LIMITS[label]
    assert (dash.seed.min, dash.seed.max) == LIMITS["seed"]
    assert (dash.render_w.min, dash.render_w.max) == LIMITS["png_px"] == (dash.render_h.min, dash.render_h.max)


def test_gps_period_above_the_maximum_is_refused_not_clamped(dash, page):
    tab(page, "Sensors")
    accepted = dash.state.requested.design.position_period
    rid = dash.state.request_id
    set_number(page, "position period [s]", 2.0)  # the reproduction: 2 s, Enter, then click elsewhere
    text = notification(page, r"position period \[s\] = 2(\.0)? is outside the offered range")
    assert "[0.02, 1]" in text
    wait_box(page, "position period [s]", accepted)  # back to the last accepted value
    page.locator("body").click(position={"x": 200, "y": 400})  # blur: the box must not send a clamped 1.0
    time.sleep(1.0)
    assert dash.state.request_id == rid and dash.state.requested.design.position_period == accepted
    assert f"every {accepted:g} s" in page.inner_text("body")
    set_number(page, "position period [s]", 1.0)  # the slider's maximum is accepted
    wait_until(lambda: dash.state.requested.design.position_period == 1.0, 5.0, "1 s recorded")
    pub = dash.wait_published(timeout=90)
    assert pub.settings.design.position_period == 1.0
    set_number(page, "position period [s]", 0.4)
    dash.wait_published(dash.state.request_id, timeout=60)
    close_notifications(page)


# -- item 2: a refused edit reverts, everywhere, and blocks nothing -------------------------------
def test_refused_edit_reverts_in_every_browser_and_blocks_nothing(dash, browser, page):  # noqa: F811
    other = open_page(browser, dash)
    try:
        tab(page, "Mission")
        tab(other, "Mission")
        pub = dash.state.published
        set_number(page, "flight-path angle [deg]", 55)  # the design range is -50..50 deg
        text = notification(page, "outside the designed range")
        assert "segment 1: flight-path angle 55 deg is outside the designed range -50..50 deg" in text
        assert "gamma_deg" not in text
        for p in (page, other):
            wait_box(p, "flight-path angle [deg]", 0.0)
        assert dash.state.requested.mission == pub.settings.mission  # never recorded
        assert "| 55 |" not in page.inner_text("body")
        # a valid edit of another field goes through at once
        tab(page, "Sensors")
        set_number(page, "position period [s]", 0.2)
        pub2 = wait_until(lambda: (p := dash.state.published) is not pub and p.settings.design.position_period == 0.2
                          and p, 60.0, "the 0.2 s design published")
        assert pub2.settings.mission == pub.settings.mission
        page.get_by_text("position every 0.2 s").first.wait_for(timeout=10_000)
        assert dash.state.last_error is None or "0.2" not in dash.state.last_error
        # a reload shows the accepted values, not the refused one
        other.reload()
        other.locator("#h2norm").wait_for(timeout=20_000)
        tab(other, "Mission")
        wait_box(other, "flight-path angle [deg]", 0.0)
    finally:
        other.context.close()


def test_worker_refusal_reverts_the_request(dash):
    """A request the worker refuses (here: a mission whose flight the design cannot fly, sent past the
    GUI's own check) returns the request and the controls to the last accepted settings."""
    import dataclasses
    import math

    from core.mission import Segment

    pub = dash.wait_published(timeout=60)
    bad = dataclasses.replace(pub.settings.mission, segments=(Segment("line", 5.0, 1.0, gamma=math.radians(70)),))
    rid = dash.state.request(dataclasses.replace(pub.settings, mission=bad))
    wait_until(lambda: dash.state.requested == pub.settings, 30.0, "the request reverted",
               lambda: f" (last error {dash.state.last_error!r})")
    assert dash.state.request_id == rid and dash.state.published is pub
    assert "segment 1: flight-path angle 70 deg" in dash.state.last_error
    assert dash.seg_fields["gamma_deg"].value == 0.0 and "(5 s)" not in dash.segments_md.content
