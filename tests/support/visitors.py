"""Hostile visitors for a running dashboard, by raw websocket (tests.support.viser_wire.RawClient): the load that
took the hosted demo down, replayed against a server or a container.

- ``sessions`` tabs, each with a session file whose mission is as long as the server allows (its
  ``flight_ticks`` at the 0.01 s tick, single-rate twin on), then stepping a weight slider, each step a
  new design and two flights;
- ``big_messages`` connections that each send one message of ``big_bytes`` (49 MB: under viser's own
  50 MB limit);
- the GIF and PDF exports asked for at once;
- one tab more than the server has sessions for.

:func:`storm` runs them together and returns what each visitor saw; the caller measures the memory.
"""

from __future__ import annotations

import re
import threading
import time
from typing import Any

from tests.support.sessions import limit_session_file, upload_session
from tests.support.viser_wire import RawClient

RESULT = re.compile(r"id='result'>(\d+)<")
BUSY = "mrtrack is busy"


def _text(messages: list[dict]) -> str:
    return " ".join(str(m) for m in messages)


def _wait(client: RawClient, cond, timeout: float, what: str) -> Any:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        client.pump(0.2)
        v = cond()
        if v:
            return v
    raise AssertionError(f"not within {timeout} s: {what}")


def _newest_result(client: RawClient) -> int:
    found = RESULT.findall(_text(client.messages[-400:]))
    return int(found[-1]) if found else 0


def _click(client: RawClient, label: str) -> None:
    client.send("GuiUpdateMessage", uuid=client.uuid_of("GuiButtonMessage", label), updates={"value": True})


def _tab(port: int, i: int, ticks: int, weight_steps: int, export: str | None, out: dict,
         seated: threading.Semaphore, release: threading.Event) -> None:
    """One tab's visit; it tells ``seated`` once it has its session, and keeps it until ``release``."""
    got = out.setdefault(i, {"results": [], "errors": [], "export": None})
    client = RawClient(port)
    try:
        _wait(client, lambda: any(m.get("props", {}).get("label") == "load session TOML" for m in client.messages)
              or BUSY in _text(client.messages), 120, f"tab {i}: its GUI")
        if BUSY in _text(client.messages):
            got["errors"].append("busy page")
            return
        seated.release()
        _wait(client, lambda: _newest_result(client) > 0, 120, f"tab {i}: its first result")
        upload_session(client, limit_session_file(ticks, f"limit {ticks} tab {i}"), "limit.toml")
        want = f"limit {ticks} tab {i}"
        _wait(client, lambda: want in _text(client.messages[-400:]) and _newest_result(client) > 1, 300,
              f"tab {i}: the longest flight")
        got["results"].append(_newest_result(client))
        slider = client.uuid_of("GuiMultiSliderMessage", "position weight p_e [1/m]")
        for k in range(weight_steps):
            before = _newest_result(client)
            client.send("GuiUpdateMessage", uuid=slider, updates={"value": [round(-1.0 + 0.25 * k + 0.05 * i, 2)]})
            _wait(client, lambda before=before: _newest_result(client) > before, 300, f"tab {i}: weight step {k}")
            got["results"].append(_newest_result(client))
        if export is not None:
            n = len(client.messages)
            _click(client, export)
            done = _wait(client, lambda: [m for m in client.messages[n:] if m.get("type") in
                                          ("FileTransferStartDownload", "NotificationShowMessage")], 300,
                         f"tab {i}: the {export} export")
            got["export"] = done[0].get("type") if done[0].get("type") == "FileTransferStartDownload" else \
                f"{done[0]['props']['title']}: {done[0]['props']['body']}"
        got["notifications"] = client.notifications()
        release.wait(600)  # the session is held until the extra tabs have knocked
    except Exception as exc:  # noqa: BLE001 - what a visitor saw is the result, not a crash of the test thread
        got["errors"].append(f"{type(exc).__name__}: {exc}")
    finally:
        client.close()


def _big(port: int, nbytes: int, out: list) -> None:
    try:
        client = RawClient(port, viewer=False)
    except Exception as exc:  # noqa: BLE001 - a refused connection is a result
        out.append(f"refused: {type(exc).__name__}: {getattr(getattr(exc, 'response', None), 'status_code', exc)}")
        return
    try:
        client.ws.send(b"\x00" * nbytes)
        for _ in range(10_000):
            client.ws.recv(timeout=30)
        out.append("not closed")
    except Exception as exc:  # noqa: BLE001
        rcvd = getattr(exc, "rcvd", None)
        out.append(f"closed {rcvd.code}" if rcvd is not None else f"{type(exc).__name__}")
    finally:
        try:
            client.close()
        except Exception:  # noqa: BLE001
            pass


def storm(port: int, flight_ticks: int, sessions: int = 8, weight_steps: int = 3, big_messages: int = 30,
          big_bytes: int = 49 * 2**20, extra_tabs: int = 1) -> dict:
    """Run every visitor of the module docstring at once; returns {"tabs": {i: ...}, "big": [...], "extra": ...}."""
    tabs: dict[int, dict] = {}
    exports = {0: "maneuver (GIF)", 1: "figures (PDF)"}
    seated, release = threading.Semaphore(0), threading.Event()
    threads = [threading.Thread(target=_tab, args=(port, i, flight_ticks, weight_steps, exports.get(i), tabs, seated,
                                                   release)) for i in range(sessions)]
    for t in threads:
        t.start()
        time.sleep(0.5)
    big: list[str] = []
    bigs = [threading.Thread(target=_big, args=(port, big_bytes, big)) for _ in range(big_messages)]
    for t in bigs:
        t.start()
    for _ in range(sessions):  # every tab holds its session before the extra ones knock
        if not seated.acquire(timeout=180):
            break
    extra = []
    for _ in range(extra_tabs):
        c = RawClient(port)
        try:
            c.pump(5.0)
            extra.append(BUSY in _text(c.messages))
        finally:
            c.close()
    for t in bigs:
        t.join(900)
    deadline = time.monotonic() + 900
    while any(t.is_alive() and tabs.get(i, {}).get("notifications") is None for i, t in enumerate(threads)):
        if time.monotonic() > deadline:
            break
        time.sleep(0.2)  # each tab at the end of its visit (or failed), holding its session
    release.set()
    for t in threads:
        t.join(60)
    return {"tabs": tabs, "big": big, "extra": extra}
