"""Sessions in a real browser: beyond the cap a tab gets the busy page and joins by itself when
a session frees; an idle tab's session is freed with a note. (Two tabs not seeing each other's
changes: tests/e2e/browser/test_dashboard.py::test_two_browsers_are_two_sessions.)"""

from __future__ import annotations

import pytest

# browser: tests/e2e/browser/conftest.py's fixture; host: this module's own (one session at a time)
from tests.e2e.browser.pages import VIEWPORT, open_page
from tests.support.servers import running_dashboard, wait_until


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """One session at a time, freed after 30 s without use (a page in software WebGL may take over 10 s to
    connect while another renders: a shorter limit could free the first tab before the second's busy page)."""
    yield from running_dashboard(tmp_path_factory.mktemp("exports"), max_sessions=1, idle_timeout_s=30.0)


def test_the_busy_page_then_the_freed_slot_then_the_idle_note(host, browser):
    a = open_page(browser, host)
    b = browser.new_context(viewport=VIEWPORT).new_page()
    try:
        # a is in use while b waits (what its browser's camera moves record): its idle limit must not
        # free the slot under the busy page's checks when the pages load slowly
        a.mrtrack_session.touch()
        b.goto(f"http://127.0.0.1:{host.port}/")
        b.get_by_text("mrtrack is busy").first.wait_for(timeout=40_000)
        a.mrtrack_session.touch()
        assert "the only session is in use" in b.inner_text("body")
        assert b.locator("#h2norm").count() == 0 and len(host.live_sessions()) == 1
        first = a.mrtrack_session
        a.context.close()  # the tab closes: its session frees, the waiting tab takes the slot
        b.locator("#h2norm").wait_for(timeout=30_000)
        assert "mrtrack is busy" not in b.inner_text("body")
        wait_until(lambda: first.closed, 10.0, "the closed tab's session freed")
        (sb,) = host.live_sessions()
        assert sb is not first and sb.wait_published(timeout=60).settings == host.start_settings
        # left alone for the idle limit (no edit, no camera move): freed, with a note saying so
        b.get_by_text("Session closed").first.wait_for(timeout=60_000)
        text = b.inner_text("body")
        assert "without use" in text and "Reload the page" in text
        assert b.locator("#h2norm").count() == 0 and sb.closed and host.live_sessions() == []
        b.reload()  # a reload is a new session
        b.locator("#h2norm").wait_for(timeout=30_000)
        assert len(host.live_sessions()) == 1
    finally:
        b.context.close()
