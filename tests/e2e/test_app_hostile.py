"""A hostile client against the real dashboard server: a raw websocket (websockets + msgpack,
viser's own protocol; tests/support/viser_wire.py), no browser, no politeness.

Each test sends what the GUI never offers and checks that the server applied nothing, that
nothing reached the other connected viewer, and that the sender got a refusal naming the value.
The attacker and the observer are two sessions; ``dash`` is the attacker's.
"""

from __future__ import annotations

import math
import time
import uuid

import pytest

from tests.support.servers import running_dashboard, wait_until
from tests.support.sessions import png, raw_session, refusal_mark, refusals_since, render_request
from tests.support.viser_wire import RawClient

pytestmark = pytest.mark.e2e  # a real dashboard server and raw websocket clients


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    yield from running_dashboard(tmp_path_factory.mktemp("exports"))


def settle(dash, *clients, seconds: float = 0.8) -> None:
    for c in clients:
        c.pump(seconds / len(clients))





def test_a_path_as_the_dropdown_value_reads_no_file(dash, clients, tmp_path):
    attacker, observer = clients
    secret = tmp_path / "stolen.toml"
    secret.write_text('name = "stolen-secret"\ndesign_speed = 3.0\n[[segment]]\nkind = "line"\n'
                      'duration = 5.0\nspeed = 3.0\n')
    before = dash.state.request_id, dash.state.requested.mission.name
    n_obs, n_att = len(observer.messages), len(attacker.messages)
    dd = attacker.uuid_of("GuiDropdownMessage", "built-in mission")
    for path in (str(secret), "../../../etc/passwd", "/nonexistent/x.toml"):
        attacker.send("GuiUpdateMessage", uuid=dd, updates={"value": path})
    settle(dash, attacker, observer)
    assert (dash.state.request_id, dash.state.requested.mission.name) == before
    assert dash.mission.builtin.value == "paper-ramp"
    notes = attacker.notifications(n_att)
    assert len(notes) == 3 and all("is not one of the offered options (paper-ramp, paper-helix)" in n for n in notes)
    assert not any("stolen-secret" in n or "neither" in n for n in notes)  # no content, no "exists" oracle
    assert observer.notifications(n_obs) == [] and observer.updates_for(dd, n_obs) == []


def test_only_value_updates_are_accepted(dash, clients):
    attacker, observer = clients
    n_obs, n_ref = len(observer.messages), refusal_mark(dash)
    slider = attacker.uuid_of("GuiSliderMessage", "GPS period [s]")
    dd = attacker.uuid_of("GuiDropdownMessage", "built-in mission")
    pp = dash.sensors.pos_period
    props = (pp.min, pp.max, pp.label, pp.disabled)
    for updates in ({"removed": True}, {"disabled": True}, {"min": 0.5, "max": 0.6}, {"label": "pwned"},
                    {"visible": False}, {"value": 0.4, "disabled": True}):
        attacker.send("GuiUpdateMessage", uuid=slider, updates=updates)
    attacker.send("GuiUpdateMessage", uuid=dd, updates={"options": ["/etc/passwd"]})
    settle(dash, attacker, observer)
    assert not dash.sensors.pos_period._impl.removed and dash.sensors.pos_period.visible
    assert (pp.min, pp.max, pp.label, pp.disabled) == props
    assert tuple(dash.mission.builtin.options) == ("paper-ramp", "paper-helix")
    seen = [u for uid in (slider, dd) for u in observer.updates_for(uid, n_obs)]
    assert not any(set(u) - {"value"} for u in seen), seen
    got = refusals_since(dash, n_ref)
    assert len(got) == 7 and all("may change a control's value only" in r for r in got)
    assert "not removed" in got[0] and "not disabled" in got[1] and "not max, min" in got[2]


