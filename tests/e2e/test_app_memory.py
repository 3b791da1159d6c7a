"""A session's memory is bounded: the longest missions the limits allow, flown again and again with
their single-rate twin and noise, fill the history without filling the server. Measured on a real
dashboard server (this process: its RSS is the server's) driven by a raw websocket client, as the
audit did: a session file uploaded, then seed changes."""

from __future__ import annotations

import time

import pytest

from tests.support.servers import running_dashboard, session_of, wait_until
from tests.support.sessions import longest_session_file, upload_session
from tests.support.viser_wire import RawClient

pytestmark = pytest.mark.e2e  # a real dashboard server and a raw websocket client


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    yield from running_dashboard(tmp_path_factory.mktemp("exports"), max_sessions=2)


def published_after(client, sess, request_id: int, timeout: float = 180.0):
    def done():
        client.pump(0.05)
        pub = sess.state.published
        return pub is not None and pub.request_id > request_id and pub.request_id == sess.state.request_id
    wait_until(done, timeout, "the result published", lambda: f" (last error: {sess.state.last_error})")
    return sess.state.published


def test_one_tab_with_its_history_full_of_the_longest_missions_grows_the_server_by_at_most_250_MB(host):
    from app.guard.memory import give_back, rss_bytes

    give_back()
    base_mb = rss_bytes() / 2**20
    client, sess = session_of(host, lambda: RawClient(host.port))
    client.pump(1.0)
    peak = rss_bytes()
    rid = sess.state.request_id
    upload_session(client, longest_session_file())
    pub = published_after(client, sess, rid, timeout=300.0)
    assert len(pub.run.t) == 180_001 and len(pub.single_run.t) == 180_001
    del pub  # the test's own reference: the server's memory is what is measured
    client.send("GuiUpdateMessage", uuid=client.uuid_of("GuiButtonMessage", "pin as baseline"), updates={"value": True})
    seed = client.uuid_of("GuiTextMessage", "seed")
    for k in range(1, 12):
        rid = sess.state.request_id
        client.send("GuiUpdateMessage", uuid=seed, updates={"value": str(k)})
        published_after(client, sess, rid)
        client.messages.clear()  # the client lives in this process too: what it received is not the server's
        peak = max(peak, rss_bytes())
    assert len(sess.compare.history) == 10 and sess.compare.baseline is not None
    held = sess.memory_bytes()
    time.sleep(0.5)  # deliberate: the server's threads let go of the last result's temporaries (nothing to observe)
    give_back()
    grown_mb = rss_bytes() / 2**20 - base_mb
    print(f"one tab, 12 flights of 1800 s at 0.01 s with single-rate twins: holds {held / 2**20:.0f} MB of arrays "
          f"(budget {sess.budget_bytes / 2**20:.0f} MB); server RSS {base_mb:.0f} MB -> +{grown_mb:.0f} MB "
          f"(peak +{peak / 2**20 - base_mb:.0f} MB)")
    assert held <= sess.budget_bytes
    assert grown_mb <= 250, grown_mb
    client.close()
    wait_until(lambda: sess.closed, 30.0, "the closed tab's session freed")
    give_back()
    after_mb = rss_bytes() / 2**20 - base_mb
    print(f"after the tab closed: +{after_mb:.0f} MB")
    assert after_mb <= 120, after_mb


def test_the_docs_state_the_session_budget_the_code_enforces():
    from app.guard.budget import SESSION_CAP_BYTES as SESSION_BUDGET_BYTES
    from tests.support.paths import ROOT

    text = " ".join((ROOT / "docs" / "dashboard.md").read_text().split())
    mb = SESSION_BUDGET_BYTES / 2**20
    assert f"per-session budget of {mb:.0f} MB" in text and f"8 x {mb:.0f} MB" in text
