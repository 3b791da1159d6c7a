"""Stored XSS through user strings, in a real browser: the mission name of an uploaded TOML file
and an error message that quotes the file's input must show as text, and no
script in them may run (viser renders HTML inside Markdown)."""

from __future__ import annotations

import re

# browser, host: tests/e2e/browser/conftest.py's fixtures (this module opens its own tabs, which record dialogs)
from tests.e2e.browser.pages import open_page
from tests.support.servers import wait_until

PAYLOAD = '<img src=x onerror="window.__xss=1"><iframe srcdoc="<script>parent.__xss=2</script>"></iframe>**b**'
MISSION = (f"name = '{PAYLOAD}'\ndesign_speed = 1.0\n[[segment]]\nkind = \"line\"\nduration = 6.0\n"
           "speed = 1.0\n").encode()
BAD_KEY = f"'{PAYLOAD}' = 1\n[[segment]]\nkind = \"line\"\nduration = 6.0\nspeed = 1.0\n".encode()


def assert_no_script_ran(page, dialogs) -> None:
    assert page.evaluate("window.__xss === undefined")
    assert page.locator("iframe").count() == 0
    assert page.locator("img[src='x']").count() == 0
    assert dialogs == []


def test_an_uploaded_mission_name_shows_as_text_and_runs_nothing(host, browser):
    dialogs: list[str] = []
    page = open_page(browser, host, dialogs)
    dash = page.mrtrack_session
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": "x.toml", "mimeType": "text/plain", "buffer": MISSION}])
    wait_until(lambda: dash.state.requested.mission.name == PAYLOAD, 20.0, "the uploaded mission requested",
               lambda: f" (last error {dash.state.last_error!r})")
    pub = dash.wait_published(timeout=60)
    assert pub.settings.mission.name == PAYLOAD, dash.state.last_error
    # the status line and the segment table show the name, character for character
    page.get_by_text(PAYLOAD, exact=False).first.wait_for(timeout=20_000)
    # deliberate: time for an onerror / iframe script to have run (what is checked is that none does)
    page.wait_for_timeout(500)
    assert_no_script_ran(page, dialogs)
    assert "**b**" in page.inner_text("body")  # not turned into bold either
    # a later visitor is another session: the name never reaches it (and no script runs there)
    later: list[str] = []
    other = open_page(browser, host, later)
    assert other.mrtrack_session.state.published.settings.mission.name == "paper-ramp"
    other.wait_for_timeout(500)  # deliberate, as above: time for a script to have run
    assert PAYLOAD not in other.inner_text("body")
    assert_no_script_ran(other, later)
    other.context.close()
    page.context.close()


def test_an_error_that_quotes_the_input_shows_as_text(host, browser):
    dialogs: list[str] = []
    page = open_page(browser, host, dialogs)
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": "<b>bad</b>.toml", "mimeType": "text/plain", "buffer": BAD_KEY}])
    note = page.get_by_text(re.compile("unknown key")).first
    note.wait_for(timeout=20_000)
    assert PAYLOAD in note.inner_text()
    page.wait_for_timeout(500)  # deliberate: time for a script in the message to have run (none may)
    assert_no_script_ran(page, dialogs)
    page.context.close()