def test_values_outside_what_the_control_offers_are_refused(dash, clients, capfd):
    """The guard refuses what a control does not offer (a number box's or slider's range, a text box's
    text of bounded length: a number's box takes MAX_CHARS characters); a number's text box then refuses,
    once the typing pauses, a number outside its range, naming the text as sent and the range."""
    from app.model.typed_number import MAX_CHARS, PAUSE_S

    attacker, observer = clients
    n_obs, n_ref, n_att = len(observer.messages), refusal_mark(dash), len(attacker.messages)
    rid, requested = dash.state.request_id, dash.state.requested
    u = {label: attacker.uuid_of(t, label) for t, label in (
        ("GuiSliderMessage", "GPS period [s]"), ("GuiTextMessage", "seed"),
        ("GuiTextMessage", "design speed [m/s]"), ("GuiTextMessage", "duration [s]"),
        ("GuiTextMessage", "flight-path angle gamma [deg]"), ("GuiTextMessage", "alpha grid [deg]"),
        ("GuiCheckboxMessage", "sensor noise"), ("GuiDropdownMessage", "base tick t_s [s]"),
        ("GuiUploadButtonMessage", "load mission TOML"), ("GuiNumberMessage", "PNG width [px]"))}
    bad = (("GPS period [s]", 1e9, "outside the offered range [0.02, 2]"),
           ("GPS period [s]", math.nan, "is not a finite number"),
           ("GPS period [s]", "abc", "'abc' is not a finite number"),
           ("GPS period [s]", True, "True is not a finite number"),
           ("seed", -5, "seed = -5 is not text"),
           ("design speed [m/s]", 1e300, "design speed [m/s] = 1e+300 is not text"),
           ("duration [s]", "1" * (MAX_CHARS + 1), f"{MAX_CHARS + 1} characters exceed the limit of {MAX_CHARS}"),
           ("flight-path angle gamma [deg]", -1e3, "is not text"),
           ("alpha grid [deg]", "1," * 2000, "characters exceed the limit of 1000"),
           ("sensor noise", "yes", "is not true or false"),
           ("base tick t_s [s]", "0.5", "'0.5' is not one of the offered options (0.01, 0.02, 0.04)"),
           ("load mission TOML", {"name": "x", "content": b"x"}, "takes files through an upload only"),
           ("PNG width [px]", 10**9, "outside the offered range [64, 4096]"))
    for label, value, _ in bad:
        attacker.send("GuiUpdateMessage", uuid=u[label], updates={"value": value})
    settle(dash, attacker, observer)
    got = refusals_since(dash, n_ref)
    assert len(got) == len(bad)
    for (label, _, words), reason in zip(bad, got):
        assert label in reason and words in reason, (words, reason)
    # texts the guard takes, numbers the panels refuse (the ranges in the labels' units)
    typed = (("seed", "-5", "seed = -5 is outside the allowed range [0, 2147483647]"),
             ("design speed [m/s]", "1e300", "design speed [m/s] = 1e300 is outside the allowed range [0, 15] m/s"),
             ("duration [s]", "1e6", "duration [s] = 1e6 is outside the allowed range [0.1, 600] s"),
             ("flight-path angle gamma [deg]", "-1e3",
              "flight-path angle gamma [deg] = -1e3 is outside the designed range [-50, 50] deg"))
    n_att = len(attacker.messages)
    for label, text, _ in typed:
        attacker.send("GuiUpdateMessage", uuid=u[label], updates={"value": text})
    settle(dash, attacker, observer, seconds=2 * PAUSE_S + 1.0)
    notes = attacker.notifications(n_att)
    for _label, _, words in typed:
        assert any(words in t for t in notes), (words, notes)
    assert refusals_since(dash, n_ref) == got  # the guard took them
    assert dash.state.request_id == rid and dash.state.requested == requested
    assert dash.sensors.pos_period.value == pytest.approx(requested.design.position_period) and dash.export.render_w.value == 1280
    assert dash.sensors.seed.value == str(requested.seed) and dash.mission.seg_fields["duration"].value == "20"
    assert not any(observer.updates_for(uid, n_obs) for uid in u.values())
    assert observer.notifications(n_obs) == []
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err


