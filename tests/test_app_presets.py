"""The dashboard offers the shipped presets, and choosing the paper's second flight suggests its own."""

from __future__ import annotations

import pytest

from core.rotorcraft.presets import load_weights, preset_names
from tests.servers import running_dashboard, session_of, wait_until
from tests.viser_wire import RawClient

pytestmark = pytest.mark.e2e  # a real dashboard server and a raw websocket client


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    for host in running_dashboard(tmp_path_factory.mktemp("exports")):
        c, session = session_of(host, lambda host=host: RawClient(host.port))
        c.session = session
        c.pump(1.0)
        yield c
        c.close()


def _choose(client, label: str, value: str) -> int:
    n = len(client.messages)
    client.send("GuiUpdateMessage", uuid=client.uuid_of("GuiDropdownMessage", label), updates={"value": value})
    return n


def test_every_shipped_preset_is_offered(client):
    assert tuple(client.session.design.weights.preset.options) == preset_names()
    assert "paper-helix" in preset_names()


def test_choosing_paper_helix_suggests_its_preset_once_and_not_when_it_is_in_use(client):
    dash = client.session
    n = _choose(client, "built-in mission", "paper-helix")
    wait_until(lambda: dash.state.requested.mission.name == "paper-helix", 20, "the mission taken")
    client.pump(0.5)
    notes = client.notifications(n)
    assert any("Preset 'paper-helix' suggested" in t and "weight preset 'paper-helix'" in t for t in notes), notes
    # taken: the weights are the preset's, and going back and forth suggests nothing more
    _choose(client, "weight preset", "paper-helix")
    wait_until(lambda: dash.state.requested.design.weights == load_weights("paper-helix"), 20, "the preset taken")
    _choose(client, "built-in mission", "paper-ramp")
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 20, "paper-ramp taken")
    n = _choose(client, "built-in mission", "paper-helix")
    wait_until(lambda: dash.state.requested.mission.name == "paper-helix", 20, "paper-helix taken again")
    client.pump(0.5)
    assert not any("suggested" in t for t in client.notifications(n))



def test_a_second_choice_sent_while_the_first_is_written_back_is_taken(client, monkeypatch):
    """Two choices in one dropdown in quick succession. viser sets the control to the browser's value when
    the message arrives and runs its callback later, on a thread of its own: the server's write-back of
    the first choice (its sync of every control) must not overwrite the second before that callback reads
    it. Slowed here so that the write-back falls between the second's arrival and its callback."""
    import time

    from app.session import mission_panel

    dash = client.session
    if dash.state.requested.mission.name != "paper-ramp":
        _choose(client, "built-in mission", "paper-ramp")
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
    _choose(client, "built-in mission", "paper-helix")
    wait_until(lambda: "sync" in marks, 20, "the write-back of paper-helix under way")
    _choose(client, "built-in mission", "paper-ramp")  # arrives before the write-back's dropdown write
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 20, "the second choice taken",
               lambda: f" (requested: {dash.state.requested.mission.name}, dropdown: {dash.mission.builtin.value})")
    with dash._edit_lock:  # its edit, and its write-back, done
        assert dash.mission.builtin.value == "paper-ramp"
    client.pump(0.3)
