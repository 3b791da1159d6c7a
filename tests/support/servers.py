"""A real dashboard server for the tests that talk to one (raw websocket or browser)."""

from __future__ import annotations

import socket
import time
from typing import Iterator


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def running_dashboard(export_dir, **options) -> Iterator:
    """A started app.server.dashboard.Dashboard with its start mission designed (the cache every session
    starts from); stopped afterwards. ``options``: max_sessions, idle_timeout_s, workers,
    precompute_study (default False here), ..."""
    from app.server.dashboard import Dashboard

    # the start study (15 s of the study worker) only where a test asks for it: elsewhere it would queue
    # the tests' own studies behind it and load the machine under their timings
    options.setdefault("precompute_study", False)
    d = Dashboard(host="127.0.0.1", port=free_port(), export_dir=export_dir, **options)
    try:
        d.wait_ready(timeout=90)
        yield d
    finally:
        d.stop()


def session_of(host, connect, timeout: float = 60.0):
    """``connect()`` (opens a browser tab or a raw client, returns it), then the new session it got,
    with its first result published: (what connect returned, session)."""
    before = tuple(s.client.client_id for s in host.live_sessions())
    opened = connect()
    session = host.wait_session(exclude=before, timeout=timeout)
    session.wait_published(timeout=timeout)
    return opened, session


def wait_until(cond, timeout: float, what: str, detail=lambda: ""):
    """Poll ``cond`` every 50 ms until it returns something true (returned); AssertionError naming
    ``what`` (and ``detail()``) after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"not within {timeout} s: {what}{detail()}")


def raw_client_session(export_dir) -> Iterator:
    """A started dashboard (:func:`running_dashboard`) and one raw websocket client (tests.support.viser_wire.RawClient)
    whose session has its first result, as ``client.session``; closed and stopped afterwards."""
    from tests.support.viser_wire import RawClient

    for host in running_dashboard(export_dir):
        client, session = session_of(host, lambda host=host: RawClient(host.port))
        client.session = session
        client.pump(1.0)
        try:
            yield client
        finally:
            client.close()