def test_a_slider_value_below_its_range_waits_for_the_typing_to_pause(dash, clients):
    """A person typing "0.04" in the GPS period's box sends 0 first, below the range [0.02, 2]: it is not
    refused at once (no notification, the box not reset under the cursor) and never applied; the value
    it leads to is taken. A value below the range that no keystroke follows is refused once the typing
    pauses (app.model.typed_number.PAUSE_S), naming it, and the box gets the value in use back. A value
    above the range is refused at once: no digit typed after it brings it back."""
    from app.model.typed_number import PAUSE_S

    attacker, observer = clients
    slider = attacker.uuid_of("GuiSliderMessage", "GPS period [s]")
    base = dash.state.requested.design.position_period
    target = 0.04 if abs(base - 0.04) > 1e-9 else 0.06
    n_att, n_obs, refused = len(attacker.messages), len(observer.messages), dash.guard.refused
    attacker.send("GuiUpdateMessage", uuid=slider, updates={"value": 0.0})
    attacker.pump(0.3 * PAUSE_S)
    attacker.send("GuiUpdateMessage", uuid=slider, updates={"value": target})
    attacker.pump(2 * PAUSE_S + 0.5)
    assert attacker.notifications(n_att) == [] and dash.guard.refused == refused
    assert {"value": base} not in attacker.updates_for(slider, n_att)  # the box was not reset to the old value
    wait_until(lambda: dash.state.requested.design.position_period == pytest.approx(target), 10.0,
               f"the GPS period typed on to {target}")
    # 0.01 alone: refused once the typing pauses, not before (counted by the guard: the tests before this one may
    # have used up the browser's notifications for the window, NOTIFY_BURST)
    n_att, n_ref, t0 = len(attacker.messages), refusal_mark(dash), time.monotonic()
    attacker.send("GuiUpdateMessage", uuid=slider, updates={"value": 0.01})
    attacker.pump(0.5 * PAUSE_S)
    assert dash.guard.refused == refused
    wait_until(lambda: attacker.pump(0.05) is not None and dash.guard.refused == refused + 1, 10.0,
               "the refusal after the pause", lambda: f" (refusals {refusals_since(dash, n_ref)})")
    assert time.monotonic() - t0 >= PAUSE_S
    done = [r for r in refusals_since(dash, n_ref) if not r.startswith("pending: ")]
    assert done == ["GPS period [s] = 0.01 is outside the offered range [0.02, 2]"], done
    wait_until(lambda: attacker.pump(0.05) is not None and attacker.updates_for(slider, n_att) != [], 10.0,
               "the value in use sent back")
    assert attacker.updates_for(slider, n_att)[-1] == {"value": pytest.approx(target)}
    assert dash.state.requested.design.position_period == pytest.approx(target)
    # above the range: at once
    attacker.send("GuiUpdateMessage", uuid=slider, updates={"value": 3.0})
    attacker.pump(0.3 * PAUSE_S)
    assert dash.guard.refused == refused + 2
    assert "GPS period [s] = 3.0 is outside the offered range [0.02, 2]" in refusals_since(dash, n_ref)[-1]
    assert observer.notifications(n_obs) == []


def test_a_connection_that_is_no_viewer_changes_nothing(dash, clients):
    attacker, _ = clients
    sessions = len(dash.host.live_sessions())
    raw = RawClient(dash.port, viewer=False)  # never sends its camera: viser would skip the callbacks
    try:
        raw.pump(1.0)
        assert len(dash.host.live_sessions()) == sessions  # no session, no GUI for it
        rid, value = dash.state.request_id, dash.sensors.pos_period.value
        # a uuid it learned elsewhere (the attacker's slider)
        raw.send("GuiUpdateMessage", uuid=attacker.uuid_of("GuiSliderMessage", "GPS period [s]"),
                 updates={"value": 0.3})
        raw.pump(0.8)
        assert dash.sensors.pos_period.value == value and dash.state.request_id == rid
    finally:
        raw.close()


