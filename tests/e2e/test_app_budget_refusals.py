"""The server's memory budget (app.guard.budget) on a real dashboard server driven by raw websocket clients:
each visitor past a bound is refused by name, and the server serves on. The division itself is checked
against its own arithmetic and the cgroup files in tests/app/guard/test_app_budget.py."""

from __future__ import annotations

import http.client

import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus

from app.guard.budget import MESSAGE_BYTES
from tests.support.servers import running_dashboard, session_of, wait_until
from tests.support.viser_wire import RawClient

pytestmark = pytest.mark.e2e  # a real dashboard server and raw websocket clients


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    # one session and so 8 connections: the connection bound is reached with few clients
    yield from running_dashboard(tmp_path_factory.mktemp("exports"), max_sessions=1, memory_budget_mb=1800)


def test_a_message_past_the_limit_closes_its_connection_and_the_server_serves_on(host):
    """viser takes 50 MB messages; a browser's message is now at most 1 MB (the 49 MB route took a 2 GB
    container down with 30 connections): the sender's connection is closed with 1009, nothing else."""
    big = RawClient(host.port, viewer=False)
    big.ws.send(b"\x00" * (2 * MESSAGE_BYTES))
    with pytest.raises(ConnectionClosed) as exc:
        for _ in range(1000):  # what the server sent before it read the message, then the close
            big.ws.recv(timeout=10)
    assert exc.value.rcvd is not None and exc.value.rcvd.code == 1009  # message too big
    client, sess = session_of(host, lambda: RawClient(host.port))  # the server still serves a session
    assert sess.state.published is not None
    client.close()


def test_a_connection_past_the_budget_gets_a_503_that_says_why(host):
    clients = []
    try:
        for _ in range(host.budget.max_connections):
            clients.append(RawClient(host.port, viewer=False))
        wait_until(lambda: len(host.server._websock_server._live_connections) >= host.budget.max_connections, 10,
                   "the connections open")
        with pytest.raises(InvalidStatus) as exc:
            RawClient(host.port, viewer=False)
        assert exc.value.response.status_code == 503
        assert b"the server is full" in exc.value.response.body and b"memory budget" in exc.value.response.body
        page = http.client.HTTPConnection("127.0.0.1", host.port, timeout=10)  # the page itself still loads
        page.request("GET", "/")
        assert page.getresponse().status == 200
    finally:
        for c in clients:
            c.close()


def test_a_flight_past_the_sessions_share_is_refused_naming_the_limit_and_the_budget(host):
    from tests.support.sessions import longest_session_file, upload_session

    wait_until(lambda: len(host.server._websock_server._live_connections) == 0, 20, "earlier connections closed")
    client, sess = session_of(host, lambda: RawClient(host.port))
    client.pump(0.5)
    n = len(client.messages)
    rid = sess.state.request_id
    assert host.budget.flight_ticks < 180_000
    upload_session(client, longest_session_file())  # 180,000 ticks: past the 1.8 GB budget's share
    wait_until(lambda: client.pump(0.1) is not None and client.notifications(n), 20, "a notification",
               lambda: f"; error {sess.state.last_error}; messages {[m.get('type') for m in client.messages[n:]][:40]}")
    text = " ".join(client.notifications(n))
    assert f"180000 ticks: the limit is {host.budget.flight_ticks} ticks" in text, text
    assert "memory budget" in text
    assert sess.state.request_id == rid  # nothing was asked of the workers
    client.close()


def test_a_render_reply_past_the_message_limit_is_taken_while_the_server_waits_for_it(host):
    """The one message larger than 1 MB a browser sends is the render of the 3-D export: while the server
    waits for it, that connection may send up to the render limit; the PNG (noise, 2.8 MB) is exported
    and the connection stays open, and after it the 1 MB limit holds again."""
    import numpy as np

    from app.view.files import png_bytes
    from tests.support.sessions import render_request

    wait_until(lambda: len(host.server._websock_server._live_connections) == 0, 20, "earlier connections closed")
    client, sess = session_of(host, lambda: RawClient(host.port))
    client.pump(0.5)
    payload = png_bytes(np.random.default_rng(0).integers(0, 256, (720, 1280, 4), dtype=np.uint8))
    assert len(payload) > 2 * MESSAGE_BYTES
    before = set(sess.export_dir.glob("*-3d.png")) if sess.export_dir.exists() else set()
    n = len(client.messages)
    client.send("GuiUpdateMessage", uuid=client.uuid_of("GuiButtonMessage", "3-D view (PNG)"), updates={"value": True})
    req = render_request(client, n)
    assert (req["width"], req["height"]) == (1280, 720)
    client.send("GetRenderResponseMessage", payload=payload, render_uuid=req["render_uuid"])
    wait_until(lambda: client.pump(0.1) is not None and set(sess.export_dir.glob("*-3d.png")) - before, 60,
               "the exported PNG")
    client.send("GetRenderResponseMessage", payload=payload, render_uuid="nobody-asked")  # no render awaited now
    with pytest.raises(ConnectionClosed) as exc:
        for _ in range(10_000):
            client.ws.recv(timeout=10)
    assert exc.value.rcvd is not None and exc.value.rcvd.code == 1009
