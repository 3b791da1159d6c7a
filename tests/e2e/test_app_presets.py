"""The dashboard offers the shipped presets, and choosing the paper's second flight suggests its own."""

from __future__ import annotations

import pytest

from core.rotorcraft.presets import load_weights, preset_names
from tests.support.servers import wait_until

pytestmark = pytest.mark.e2e  # a real dashboard server and a raw websocket client


@pytest.fixture(scope="module")
def client(raw_client):
    return raw_client


def test_every_shipped_preset_is_offered(client):
    assert tuple(client.session.design.weights.preset.options) == preset_names()
    assert "paper-helix" in preset_names()


def test_choosing_paper_helix_suggests_its_preset_once_and_not_when_it_is_in_use(client):
    dash = client.session
    n = client.choose("built-in mission", "paper-helix")
    wait_until(lambda: dash.state.requested.mission.name == "paper-helix", 20, "the mission taken")
    client.pump(0.5)
    notes = client.notifications(n)
    assert any(t.startswith("Suggestion: weight preset 'paper-helix' (Design tab)") for t in notes), notes
    # taken: the weights are the preset's, and going back and forth suggests nothing more
    client.choose("weight preset", "paper-helix")
    wait_until(lambda: dash.state.requested.design.weights == load_weights("paper-helix"), 20, "the preset taken")
    client.choose("built-in mission", "paper-ramp")
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 20, "paper-ramp taken")
    n = client.choose("built-in mission", "paper-helix")
    wait_until(lambda: dash.state.requested.mission.name == "paper-helix", 20, "paper-helix taken again")
    client.pump(0.5)
    assert not any(t.startswith("Suggestion") for t in client.notifications(n))