def test_a_session_cannot_reach_another_sessions_controls(dash, clients):
    """The attacker sends valid values to the observer's controls (their uuids leaked): each browser's
    updates are looked up in its own GUI only, so the observer's session changes nothing."""
    attacker, observer = clients
    victim = observer.session
    rid, value, requested = victim.state.request_id, victim.sensors.pos_period.value, victim.state.requested
    n_obs, own_rid = len(observer.messages), dash.state.request_id
    for label, t, v in (("GPS period [s]", "GuiSliderMessage", 0.3),
                        ("built-in mission", "GuiDropdownMessage", "paper-helix"),
                        ("sensor noise", "GuiCheckboxMessage", True)):
        attacker.send("GuiUpdateMessage", uuid=observer.uuid_of(t, label), updates={"value": v})
    settle(dash, attacker, observer)
    assert (victim.state.request_id, victim.sensors.pos_period.value, victim.state.requested) == (rid, value, requested)
    assert victim.mission.builtin.value == "paper-ramp" and victim.sensors.noise.value is False
    assert dash.state.request_id == own_rid  # nor did they land in the attacker's own session
    assert not [m for m in observer.messages[n_obs:] if m.get("type") == "GuiUpdateMessage"]


def upload(client: RawClient, name: str, content: bytes, declared: int | None = None, parts: int = 1,
           to: str = "load mission TOML") -> None:
    """An upload as the browser sends it (FileTransferStartUpload, then the parts) to the button labelled ``to``."""
    button = client.uuid_of("GuiUploadButtonMessage", to)
    tid = str(uuid.uuid4())
    client.send("FileTransferStartUpload", source_component_uuid=button, transfer_uuid=tid, filename=name,
                mime_type="text/plain", part_count=parts, size_bytes=len(content) if declared is None else declared)
    client.send("FileTransferPart", source_component_uuid=button, transfer_uuid=tid, part_index=0, content=content)


def test_uploads_are_bounded_before_they_are_kept(dash, clients):
    attacker, observer = clients
    n_ref = refusal_mark(dash)
    rid = dash.state.request_id
    upload(attacker, "big.toml", b"#" * 200, declared=10_000_000)  # declares 10 MB
    upload(attacker, "liar.toml", b"#" * 150_000, declared=100)  # declares 100 bytes, sends 150 kB
    slider = attacker.uuid_of("GuiSliderMessage", "GPS period [s]")
    attacker.send("FileTransferStartUpload", source_component_uuid=slider, transfer_uuid=str(uuid.uuid4()),
                  filename="x.toml", mime_type="text/plain", part_count=1, size_bytes=10)
    settle(dash, attacker, observer)
    got = refusals_since(dash, n_ref)
    assert "10000000 bytes exceed the limit of 100000 bytes" in got[0]
    assert "more than the declared 100 bytes" in got[1]
    assert "an upload must go to an upload button" in got[2]
    assert dash.client.gui._current_file_upload_states == {}  # nothing kept
    assert dash.server.gui._current_file_upload_states == {}
    assert dash.state.request_id == rid


