"""A hostile client against the design-study controls of issue #15 (weights sliders and presets,
baseline and history buttons, sessions, the GPS-period study): a raw websocket (tests/viser_wire.py)
sends what the GUI never offers; the server applies nothing, the other viewer sees nothing, and
the sender gets a refusal naming the value and the limit."""

from __future__ import annotations

import math
import time
import uuid

import pytest

from tests.servers import running_dashboard
from tests.test_app_hostile import clients, dash, refusals_since  # noqa: F401  (clients, dash: fixtures)
from tests.viser_wire import RawClient


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    yield from running_dashboard(tmp_path_factory.mktemp("exports"))


def settle(*clients, seconds: float = 0.8) -> None:
    for c in clients:
        c.pump(seconds / len(clients))


def test_new_controls_refuse_values_they_do_not_offer(dash, clients, capfd):
    attacker, observer = clients
    n_obs, n_ref = len(observer.messages), len(dash.guard.refusals)
    rid, requested = dash.state.request_id, dash.state.requested
    u = {label: attacker.uuid_of(t, label) for t, label in (
        ("GuiSliderMessage", "position weight p_e [1/m]"), ("GuiSliderMessage", "lateral cyclic theta_1c"),
        ("GuiSliderMessage", "integrator weight"), ("GuiSliderMessage", "noise lambda [deg] (design)"),
        ("GuiDropdownMessage", "weight preset"), ("GuiDropdownMessage", "study seeds"),
        ("GuiButtonGroupMessage", "restore result"), ("GuiButtonMessage", "pin as baseline"),
        ("GuiButtonMessage", "clear baseline"), ("GuiButtonMessage", "cancel study"),
        ("GuiCheckboxMessage", "show baseline"), ("GuiTextMessage", "input rate"),
        ("GuiUploadButtonMessage", "load session TOML"), ("GuiDropdownMessage", "Monte Carlo seeds"),
        ("GuiButtonMessage", "cancel Monte Carlo"), ("GuiCheckboxMessage", "show flights in 3-D"))}
    bad = (("position weight p_e [1/m]", 1e9, "outside the offered range [-2, 3]"),
           ("position weight p_e [1/m]", math.inf, "is not a finite number"),
           ("lateral cyclic theta_1c", -1.0, "outside the offered range [0, 4]"),
           ("integrator weight", "0", "is not a finite number"),
           ("noise lambda [deg] (design)", 5.0, "outside the offered range [-4, 1]"),
           ("weight preset", "/etc/passwd", "is not one of the offered options (default, paper-calibrated)"),
           ("weight preset", "../core/rotorcraft/presets/default.toml", "is not one of the offered options"),
           ("study seeds", "1000", "is not one of the offered options (1, 3, 5)"),
           ("restore result", "#999", "is not one of the offered options"),
           ("pin as baseline", "yes", "a button click is true"),
           ("clear baseline", True, "is disabled"),  # nothing pinned yet
           ("cancel study", True, "is disabled"),  # nothing running
           ("show baseline", 1, "is not true or false"),
           ("input rate", "1," * 600, "characters exceed the limit of 1000"),
           ("load session TOML", {"name": "s.toml", "content": b"x"}, "takes files through an upload only"),
           ("Monte Carlo seeds", "100000", "is not one of the offered options (8, 16, 32, 64)"),
           ("cancel Monte Carlo", True, "is disabled"),  # nothing running
           ("show flights in 3-D", "yes", "is not true or false"))
    for label, value, _ in bad:
        attacker.send("GuiUpdateMessage", uuid=u[label], updates={"value": value})
    settle(attacker, observer)
    got = refusals_since(dash, n_ref)
    assert len(got) == len(bad), got
    for (label, _, words), reason in zip(bad, got):
        assert label in reason and words in reason, (words, reason)
    assert dash.state.request_id == rid and dash.state.requested == requested
    assert dash.compare.baseline is None and dash.study.runner.running is None and dash.robustness.result is None
    assert not any(observer.updates_for(uid, n_obs) for uid in u.values())
    assert observer.notifications(n_obs) == []
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err


def test_an_offered_value_passes_and_a_bad_vector_is_a_named_error(dash, clients):
    attacker, observer = clients
    n_att = len(attacker.messages)
    box = attacker.uuid_of("GuiTextMessage", "input rate")
    rid = dash.state.request_id
    # one at a time: a callback reads its control's value when it runs, so two updates sent back to back
    # may both be read as the second
    for k, value in enumerate(("1, 2, 3", "-5")):  # 3 of 4 actuators; H2Weights: must be positive
        attacker.send("GuiUpdateMessage", uuid=box, updates={"value": value})
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and len(attacker.notifications(n_att)) < k + 1:
            attacker.pump(0.2)
    notes = attacker.notifications(n_att)
    assert len(notes) == 2 and "give 1 value or 4" in notes[0] and "input_rate" in notes[1], notes
    assert dash.state.request_id == rid


