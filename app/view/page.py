"""The page's own script: ``static/mrtrack-page.js``, served beside viser's page and loaded by it.

viser serves its page (one index.html) from the websocket's port, through websockets' ``process_request``;
the server floor installs :func:`serve_page` in front of it (app.guard.websocket_limits' ``pages``):

- :data:`SCRIPT_URL` answers with the script (``text/javascript``, read once from the package's web assets);
- viser's index.html gets one ``<script src=... defer>`` right after its ``<head>`` (the first ``<head>``
  of the file: the document's own, before any of viser's scripts), gzip-encoded again when viser's
  answer was; an answer without that tag (another viser), and every other request, pass unchanged.

The tag is a constant: nothing from the request or the server goes into the page. What the script does
(the keyboard and a click on every slider, their ARIA roles, the tab bar in one row, viser's settings
icon hidden) is said in its own comments; it changes no value itself: a slider it moves sends its
value through viser's own path, and the server checks it as any other (app.guard.client_guard).
"""

from __future__ import annotations

import functools
import gzip
import http
from typing import Any, Callable

from websockets.datastructures import Headers
from websockets.http11 import Response

from app.view.scene import static_asset

__all__ = ["SCRIPT_NAME", "SCRIPT_URL", "SCRIPT_TAG", "serve_page", "with_script"]

SCRIPT_NAME = "mrtrack-page.js"  # in static/ (installed as app/static)
SCRIPT_URL = "/" + SCRIPT_NAME
SCRIPT_TAG = f'<script src="{SCRIPT_URL}" defer></script>'.encode()
_INDEX_PATHS = ("/", "/index.html")
_HEAD = b"<head>"


@functools.lru_cache(maxsize=1)
def script_bytes() -> bytes:
    return static_asset(SCRIPT_NAME).read_bytes()


def _script_response() -> Response:
    body = script_bytes()
    headers = Headers({"Content-Type": "text/javascript; charset=utf-8", "Content-Length": str(len(body)),
                       "Cache-Control": "no-cache", "X-Content-Type-Options": "nosniff"})
    return Response(http.HTTPStatus.OK.value, "OK", headers, body)


@functools.lru_cache(maxsize=4)
def with_script(html: bytes, gzipped: bool = False) -> bytes:
    """viser's index.html (``gzipped``: as gzip) with :data:`SCRIPT_TAG` after its first ``<head>``, encoded
    as it came; unchanged when it has no ``<head>``. Kept for the few bodies viser serves (the same bytes
    every time)."""
    text = gzip.decompress(html) if gzipped else html
    at = text.find(_HEAD)
    if at < 0:
        return html
    at += len(_HEAD)
    out = text[:at] + SCRIPT_TAG + text[at:]
    return gzip.compress(out, mtime=0) if gzipped else out


def _index_response(answer: Any) -> Any:
    """viser's answer to a request of its page, with the script's tag; anything else it answered unchanged."""
    if not isinstance(answer, Response) or answer.status_code != http.HTTPStatus.OK:
        return answer
    if not answer.headers.get("Content-Type", "").startswith("text/html"):
        return answer
    encoding = answer.headers.get("Content-Encoding", "identity")
    if encoding not in ("identity", "gzip"):
        return answer
    body = with_script(bytes(answer.body), encoding == "gzip")
    headers = Headers(answer.headers)
    del headers["Content-Length"]  # (a Headers' item assignment adds a value: the old length goes first)
    headers["Content-Length"] = str(len(body))
    return Response(answer.status_code, answer.reason_phrase, headers, body)


def serve_page(request: Any, viser_answer: Callable[[], Any]) -> Any:
    """The answer to a plain HTTP request (app.guard.websocket_limits' ``pages`` filter): the script at
    :data:`SCRIPT_URL`, viser's page with the script's tag, viser's answer to anything else."""
    path = str(getattr(request, "path", "")).partition("?")[0]
    if path == SCRIPT_URL:
        return _script_response()
    answer = viser_answer()
    return _index_response(answer) if path in _INDEX_PATHS else answer