@pytest.mark.parametrize("toml, words", [
    # the 90-byte upload that held the worker for 200 s and took 2.1 GB before the mission limits
    (b'name = "long"\n[[segment]]\nkind = "line"\nduration = 20000.0\nspeed = 1.0\n',
     "segment duration = 20000.0 s exceeds the mission limit of 1800 s"),
    (b'[[segment]]\nkind = "line"\nduration = 1e6\nspeed = 1.0\n', "1000000.0 s exceeds the mission limit"),
    (b'[[segment]]\nkind = "line"\nduration = 10.0\nspeed = 1.0\n' * 60, "60 segments: the limit is 50"),
    (b'[[segment]]\nkind = "line"\nduration = 500.0\nspeed = 1.0\n' * 4, "lasts 2000.0 s: the limit is 1800 s"),
    (b'[[segment]]\nkind = "line"\nduration = 10.0\nspeed = 100.0\n', "speed = 100.0 m/s is outside the allowed range [0, 15]"),
    (b'[[segment]]\nkind = "line"\nduration = 700.0\nspeed = 1.0\n',
     "duration = 700.0 s is outside the allowed range [0.1, 600]"),
    (b'design_sped = 1.0\n[[segment]]\nkind = "line"\nduration = 10.0\nspeed = 1.0\n', "did you mean design_speed?"),
    (b"\x7fELF\x02\x01\x01\x00\xff\xfe" * 8, "is not UTF-8 text"),
    # the command line's cases (docs/security.md, case 6), uploaded instead
    (b'name = "x"\nsegment = [1, 2]\n', "no [[segment]] tables (segment = [1, 2])"),
    (b'design_speed = "fast"\n[[segment]]\nkind = "line"\nduration = 5.0\nspeed = 1.0\n',
     "design_speed = 'fast' must be a number"),
    (b'[[segment]]\nkind = "line"\nduration = 1e12\nspeed = 1.0\n', "1e+12 s exceeds the mission limit of 1800 s"),
])
def test_uploaded_missions_pass_the_editors_limits(dash, clients, capfd, toml, words):
    attacker, observer = clients
    n_att, n_obs = len(attacker.messages), len(observer.messages)
    rid = dash.state.request_id
    upload(attacker, "m.toml", toml)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and not attacker.notifications(n_att):
        attacker.pump(0.2)
    notes = attacker.notifications(n_att)
    assert len(notes) == 1 and words in notes[0], notes
    assert dash.state.request_id == rid  # nothing reached the worker
    observer.pump(0.3)
    assert observer.notifications(n_obs) == []
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err and "Error" not in out + err  # the server log holds no traceback


def test_unused_client_messages_are_not_served(dash, clients):
    from viser import _messages as msgs

    attacker, _ = clients
    handlers = dash.server._websock_server._incoming_handlers
    assert set(handlers) == {msgs.GuiUpdateMessage, msgs.FileTransferStartUpload, msgs.FileTransferPart}
    # the attacker's own connection (its session's GUI and scene): the same, and its camera
    own = dash.client._websock_connection._incoming_handlers
    assert set(own) == {msgs.GuiUpdateMessage, msgs.FileTransferStartUpload, msgs.FileTransferPart,
                        msgs.ViewerCameraMessage}
    attacker.send("ShareUrlRequest")  # would open a public tunnel to this server
    attacker.pump(0.5)
    assert dash.server._share_tunnel is None


def test_a_flood_of_bad_messages_is_not_echoed_back_without_bound(dash):
    from app.guard.client_guard import NOTIFY_BURST

    raw = raw_session(dash.host)
    try:
        n_ref, n = dash.guard.refused, len(raw.messages)
        slider = raw.uuid_of("GuiSliderMessage", "GPS period [s]")
        for _ in range(300):
            raw.send("GuiUpdateMessage", uuid=slider, updates={"value": 1e9})
        deadline = time.monotonic() + 10
        while dash.guard.refused - n_ref < 300 and time.monotonic() < deadline:
            raw.pump(0.2)
        raw.pump(0.5)
        assert dash.guard.refused - n_ref == 300  # each one refused ...
        assert len(raw.notifications(n)) == NOTIFY_BURST  # ... but only a burst of them notified
    finally:
        raw.close()


