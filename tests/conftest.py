"""The fixtures of every test: a fresh design cache for the session, one BLAS thread. The fixtures of one
folder only are in that folder's conftest.py (tests/e2e/conftest.py: the Chromium and the raw websocket
clients of the end-to-end tests; tests/e2e/browser/conftest.py: the browser tests' servers and tabs)."""

import os
import shutil
import tempfile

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
