"""A raw viser websocket client for the hostile-client tests: websockets + msgpack, no browser.

It speaks viser 1.1's protocol as the browser does: subprotocol ``viser-v<version>``;
client-to-server messages are one msgpack map each, ``{"type": <message class name>, ...fields}``;
server-to-client frames are [8 bytes inner size][8 bytes compressed size][zstd(msgpack
{"messages": [...]})][binary buffers]. Anything a hostile user could type into a script.
"""

from __future__ import annotations

import time

import msgspec
import viser
import zstandard
from websockets.sync.client import connect


class RawClient:
    def __init__(self, port: int, viewer: bool = True) -> None:
        self.ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"],
                          max_size=None, open_timeout=10)
        self.messages: list[dict] = []
        self._zstd = zstandard.ZstdDecompressor()
        if viewer:  # what the page sends first; viser lists the connection as a client after it
            self.send("ViewerCameraMessage", wxyz=(1.0, 0.0, 0.0, 0.0), position=(10.0, 10.0, 10.0), fov=1.0,
                      near=0.01, far=1000.0, image_height=600, image_width=800, look_at=(0.0, 0.0, 0.0),
                      up_direction=(0.0, 0.0, 1.0))

    def close(self) -> None:
        self.ws.close()

    def send(self, type: str, **fields) -> None:
        self.ws.send(msgspec.msgpack.encode({"type": type, **fields}))

    def choose(self, label: str, value: str) -> int:
        """Send ``value`` for the dropdown labelled ``label``; returns the message count before (for
        :meth:`notifications` since then)."""
        n = len(self.messages)
        self.send("GuiUpdateMessage", uuid=self.uuid_of("GuiDropdownMessage", label), updates={"value": value})
        return n

    def pump(self, seconds: float) -> list[dict]:
        """Read and decode what the server sends for ``seconds``; returns the new messages."""
        new: list[dict] = []
        deadline = time.monotonic() + seconds
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                raw = self.ws.recv(timeout=left)
            except TimeoutError:
                break
            n_inner = int.from_bytes(raw[:8], "little")
            n_comp = int.from_bytes(raw[8:16], "little")
            inner = self._zstd.decompress(raw[16:16 + n_comp], max_output_size=n_inner)
            new.extend(msgspec.msgpack.decode(inner)["messages"])
        self.messages.extend(new)
        return new

    def uuid_of(self, type: str, label: str) -> str:
        """The uuid of the GUI control of message type ``type`` labelled ``label`` (as the page learns it)."""
        for m in self.messages:
            if m.get("type") == type and m.get("props", {}).get("label") == label:
                return m["uuid"]
        raise KeyError(f"no {type} labelled {label!r} among {len(self.messages)} messages")

    def notifications(self, since: int = 0) -> list[str]:
        return [f"{m['props']['title']}: {m['props']['body']}" for m in self.messages[since:]
                if m.get("type") == "NotificationShowMessage"]

    def updates_for(self, uuid: str, since: int = 0) -> list[dict]:
        return [m["updates"] for m in self.messages[since:]
                if m.get("type") == "GuiUpdateMessage" and m.get("uuid") == uuid]