def test_a_render_reply_is_taken_only_as_the_png_asked_for(dash, clients):
    """The 3-D export asks this browser for a render: a reply of another size (a small PNG that
    decodes to a big image) or a non-PNG is refused before it is decoded, one nobody asked for is not
    taken at all;
    a second export meanwhile is refused; then the right reply is taken and exported."""
    attacker, observer = clients
    sess = dash
    n_ref = dash.guard.refused
    # unsolicited: no handler takes it (viser listens for a render only while it waits for one)
    attacker.send("GetRenderResponseMessage", payload=png(64, 64), render_uuid="nobody-asked")
    settle(dash, attacker)
    assert dash.guard.refused == n_ref and not (sess.export_dir.exists() and any(sess.export_dir.iterdir()))
    for label, value in (("PNG width [px]", 320), ("PNG height [px]", 200)):
        attacker.send("GuiUpdateMessage", uuid=attacker.uuid_of("GuiNumberMessage", label), updates={"value": value})
    settle(dash, attacker)
    assert (sess.export.render_w.value, sess.export.render_h.value) == (320, 200)
    before = set(sess.export_dir.glob("*-3d.png")) if sess.export_dir.exists() else set()
    button = attacker.uuid_of("GuiButtonMessage", "3-D view (PNG)")
    n = len(attacker.messages)
    attacker.send("GuiUpdateMessage", uuid=button, updates={"value": True})
    req = render_request(attacker, n)
    assert (req["width"], req["height"], req["format"]) == (320, 200, "image/png")
    n_ref = dash.guard.refused  # a count: the refusals log is full after the flood test
    attacker.send("GetRenderResponseMessage", payload=png(2000, 2000), render_uuid=req["render_uuid"])
    attacker.send("GetRenderResponseMessage", payload=b"GIF89a" + b"\0" * 100, render_uuid=req["render_uuid"])
    attacker.send("GuiUpdateMessage", uuid=button, updates={"value": True})  # a second export meanwhile
    settle(dash, attacker)
    got = [r for _, r in list(dash.guard.refusals)[len(dash.guard.refusals) - (dash.guard.refused - n_ref):]]
    assert "asked for a PNG of 320 x 200 px, got 2000 x 2000 px" in got[0]
    assert "got no PNG" in got[1]
    assert any("an export is being made already" in t for t in attacker.notifications(n))
    attacker.send("GetRenderResponseMessage", payload=png(320, 200), render_uuid=req["render_uuid"])
    new = wait_until_files(lambda: set(sess.export_dir.glob("*-3d.png")) - before, 20.0)
    import matplotlib.image as mpimg

    img = mpimg.imread(sorted(new)[-1])
    assert img.shape[1] == 320  # the titled export is as wide as the render asked
    observer.pump(0.2)
    assert not any("render" in t or "export" in t.lower() for t in observer.notifications(0))


def wait_until_files(cond, timeout: float):
    from tests.support.servers import wait_until

    return wait_until(cond, timeout, "the exported file")


def test_a_connection_that_leaves_is_forgotten_by_the_guard(dash):
    """Refusals to a connection that never became a viewer still open a notification window in the
    guard; it is dropped when the connection closes (viser's own disconnect callback skips such ones)."""
    before = set(dash.guard._notified)
    raw = RawClient(dash.port, viewer=False)
    raw.send("FileTransferStartUpload", source_component_uuid="nothing", transfer_uuid=str(uuid.uuid4()),
             filename="x.toml", mime_type="text/plain", part_count=1, size_bytes=10)
    raw.pump(0.5)
    assert set(dash.guard._notified) - before  # its window exists while it is connected
    raw.close()
    from tests.support.servers import wait_until

    wait_until(lambda: set(dash.guard._notified) <= before, 10.0, "the window dropped")


