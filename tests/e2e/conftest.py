"""The end-to-end tests' fixtures: a real dashboard server with a browser or a raw websocket client, an
installed venv, a Docker image.

Every test in this folder is marked ``e2e`` here (the quick loop, ``-m "not e2e and not slow"``, leaves
them out), and no test outside it starts a real server for a client (tests/project/test_layout.py checks
both). The one Chromium of the run is ``browser`` (the browser tests in browser/ and the image tests in
test_docker.py drive it); the browser tests' own servers and tabs are in browser/conftest.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    # (this hook sees the whole session's items: only this folder's are marked)
    for item in items:
        if HERE in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.e2e)


@pytest.fixture(scope="session")
def browser():
    """The one Chromium of the run (a launch costs seconds; every module opens its own tabs in it). Here, not in
    browser/, so that the image tests share it: playwright's sync API runs one instance per thread."""
    from playwright.sync_api import sync_playwright

    from tests.e2e.browser.pages import CHROMIUM, FLAGS

    pw = sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            yield b
        finally:
            b.close()
    finally:
        pw.stop()


@pytest.fixture(scope="module")
def raw_client(tmp_path_factory):
    """A dashboard of the test module's own and a raw websocket client with its session
    (tests.support.servers.raw_client_session): the client's ``session`` is the server side."""
    from tests.support.servers import raw_client_session

    yield from raw_client_session(tmp_path_factory.mktemp("exports"))


@pytest.fixture(scope="module")
def clients(host):
    """An attacker and an observer: two viewers, two sessions, on the module's ``host`` dashboard (the hostile
    tests: tests/e2e/test_app_hostile.py, tests/e2e/test_app_hostile_study.py)."""
    from tests.support.sessions import raw_session

    attacker, observer = raw_session(host), raw_session(host)
    yield attacker, observer
    attacker.close()
    observer.close()


@pytest.fixture(scope="module")
def dash(clients):
    """The attacker's session."""
    return clients[0].session
