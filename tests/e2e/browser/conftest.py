"""The browser tests' fixtures: one headless Debian Chromium (driven by Python playwright) for the whole
run, and per module a real dashboard server, one tab on it and that tab's session.

Every test here is marked ``browser`` and ``e2e`` (the quick loop, ``-m "not e2e and not slow"``,
leaves them out), and skipped, saying why, where playwright or /usr/bin/chromium is missing.

The one Chromium of the run is tests/e2e/conftest.py's ``browser`` (the image tests drive it too).
``host`` is the default server (app.server.dashboard.Dashboard with running_dashboard's options); a module
that needs other options (a session cap, the start study precomputed) defines its own ``host``, and
``page`` and ``dash`` are then on that one. The helpers the modules share are in tests/e2e/browser/pages.py.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.e2e.browser.pages import CHROMIUM, open_page
from tests.support.servers import running_dashboard

HERE = Path(__file__).resolve().parent


def _missing() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (python3 -m pip install -e '.[test]')"
    if not os.path.exists(CHROMIUM):
        return "Debian chromium is not installed (apt-get install chromium)"
    return None


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    # (this hook sees the whole session's items: only this folder's are marked)
    ours = [item for item in items if HERE in Path(item.path).resolve().parents]
    missing = _missing() if ours else None
    for item in ours:
        item.add_marker(pytest.mark.browser)
        item.add_marker(pytest.mark.e2e)
        if missing:
            item.add_marker(pytest.mark.skip(reason=missing))


@pytest.fixture(scope="module", autouse=True)
def _tabs_closed_after_each_module(browser):
    """Every tab a module opened is closed when the module ends (as when each module had its own browser):
    a tab left open would keep rendering in software WebGL under the next modules' timings."""
    yield
    for context in list(browser.contexts):
        context.close()


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """The dashboard server (app.server.dashboard.Dashboard)."""
    yield from running_dashboard(tmp_path_factory.mktemp("exports"))


@pytest.fixture(scope="module")
def page(host, browser):
    """One browser tab shared by the module's tests (a page load costs seconds in software WebGL)."""
    p = open_page(browser, host)
    yield p
    p.context.close()


@pytest.fixture(scope="module")
def dash(page):
    """The session of the module's page (app.session.session.Session)."""
    return page.mrtrack_session