def test_the_sensor_rows_take_only_what_they_offer(dash, clients):
    """Each period row of the Sensors tab (a sensor's, an input's) and the study's sensor dropdown: a value
    outside the slider's range or the dropdown's options is refused by the guard; a value in range that is
    off the tick grid, or whose schedule period h is past the tab's limit, by the panel, naming the row, the
    value and the limit. Nothing is requested and the other viewer sees nothing."""
    from app.model.suite_edit import with_channel_period

    attacker, observer = clients
    # the GPS at 20 ticks (earlier tests may have moved it), so that the attitude at 7 ticks gives h = 140
    if dash.state.requested.design.position_period != 0.4:
        rid = dash.state.update_design_with(lambda d: with_channel_period(d, "sensor", "gps", 0.4))
        wait_until(lambda: dash.state.published is not None and dash.state.published.request_id >= rid, 120,
                   "the GPS back at 0.4 s")
    settle(dash, attacker, observer)
    n_obs, n_ref, n_att = len(observer.messages), refusal_mark(dash), len(attacker.messages)
    rid, requested = dash.state.request_id, dash.state.requested
    u = {label: attacker.uuid_of(t, label) for t, label in (
        ("GuiSliderMessage", "attitude period [s]"), ("GuiSliderMessage", "theta_0t update period [s]"),
        ("GuiDropdownMessage", "study sensor"))}
    bad = (("attitude period [s]", 1e9, "outside the offered range [0.02, 2]"),
           ("theta_0t update period [s]", math.nan, "is not a finite number"),
           ("study sensor", "/etc/passwd", "is not one of the offered options (gps, velocity, gyro, attitude)"))
    for label, value, _ in bad:
        attacker.send("GuiUpdateMessage", uuid=u[label], updates={"value": value})
    settle(dash, attacker, observer)
    got = refusals_since(dash, n_ref)
    assert len(got) == len(bad)
    for (label, _, words), reason in zip(bad, got):
        assert label in reason and words in reason, (words, reason)
    from app.model.typed_number import PAUSE_S

    # in the slider's range, refused by the panel once the typing pauses (far from the period in use)
    attacker.send("GuiUpdateMessage", uuid=u["attitude period [s]"], updates={"value": 0.14})
    settle(dash, attacker, observer, seconds=2 * PAUSE_S + 1.0)
    attacker.send("GuiUpdateMessage", uuid=u["theta_0t update period [s]"], updates={"value": 0.13})
    settle(dash, attacker, observer, seconds=2 * PAUSE_S + 1.0)
    notes = attacker.notifications(n_att)
    assert any("h = lcm = 140 ticks; this dashboard designs up to h = 100 ticks" in t for t in notes), \
        "\n".join(notes)
    assert any("theta_0t update period = 0.13 s is not an integer multiple of the base tick of 0.02 s" in t
               for t in notes), notes
    assert dash.state.request_id == rid and dash.state.requested == requested
    assert dash.sensors.periods[("sensor", "attitude")].value == pytest.approx(0.02)
    assert not any(observer.updates_for(uid, n_obs) for uid in u.values())


def test_a_sensor_suite_upload_is_read_as_untrusted_text(dash, clients):
    """The Sensors tab's suite upload from a raw client: a file past the suite's own size limit (within the
    guard's), binary bytes, a pickle, 300 sensors, a channel the helicopter lacks and one sensor's h past the
    tab's limit. Each is refused by name; nothing is requested, the rows stay, the other viewer sees nothing."""
    from app.model.typed_number import PAUSE_S

    attacker, observer = clients
    settle(dash, attacker, observer)
    n_obs, n_att = len(observer.messages), len(attacker.messages)
    rid, requested = dash.state.request_id, dash.state.requested
    rows = set(dash.sensors.periods)
    sensor = '[[sensor]]\nname = "{0}"\nchannels = [{1}]\nperiod = {2}\nnoise = [{3}]\n'
    paper = ("base_period = 0.02\n" + sensor.format("velocity", '"u_B", "v_B", "w_B"', 0.02, "0.02, 0.02, 0.02")
             + sensor.format("gyro", '"p_B", "q_B", "r_B"', 0.02, "0.01, 0.01, 0.01")
             + sensor.format("gps", '"x", "y", "z"', 0.4, "0.1, 0.1, 0.1"))
    cases = (
        ("big.toml", b"#" * 70_000, "sensor suite big.toml is 70000 bytes; the limit is 65536 bytes"),
        ("bin.toml", bytes(range(256)), "bin.toml is not UTF-8 text"),
        ("pickle.toml", b"\x80\x04\x95\x15\x00cos\nsystem\n", "pickle.toml is not UTF-8 text"),
        ("many.toml", ("base_period = 0.02\n" + "".join(sensor.format(f"s{i}", '"x"', 0.02, 0.1) for i in range(300))).encode(),
         "sensor suite many.toml: 300 [[sensor]] tables; the limit is 256"),
        ("chi.toml", (paper + sensor.format("attitude", '"phi", "theta", "chi"', 0.02, "0.01, 0.01, 0.01")).encode(),
         "chi.toml: sensor attitude: the vehicle has no measured channel 'chi'"),
        ("slow.toml", (paper + sensor.format("attitude", '"phi", "theta", "psi"', 0.14, "0.01, 0.01, 0.01")).encode(),
         "slow.toml: the periods of [1, 7, 20] base ticks give a schedule period h = lcm = 140 ticks"),
    )
    for name, content, _ in cases:
        upload(attacker, name, content, to="load sensor suite TOML")
        settle(dash, attacker, observer)
    settle(dash, attacker, observer, seconds=PAUSE_S)
    notes = attacker.notifications(n_att)
    for _name, _, words in cases:
        assert any(words in t for t in notes), (words, notes)
    assert (dash.state.request_id, dash.state.requested) == (rid, requested) and set(dash.sensors.periods) == rows
    assert not [m for m in observer.messages[n_obs:] if m.get("type") in ("GuiUpdateMessage", "NotificationMessage")]


