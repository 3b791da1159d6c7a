"""viser's websocket server held to the memory budget: the size of a browser's message, the number of
connections, and the one larger message a render reply may be.

viser starts its server with ``websockets.asyncio.server.serve(..., max_size=50 MB)`` and takes any
number of connections: 30 connections that each sent one 49 MB message took 1.5 GB before any check of
ours ran (websockets assembles a message whole before handing it on). viser has no option for either,
so :func:`install` wraps that ``serve`` (looked up by viser at the call, once per server) before the
dashboard makes its ViserServer:

- ``max_size``: a browser's message is at most ``max_message_bytes`` (app.guard.budget.MESSAGE_BYTES);
  a larger one closes that connection with code 1009 ("message too big") as it arrives, before it
  is kept. ``max_queue``: at most :data:`MAX_QUEUE` messages wait per connection;
- a websocket upgrade past ``max_connections`` open connections is answered with HTTP 503 and a
  line that says why (plain page loads are not counted);
- :func:`allow_render` raises one connection's limit to the render reply's size while the server
  waits for that reply (app.guard.client_guard.ClientGuard.expect_render), and puts it back after.
  websockets reads a frame's limit when the frame's first bytes arrive, so the raise holds for the
  reply, which the browser sends only after the server asked for it;
- ``pages``: a plain HTTP request (a page or an asset, never a websocket upgrade) goes to this
  filter, when given, with a function that answers it as viser would; what the filter returns is
  the answer. The server floor installs the page's own script this way (app.view.page); this floor
  knows nothing of what it serves.
"""

from __future__ import annotations

import http
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import websockets.asyncio.server as ws_server

__all__ = ["WebsocketLimits", "install", "allow_render"]

#: messages that may wait, per connection, for viser's consumer (websockets' default is 16)
MAX_QUEUE = 4
_serve = ws_server.serve  # websockets' own, wrapped by :func:`install`


#: a filter of the plain HTTP requests: (the request, a function giving viser's answer) -> the answer
PageFilter = Callable[[Any, Callable[[], Any]], Any]


@dataclass(frozen=True)
class WebsocketLimits:
    max_message_bytes: int
    max_connections: int
    pages: PageFilter | None = None  # the plain HTTP requests' filter (module docstring)


_limits: WebsocketLimits | None = None


def _limited_serve(handler: Any, *args: Any, **kwargs: Any) -> Any:
    """websockets' ``serve`` with the installed limits (used by viser's server thread)."""
    limits = _limits
    if limits is None:
        return _serve(handler, *args, **kwargs)
    inner = kwargs.get("process_request")

    def process_request(connection: Any, request: Any) -> Any:
        if request.headers.get("Upgrade", "").lower() == "websocket":
            open_now = len(connection.server.connections)
            if open_now >= limits.max_connections:
                return connection.respond(http.HTTPStatus.SERVICE_UNAVAILABLE,
                                          f"mrtrack: the server is full ({open_now} connections, the limit is "
                                          f"{limits.max_connections} for its memory budget); try again later\n")
            return inner(connection, request) if inner is not None else None

        def viser_answer() -> Any:
            return inner(connection, request) if inner is not None else None

        return limits.pages(request, viser_answer) if limits.pages is not None else viser_answer()

    kwargs.update(max_size=limits.max_message_bytes, max_queue=MAX_QUEUE, process_request=process_request)
    return _serve(handler, *args, **kwargs)


def install(limits: WebsocketLimits) -> None:
    """Hold every websocket server started from now on in this process to ``limits`` (module docstring)."""
    global _limits
    _limits = limits
    ws_server.serve = _limited_serve  # type: ignore[misc, assignment]  # a deliberate patch of websockets' class by a function


def _protocol(viser_server: Any, client_id: int) -> Any | None:
    """The sans-I/O protocol of ``client_id``'s websocket (viser keeps the connections by client id), or None."""
    live = getattr(getattr(viser_server, "_websock_server", None), "_live_connections", None) or {}
    return getattr(live.get(client_id), "protocol", None)


@contextmanager
def allow_render(viser_server: Any, client_id: int, nbytes: int) -> Iterator[None]:
    """While the block runs, ``client_id``'s connection may send one message of up to ``nbytes``."""
    protocol = _protocol(viser_server, client_id)
    before = getattr(protocol, "max_message_size", None)
    if protocol is not None and before is not None:
        protocol.max_message_size = max(int(nbytes), before)
    try:
        yield
    finally:
        if protocol is not None and before is not None:
            protocol.max_message_size = before