def upload(client: RawClient, label: str, name: str, content: bytes, declared: int | None = None) -> None:
    button = client.uuid_of("GuiUploadButtonMessage", label)
    tid = str(uuid.uuid4())
    client.send("FileTransferStartUpload", source_component_uuid=button, transfer_uuid=tid, filename=name,
                mime_type="text/plain", part_count=1, size_bytes=len(content) if declared is None else declared)
    client.send("FileTransferPart", source_component_uuid=button, transfer_uuid=tid, part_index=0, content=content)


@pytest.mark.parametrize("content, words", [
    (b"\x80\x04\x95pickle" * 10, "is not UTF-8 text"),  # a pickle is never unpickled
    (b'format = "mrtrack-session-1"\n[sensors]\nseed = -1\n', "seed = -1 is outside [0, 2147483647]"),
    (b'format = "mrtrack-session-1"\n[sensors]\nbase_period_s = 0.001\n', "base_period_s = 0.001 s is not one of"),
    (b'format = "mrtrack-session-1"\n[design.weights]\ninput_rate = -1.0\n', "input_rate"),
    (b'format = "mrtrack-session-1"\n[mission]\nname = "<img src=x onerror=alert(1)>"\n',
     "no [[segment]] tables"),
    (b'name = "a mission file"\n[[segment]]\nkind = "line"\nduration = 5.0\nspeed = 1.0\n', "is not 'mrtrack-session-1'"),
    # deeply nested TOML (tomllib recurses: a RecursionError before issue #24, and no message at all)
    (b"x = " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested deeper than the limit of 8"),
    (b'format = "mrtrack-session-1"\nx = ' + b"{a = " * 12 + b"1" + b"}" * 12 + b"\n", "nested deeper than the limit of 8"),
])
def test_uploaded_sessions_are_parsed_as_untrusted_text(dash, clients, capfd, content, words):
    attacker, observer = clients
    n_att, n_obs = len(attacker.messages), len(observer.messages)
    rid = dash.state.request_id
    upload(attacker, "load session TOML", "s.toml", content)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and not attacker.notifications(n_att):
        attacker.pump(0.2)
    notes = attacker.notifications(n_att)
    assert len(notes) == 1 and words in notes[0] and "s.toml" in notes[0], notes
    assert dash.state.request_id == rid
    observer.pump(0.3)
    assert observer.notifications(n_obs) == []
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err


def test_a_session_upload_is_bounded_before_it_is_kept(dash, clients):
    attacker, _ = clients
    n_ref = len(dash.guard.refusals)
    upload(attacker, "load session TOML", "big.toml", b"#" * 100, declared=50_000_000)
    settle(attacker)
    assert "50000000 bytes exceed the limit of 100000 bytes" in refusals_since(dash, n_ref)[0]
    assert dash.client.gui._current_file_upload_states == {}


def test_the_session_name_shown_is_escaped(dash, clients):
    attacker, observer = clients
    from app import session_file

    text = session_file.session_toml(dash.state.requested).encode()
    n_obs = len(observer.messages)
    upload(attacker, "load session TOML", "<b>x</b>.toml", text)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and "loaded" not in dash.session_file.session_md.content:
        attacker.pump(0.2)
    assert "<b>" not in dash.session_file.session_md.content and "loaded" in dash.session_file.session_md.content
    observer.pump(0.3)
    assert not any("<b>" in str(m) for m in observer.messages[n_obs:] if m.get("type") == "GuiUpdateMessage")


def test_the_preset_dropdown_follows_restored_weights(dash, clients):
    """A session file with the default preset's weights, uploaded while paper-calibrated is selected:
    the sliders and the preset dropdown both show what was restored (and "reset weights" then means
    that preset); weights that are no preset's leave the dropdown as it was."""
    import dataclasses

    from app import session_file
    from core.rotorcraft.presets import START_PRESET, load_weights

    attacker, _ = clients
    assert dash.design.weights.preset.value == START_PRESET == "paper-calibrated"
    start = dash.state.requested
    default = dataclasses.replace(start, design=dataclasses.replace(start.design, weights=load_weights("default")))
    upload(attacker, "load session TOML", "default.toml", session_file.session_toml(default).encode())
    deadline = time.monotonic() + 10
    # the request is recorded first, the controls written after it: wait for both
    while time.monotonic() < deadline and (dash.state.requested.design.weights != load_weights("default")
                                           or dash.design.weights.preset.value != "default"):
        attacker.pump(0.2)
    assert dash.state.requested.design.weights == load_weights("default")
    assert dash.design.weights.preset.value == "default"
    custom = dataclasses.replace(load_weights("default"),
                                 input_rate=tuple(2.0 * v for v in load_weights("default").input_rate))
    dash.design.set_weights(custom)  # what a slider does: no preset's weights
    assert dash.design.weights.preset.value == "default"
    dash.restore_settings(start)  # back as the module found it (a history restore)
    assert dash.design.weights.preset.value == START_PRESET