def test_the_vehicle_choice_takes_only_what_it_offers(dash, clients):
    """The vehicle dropdown: a path or an unknown name is refused by the guard, naming the vehicles offered;
    a quadrotor session's weight controls (the helicopter's, disabled for it) refuse a value sent anyway; the
    other viewer sees none of it, and the helicopter comes back."""
    from app.model.state import Settings

    attacker, observer = clients
    settle(dash, attacker, observer)
    n_obs, n_ref, _ = len(observer.messages), refusal_mark(dash), len(attacker.messages)
    rid = dash.state.request_id
    dd = attacker.uuid_of("GuiDropdownMessage", "vehicle")
    for bad in ("../../etc/passwd", "core.quadrotor.model", "Hummingbird"):
        attacker.send("GuiUpdateMessage", uuid=dd, updates={"value": bad})
    settle(dash, attacker, observer)
    got = refusals_since(dash, n_ref)
    assert len(got) == 3 and all("is not one of the offered options (xcell60, hummingbird)" in r for r in got), got
    assert dash.state.request_id == rid and dash.state.requested.vehicle == "xcell60"
    # the quadrotor chosen: its first view; the weight preset sent anyway is refused (disabled) by the guard
    attacker.choose("vehicle", "hummingbird")
    wait_until(lambda: (p := dash.state.published) is not None and p.settings.vehicle == "hummingbird", 120,
               "the quadrotor's first view")
    settle(dash, attacker, observer)
    n_ref, rid = refusal_mark(dash), dash.state.request_id
    attacker.choose("weight preset", "default")
    settle(dash, attacker, observer)
    got = refusals_since(dash, n_ref)
    assert len(got) == 1 and "weight preset is disabled" in got[0], got
    assert dash.state.request_id == rid and dash.state.requested.design == dash.state.published.settings.design
    attacker.choose("vehicle", "xcell60")
    wait_until(lambda: (p := dash.state.published) is not None and p.settings == Settings.initial(), 120,
               "the helicopter's first view again")
    assert not any(observer.updates_for(dd, n_obs)) and observer.notifications(n_obs) == []


def test_the_robustness_factors_take_only_their_ranges(dash, clients):
    """The Robustness tab's factor sliders: a value past the slider's range, or not a number, is refused by the
    guard naming the slider; nothing is applied and the other viewer sees nothing."""
    attacker, observer = clients
    settle(dash, attacker, observer)
    n_obs, n_ref = len(observer.messages), refusal_mark(dash)
    u = {label: attacker.uuid_of("GuiSliderMessage", label) for label in ("mass error +- [%]", "gusts up to [m/s]")}
    for label, value in (("mass error +- [%]", 80.0), ("mass error +- [%]", math.nan), ("gusts up to [m/s]", 1e9)):
        attacker.send("GuiUpdateMessage", uuid=u[label], updates={"value": value})
    settle(dash, attacker, observer)
    got = refusals_since(dash, n_ref)
    assert len(got) == 3 and all(any(label in r for label in u) for r in got), got
    assert all(h.value == 0.0 for h in dash.robustness.factors.values())
    assert not any(observer.updates_for(uid, n_obs) for uid in u.values())
