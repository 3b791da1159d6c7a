import os
import shutil
import tempfile

import pytest

from core.threads import limit_blas_threads

limit_blas_threads()  # as the entry points do, before any test module loads numpy (core.threads)

# Design families are cached on disk by config hash: tests use a fresh cache of their own,
# so a stale family from another checkout can never stand in for a design. Set here, at import
# (before any test module imports core, and inherited by every child process a test starts),
# and removed with everything in it when the session ends.
MRTRACK_CACHE = tempfile.mkdtemp(prefix="mrtrack-test-cache-")
os.environ["MRTRACK_CACHE"] = MRTRACK_CACHE


def pytest_sessionfinish(session, exitstatus):
    # after every fixture's teardown (the servers and their workers stopped), also after --collect-only
    shutil.rmtree(MRTRACK_CACHE, ignore_errors=True)


@pytest.fixture(scope="session")
def browser():
    """The one Chromium of the run (a launch costs seconds; every module opens its own tabs in it). Here, not in
    tests/browser/, so that the image tests share it: playwright's sync API runs one instance per thread."""
    from playwright.sync_api import sync_playwright

    from tests.browser.pages import CHROMIUM, FLAGS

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
    tests: tests/test_app_hostile.py, tests/test_app_hostile_study.py)."""
    from tests.support.sessions import raw_session

    attacker, observer = raw_session(host), raw_session(host)
    yield attacker, observer
    attacker.close()
    observer.close()


@pytest.fixture(scope="module")
def dash(clients):
    """The attacker's session."""
    return clients[0].session
