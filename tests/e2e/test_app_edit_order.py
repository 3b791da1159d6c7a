"""A browser's edits against viser's threads: each runs on the value its browser sent, in the order the
values arrived, whatever write-back of an earlier edit is under way (app.session.Session.edit)."""

from __future__ import annotations

import time

import pytest

from tests.support.servers import wait_until

pytestmark = pytest.mark.e2e  # a real dashboard server and a raw websocket client


@pytest.fixture(scope="module")
def client(raw_client):
    return raw_client


def _ramp(client) -> None:
    dash = client.session
    if dash.state.requested.mission.name != "paper-ramp":
        client.choose("built-in mission", "paper-ramp")
        wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 20, "paper-ramp taken")
    client.pump(0.3)


def test_a_second_choice_sent_while_the_first_is_written_back_is_taken(client, monkeypatch):
    """Two choices in one dropdown in quick succession. viser sets the control to the browser's value when
    the message arrives and runs its callback later, on a thread of its own: the server's write-back of
    the first choice (its sync of every control) must not overwrite the second before that callback reads
    it. Slowed here so that the write-back falls between the second's arrival and its callback."""
    import time

    from app.session import mission_panel

    dash = client.session
    if dash.state.requested.mission.name != "paper-ramp":
        client.choose("built-in mission", "paper-ramp")
        wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 20, "paper-ramp taken")
    client.pump(0.3)
    choose, fields, marks = dash.mission._choose_mission, mission_panel.segment_fields, {}

    def late_choice():  # the callback reads the dropdown 0.5 s after its value arrived
        time.sleep(0.5)
        choose()

    def slow_fields(*args):  # the write-back: 0.3 s from its start to the dropdown's write
        marks.setdefault("sync", time.monotonic())
        time.sleep(0.3)
        return fields(*args)

    monkeypatch.setattr(dash.mission, "_choose_mission", late_choice)
    monkeypatch.setattr(mission_panel, "segment_fields", slow_fields)
    client.choose("built-in mission", "paper-helix")
    wait_until(lambda: "sync" in marks, 20, "the write-back of paper-helix under way")
    client.choose("built-in mission", "paper-ramp")  # arrives before the write-back's dropdown write
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 20, "the second choice taken",
               lambda: f" (requested: {dash.state.requested.mission.name}, dropdown: {dash.mission.builtin.value})")
    with dash.order.lock:  # its edit, and its write-back, done
        assert dash.mission.builtin.value == "paper-ramp"
    client.pump(0.3)


def test_edits_run_in_the_order_their_values_arrived(client, monkeypatch):
    """A mission chosen, then its first segment's kind set. The mission's callback thread is held back 0.3 s
    (viser's thread pool, wrapped here), so the kind's callback reaches the session first: it must wait
    for the mission's, which came first, and then edit that mission (run the other way round, the
    kind would edit the old mission and be lost when the new one is taken)."""
    dash = client.session
    _ramp(client)
    executor = dash.client.gui._thread_executor
    submit, dropdown = executor.submit, dash.mission.builtin

    def late_submit(fn, *args, **kwargs):  # the dropdown's callbacks start 0.3 s late
        if args and getattr(args[0], "target", None) is dropdown:
            inner = fn
            fn = lambda *a, **k: (time.sleep(0.3), inner(*a, **k))[1]  # noqa: E731
        return submit(fn, *args, **kwargs)

    monkeypatch.setattr(executor, "submit", late_submit)
    assert dash.state.requested.mission.segments[0].kind == "line"
    client.choose("built-in mission", "paper-helix")  # its first segment is a line, too
    client.choose("kind", "helix")
    wait_until(lambda: dash.state.requested.mission.name.startswith("paper-helix"), 20, "the mission taken")
    wait_until(lambda: dash.state.requested.mission.segments[0].kind == "helix", 20, "the kind taken after it",
               lambda: f" (requested: {dash.state.requested.mission.name}, "
                       f"{[s.kind for s in dash.state.requested.mission.segments]})")
    with dash.order.lock:
        assert dash.state.requested.mission.name == "paper-helix (edited)"
        assert dash.mission.seg_kind.value == "helix" and not dash.order
