"""Dashboard sessions driven by raw websocket clients: a viewer with its session, the refusals it got, the
render the 3-D export asks of it, and session files to upload (the longest flight the limits allow)."""

from __future__ import annotations

import dataclasses
import time
import uuid

from tests.support.servers import session_of
from tests.support.viser_wire import RawClient


def raw_session(host) -> RawClient:
    """A raw client that is a viewer, with its session (``.session``) built and its first result
    published, and the page's state received."""
    client, session = session_of(host, lambda: RawClient(host.port))
    client.session = session
    client.pump(1.0)
    return client


def refusals_since(dash, n: int) -> list[str]:
    return [r for _, r in list(dash.guard.refusals)[n:]]


def render_request(client: RawClient, since: int, timeout: float = 20.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = [m for m in client.messages[since:] if m.get("type") == "GetRenderRequestMessage"]
        if got:
            return got[-1]
        client.pump(0.1)
    raise AssertionError("no render request reached the client")


def png(width: int, height: int) -> bytes:
    import numpy as np

    from app.view.files import png_bytes

    return png_bytes(np.full((height, width, 4), 200, dtype=np.uint8))


def longest_session_file() -> bytes:
    """An 1800 s mission (three 600 s segments, the editor's limit each) at the 0.01 s tick, single-rate on:
    the largest result the limits allow. Noise off: with the paper's noise at this tick the flight
    diverges before its end (a shorter run), and noise does not change what a run holds."""
    from app.model.session_file import session_toml
    from app.model.state import Settings
    from core.flight.mission import Mission, Segment

    s = Settings.initial()
    m = Mission("longest", tuple(Segment("line", 600.0, 1.0) for _ in range(3)), design_speed=1.0)
    s = dataclasses.replace(s, mission=m, design=dataclasses.replace(s.design, base_period=0.01, position_period=0.4),
                            noise=False, single_rate=True)
    return session_toml(s).encode()


def upload_session(client: RawClient, content: bytes) -> None:
    button = client.uuid_of("GuiUploadButtonMessage", "load session TOML")
    tid = str(uuid.uuid4())
    client.send("FileTransferStartUpload", source_component_uuid=button, transfer_uuid=tid, filename="long.toml",
                mime_type="text/plain", part_count=1, size_bytes=len(content))
    client.send("FileTransferPart", source_component_uuid=button, transfer_uuid=tid, part_index=0, content=content)
