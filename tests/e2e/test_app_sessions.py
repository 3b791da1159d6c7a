"""Sessions on the real dashboard server, driven by raw websocket clients (tests/support/viser_wire.py):
the session cap and its busy page, first come first served; idle sessions freed; a freed
session's memory released. The browser's view of the same is in tests/e2e/browser/test_sessions.py."""

from __future__ import annotations

import gc
import time
import weakref

import pytest

from tests.support.servers import running_dashboard, session_of, wait_until
from tests.support.viser_wire import RawClient

pytestmark = pytest.mark.e2e  # real dashboard servers and raw websocket clients


def markdown(client: RawClient, since: int = 0) -> list[str]:
    return [m["props"]["_markdown"] for m in client.messages[since:] if m.get("type") == "GuiMarkdownMessage"]


def markdown_updates(client: RawClient, since: int = 0) -> list[str]:
    """The Markdown texts the server set on this client's page since message ``since``."""
    return [m["updates"]["_markdown"] for m in client.messages[since:]
            if m.get("type") == "GuiUpdateMessage" and "_markdown" in m.get("updates", {})]


def controls(client: RawClient, since: int = 0) -> list[str]:
    return [m["props"].get("label") for m in client.messages[since:] if m.get("type") == "GuiSliderMessage"]


def camera(client: RawClient, x: float) -> None:
    """What a browser sends when its user moves the view."""
    client.send("ViewerCameraMessage", wxyz=(1.0, 0.0, 0.0, 0.0), position=(x, 10.0, 10.0), fov=1.0, near=0.01,
                far=1000.0, image_height=600, image_width=800, look_at=(0.0, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0))


@pytest.fixture()
def small(tmp_path):
    """A dashboard for two sessions, freed after 10 s without use (the shortest idle limit)."""
    yield from running_dashboard(tmp_path, max_sessions=2, idle_timeout_s=10.0)


def test_beyond_the_cap_a_browser_gets_the_busy_page_and_joins_when_a_session_frees(small):
    host = small
    a, sa = session_of(host, lambda: RawClient(host.port))
    b, sb = session_of(host, lambda: RawClient(host.port))
    c = RawClient(host.port)
    try:
        wait_until(lambda: len(host.waiting) == 1, 10.0, "the third browser waiting")
        c.pump(1.0)
        assert len(host.live_sessions()) == 2
        busy = markdown(c)
        assert len(busy) == 1 and "mrtrack is busy" in busy[0] and "all 2 sessions are in use" in busy[0]
        assert controls(c) == []  # no controls, no scene of its own: nothing to compute for it
        # what it sends changes nothing (here: a leaked uuid of a's slider)
        a.pump(0.5)
        rid = sa.state.request_id
        c.send("GuiUpdateMessage", uuid=a.uuid_of("GuiSliderMessage", "GPS period [s]"), updates={"value": 0.3})
        c.pump(0.5)
        assert sa.state.request_id == rid and len(host.live_sessions()) == 2
        # a leaves: c takes its slot, with a session of its own at the start settings
        n = len(c.messages)
        a.close()
        sc = host.wait_session(exclude=(sa, sb), timeout=30.0)
        assert sc is not sa and sc.client.client_id != sa.client.client_id
        pub = sc.wait_published(timeout=60.0)
        assert pub.settings == host.start_settings
        wait_until(lambda: c.pump(0.2) is not None and "GPS period [s]" in controls(c, n), 10.0,
                   "c got its controls")
        assert sa.closed and not sb.closed and host.waiting == []
    finally:
        for x in (a, b, c):
            x.close()


