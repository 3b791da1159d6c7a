"""The server's memory budget (app.guard.budget): one number, every bound derived from it, and each
visitor past a bound refused by name. The division is checked against its own arithmetic and the
cgroup files; the refusals against a real dashboard server driven by raw websocket clients."""

from __future__ import annotations

import dataclasses
import http.client

import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus

from app.guard.budget import MARGIN, MESSAGE_BYTES, MiB, budget_for, cgroup_limit_bytes
from core.errors import InputError
from tests.support.servers import running_dashboard, session_of, wait_until
from tests.support.viser_wire import RawClient


def test_the_budget_divides_the_container_and_nothing_is_left_out():
    """At the README's 2 GB with the cache on a tmpfs: the processes, the messages, the cache and every
    session's share with the workers' flights add up to the budget less its margin, and the longest flight
    with its twin fits in a share."""
    b = dataclasses.replace(budget_for(2048, 8, 1), cache_in_memory=True)
    total = b.fixed_bytes + (b.max_sessions + 2 * b.workers) * b.session_bytes
    assert total <= (1 - MARGIN) * b.total_bytes
    assert b.cache_bytes > 0 and b.messages_bytes == 64 * MESSAGE_BYTES + b.render_bytes
    assert 2 * b.flight_ticks * 354 <= b.session_bytes  # 354 bytes a tick, measured (core SimResult.nbytes)
    assert b.flight_ticks >= 3000 * 5  # the paper's ramp at the 0.01 s tick, five times over
    ample = budget_for(24_000, 8, 1)
    assert ample.flight_ticks == 200_000 and ample.session_bytes == 160 * MiB  # a big machine keeps core's limits


@pytest.mark.parametrize("mb, words", [
    (100, "--memory-budget = 100 MB is outside [256, 16777216] MB"),
    (float("nan"), "--memory-budget = nan MB is outside"),
    (1024, "leaves 0.0 MB per session for 8 sessions and 1 worker(s); the least is 8 MB: give at least"),
])
def test_a_budget_too_small_or_not_a_number_is_refused_by_name(mb, words):
    with pytest.raises(InputError) as exc:
        budget_for(mb, 8, 1)
    assert words in str(exc.value)


def test_the_cgroup_limit_is_read_from_v2_and_v1_and_no_limit_is_none(tmp_path):
    (tmp_path / "memory.max").write_text("2147483648\n")
    assert cgroup_limit_bytes(tmp_path) == 2**31
    (tmp_path / "memory.max").write_text("max\n")
    assert cgroup_limit_bytes(tmp_path) is None
    (tmp_path / "memory.max").unlink()
    (tmp_path / "memory").mkdir()
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    assert cgroup_limit_bytes(tmp_path) is None
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("1073741824\n")
    assert cgroup_limit_bytes(tmp_path) == 2**30


def test_serve_refuses_a_budget_too_small_in_one_line(capsys):
    from app.cli import main

    rc = main(["serve", "--memory-budget", "700", "--port", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "memory budget = 700 MB" in err[0], err


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    # one session and so 8 connections: the connection bound is reached with few clients
    yield from running_dashboard(tmp_path_factory.mktemp("exports"), max_sessions=1, memory_budget_mb=1800)


@pytest.mark.e2e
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


@pytest.mark.e2e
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


@pytest.mark.e2e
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


def test_the_docs_quote_the_division_the_code_makes():
    """docs/docker.md's start-up line and numbers, and docs/security.md's tick limit, are what budget_for gives
    for the README's container (2 GB, the cache on its /tmp tmpfs) and for 3 GB."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    docker = " ".join((root / "docs" / "docker.md").read_text().split())
    security = (root / "docs" / "security.md").read_text()
    two = dataclasses.replace(budget_for(2048, 8, 1), cache_in_memory=True, source="the cgroup limit")
    three = dataclasses.replace(budget_for(3072, 8, 1), cache_in_memory=True)
    assert f"mrtrack serve: {two.describe()}" in docker
    assert f"missions of up to {two.flight_ticks:,} base ticks ({two.flight_ticks // 100} s at the 0.01 s tick" in docker
    assert (f"`--memory 3g` gives 8 sessions of {three.session_bytes / MiB:.0f} MB (flights up to "
            f"{three.flight_ticks:,} ticks)") in docker
    assert f"{two.flight_ticks // 50} s at 0.02 s" in docker
    from core.flight.mission import builtin_mission

    ramp, helix = (builtin_mission(n).duration for n in ("paper-ramp", "paper-helix"))
    assert f"the built-in missions are {ramp:g} s and {helix:g} s" in docker
    assert f"{two.flight_ticks:,} at the README's 2 GB" in security
    assert f"({two.max_connections} by default)" in security
    from app.guard.budget import CACHE_SHARE

    assert f"{100 * CACHE_SHARE:g} % of the memory budget" in security
    assert f"({two.cache_bytes / MiB:.0f} MB at 2 GB)" in security
    with pytest.raises(InputError, match="give at least 1700 MB"):
        budget_for(1024, 8, 1)
    assert "(at least 1,700 MB for the defaults)" in docker


@pytest.mark.e2e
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