def test_an_idle_session_is_freed_and_its_memory_released(small):
    host = small
    idle, s_idle = session_of(host, lambda: RawClient(host.port))
    busy, s_busy = session_of(host, lambda: RawClient(host.port))
    waiting = RawClient(host.port)
    try:
        wait_until(lambda: len(host.waiting) == 1, 10.0, "the third browser waiting")
        idle.pump(0.5)
        # its last use: it starts the playback (which then moves the time slider by itself: not use)
        created = s_idle.last_active
        idle.send("GuiUpdateMessage", uuid=idle.uuid_of("GuiCheckboxMessage", "play"), updates={"value": True})
        # the lambda runs here, before the `del s_idle` below (which makes the linter think the name unbound)
        wait_until(lambda: s_idle.playback.time_slider.value > 0.5, 10.0, "the playback running")  # noqa: F821
        assert s_idle.last_active > created  # the click was use
        ref = weakref.ref(s_idle)
        n_idle = len(idle.messages)
        t0 = s_idle.last_active
        while not s_idle.closed and time.monotonic() - t0 < 30.0:  # the busy one moves its view now and then
            camera(busy, 10.0 + time.monotonic() - t0)
            busy.pump(1.0)
        freed_after = time.monotonic() - t0
        assert s_idle.closed and not s_busy.closed
        assert 9.0 < freed_after < 14.0  # 10 s without use, checked every second
        idle.pump(1.0)
        notes = markdown(idle, n_idle)
        assert any("Session closed" in t and "without use" in t and "Reload the page" in t for t in notes), notes
        # the waiting browser took the slot
        s_new = host.wait_session(exclude=(s_busy,), timeout=30.0)
        assert s_new.client.client_id != s_idle.client.client_id
        s_new.wait_published(timeout=60.0)
        # the freed session is gone from memory, though its browser is still connected
        del s_idle
        wait_until(lambda: gc.collect() is not None and ref() is None, 10.0, "the freed session collected")
        assert host.freed[-1][1] == "idle"
        # and what the idle browser sends now reaches nothing
        rid = s_new.state.request_id
        idle.send("GuiUpdateMessage", uuid=idle.uuid_of("GuiSliderMessage", "GPS period [s]"),
                  updates={"value": 0.3})
        idle.pump(0.5)
        assert s_new.state.request_id == rid and s_busy.state.requested.design.position_period == 0.4
    finally:
        for x in (idle, busy, waiting):
            x.close()


def test_a_closed_tab_frees_its_session(tmp_path):
    gen = running_dashboard(tmp_path, max_sessions=2)
    host = next(gen)
    try:
        a, sa = session_of(host, lambda: RawClient(host.port))
        ref = weakref.ref(sa)
        a.close()
        wait_until(lambda: sa.closed and not host.live_sessions(), 10.0, "the session freed")  # noqa: F821 (called before del)
        assert host.dispatcher.sessions == 1  # the start mission's warm-up state only
        del sa
        wait_until(lambda: gc.collect() is not None and ref() is None, 10.0, "the closed session collected")
    finally:
        gen.close()


@pytest.mark.parametrize("options, words", [
    ({"max_sessions": 0}, "max_sessions = 0 is outside 1..64"),
    ({"idle_timeout_s": 1.0}, "idle_timeout_s = 1.0 is outside 10..604800"),
    ({"workers": 99}, "workers = 99 is outside 1..16"),
])
def test_session_options_are_checked(tmp_path, options, words):
    from app.server.dashboard import Dashboard
    from core.errors import InputError
    from tests.support.servers import free_port

    with pytest.raises(InputError, match=words.replace(".", r"\.")):
        Dashboard(host="127.0.0.1", port=free_port(), export_dir=tmp_path, **options)


def test_two_sessions_studies_share_the_runner_and_neither_cancels_the_other(tmp_path):
    """Two tabs start a Monte Carlo one after the other: the second waits (and says so), the
    first is not cancelled, and each session gets its own result."""
    gen = running_dashboard(tmp_path, max_sessions=2)
    host = next(gen)
    try:
        a, sa = session_of(host, lambda: RawClient(host.port))
        b, sb = session_of(host, lambda: RawClient(host.port))
        for c in (a, b):
            c.pump(0.5)
            c.send("GuiUpdateMessage", uuid=c.uuid_of("GuiDropdownMessage", "Monte Carlo seeds"), updates={"value": "8"})
        wait_until(lambda: sa.robustness.seeds.value == sb.robustness.seeds.value == "8", 10.0, "8 seeds chosen")
        n_a, n_b = len(a.messages), len(b.messages)
        for c in (a, b):
            c.send("GuiUpdateMessage", uuid=c.uuid_of("GuiButtonMessage", "run Monte Carlo"), updates={"value": True})
        wait_until(lambda: sa.robustness.state == "done" and sb.robustness.state == "done", 240.0,
                   "both Monte Carlos done", lambda: f" ({sa.robustness.state}, {sb.robustness.state})")
        a.pump(0.3)
        b.pump(0.3)
        # whichever click the server took second waited, and its tab was told why
        waited = [c for c, n in ((a, n_a), (b, n_b))
                  if any("waiting for another session" in t and "1 ahead" in t for t in markdown_updates(c, n))]
        assert len(waited) == 1
        for s in (sa, sb):
            assert s.robustness.result["seeds"] == 8 and s.robustness.result_settings == s.state.published.settings
        assert sa.robustness.study_id != sb.robustness.study_id
    finally:
        gen.close()


def test_two_sessions_exporting_one_run_name_at_once_get_their_own_files(tmp_path):
    """Both sessions fly paper-ramp (the default export name), at different GPS periods, and export
    their run 6 times each at once: every download holds the exporting session's own settings and
    run, and the files left on disk are whole."""
    import json
    import threading

    import numpy as np

    gen = running_dashboard(tmp_path, max_sessions=2)
    host = next(gen)
    try:
        a, sa = session_of(host, lambda: RawClient(host.port))
        b, sb = session_of(host, lambda: RawClient(host.port))
        sb.wait_published(sb.state.update_design(position_period=0.2), timeout=60)
        sent = {}
        for s in (sa, sb):  # what each browser is sent, recorded on the way (the real download still goes)
            sent[s] = []
            real = s.client.send_file_download

            def record(name, content, save_immediately=False, real=real, log=sent[s]):
                log.append((name, bytes(content)))
                return real(name, content, save_immediately=save_immediately)

            s.client.send_file_download = record
        errors = []

        def export(s):
            for _ in range(6):
                try:
                    s.export.export_run(s.client)
                except Exception as exc:  # noqa: BLE001 - the test reports it
                    errors.append(repr(exc))

        threads = [threading.Thread(target=export, args=(s,)) for s in (sa, sb)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        assert errors == []
        for s in (sa, sb):
            want = s.state.published
            docs = [json.loads(data) for name, data in sent[s] if name.endswith("-run.json")]
            assert len(docs) == 6  # (each export also sends the single-rate run's -run-single files)
            assert len([name for name, _ in sent[s] if name.endswith("-run-single.json")]) == 6
            assert all(d["settings"]["sensors"]["position_period_s"] == want.settings.design.position_period for d in docs)
            import io

            for name, data in sent[s]:
                if name.endswith("-run.npz"):
                    with np.load(io.BytesIO(data)) as z:
                        assert np.array_equal(z["t"], want.run.t) and np.array_equal(z["x"], want.run.x)
        on_disk = json.loads((tmp_path / "paper-ramp-run.json").read_text())  # whole, one session's
        assert on_disk["settings"]["sensors"]["position_period_s"] in (0.2, 0.4)
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind
    finally:
        gen.close()


def test_the_waiting_list_is_bounded(tmp_path):
    """One session, four tabs waiting (WAITING_PER_SESSION): the sixth gets the "full" page and is
    not queued."""
    from app.server.dashboard import WAITING_PER_SESSION

    gen = running_dashboard(tmp_path, max_sessions=1)
    host = next(gen)
    raws = []
    try:
        a, sa = session_of(host, lambda: RawClient(host.port))
        raws.append(a)
        for _ in range(WAITING_PER_SESSION):
            raws.append(RawClient(host.port))
        wait_until(lambda: len(host.waiting) == WAITING_PER_SESSION, 10.0, "four waiting")
        late = RawClient(host.port)
        raws.append(late)
        late.pump(1.0)
        assert len(host.waiting) == WAITING_PER_SESSION
        text = markdown(late)
        assert len(text) == 1 and "mrtrack is full" in text[0] and "4 tabs are waiting" in text[0]
        for c in raws[1:-1]:
            c.pump(0.1)
        assert all("busy" in markdown(c)[0] for c in raws[1:-1])
    finally:
        for c in raws:
            c.close()
        gen.close()
