"""The page's script (app/view/page.py): viser's own index.html gets one script tag, the script is served as
JavaScript from the checkout's static/, and every other answer of viser's passes unchanged. No server: the
filter is called as the websocket wrapper calls it (app.guard.websocket_limits), on websockets' own requests
and responses and the index.html of the installed viser."""

from __future__ import annotations

import gzip
from pathlib import Path

import viser
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

from app.view.page import SCRIPT_TAG, SCRIPT_URL, serve_page, with_script
from tests.support.paths import ROOT

VISER_INDEX = Path(viser.__file__).resolve().parent / "client" / "build" / "index.html"


def viser_answer(body: bytes, gzipped: bool, content_type: str = "text/html; charset=utf-8", status: int = 200):
    """An answer as viser's page server makes it (viser.infra._infra: its content type, length and encoding)."""
    payload = gzip.compress(body) if gzipped else body
    headers = Headers({"Content-Type": content_type, "Content-Length": str(len(payload)),
                       "Content-Encoding": "gzip" if gzipped else "identity"})
    return Response(status, "OK" if status == 200 else "NOT FOUND", headers, payload)


def request(path: str) -> Request:
    return Request(path, Headers({"Host": "127.0.0.1"}))


def test_viser_s_page_gets_one_script_tag_right_after_its_head():
    html = VISER_INDEX.read_bytes()
    out = with_script(html)
    head = html.index(b"<head>") + len(b"<head>")
    assert out == html[:head] + SCRIPT_TAG + html[head:]  # nothing else changed
    assert out.count(b"<script") == html.count(b"<script") + 1 and out.count(SCRIPT_TAG) == 1
    assert SCRIPT_TAG == b'<script src="/mrtrack-page.js" defer></script>'
    assert gzip.decompress(with_script(gzip.compress(html), True)) == out
    assert with_script(b"<html><body>no head</body></html>") == b"<html><body>no head</body></html>"


def test_the_filter_serves_the_script_and_the_page_and_passes_the_rest():
    html = VISER_INDEX.read_bytes()
    script = (ROOT / "static" / "mrtrack-page.js").read_bytes()
    asked: list[str] = []

    def answer_for(path: str, gzipped: bool = False):
        def viser() -> Response:
            asked.append(path)
            return viser_answer(html, gzipped)
        return viser

    # the script: JavaScript, from static/, without asking viser
    r = serve_page(request(SCRIPT_URL), answer_for(SCRIPT_URL))
    assert r.status_code == 200 and r.body == script and asked == []
    assert r.headers["Content-Type"] == "text/javascript; charset=utf-8"
    assert r.headers["X-Content-Type-Options"] == "nosniff" and int(r.headers["Content-Length"]) == len(script)
    # the page, as viser answered it (plain or gzip), with the tag and its new length
    for path in ("/", "/index.html", "/?sessionid=1"):
        for gzipped in (False, True):
            r = serve_page(request(path), answer_for(path, gzipped))
            body = gzip.decompress(r.body) if gzipped else r.body
            assert body == with_script(html), (path, gzipped)
            assert r.headers.get_all("Content-Length") == [str(len(r.body))]
            assert r.headers["Content-Encoding"] == ("gzip" if gzipped else "identity")
    # anything else viser answers passes as it is: another file, a 404, a page that is not HTML, no answer
    for path, answer in (("/assets/x.js", viser_answer(b"x", False, "application/javascript")),
                         ("/", viser_answer(b"NOT FOUND", False, status=404)),
                         ("/", viser_answer(b"{}", False, "application/json"))):
        assert serve_page(request(path), lambda answer=answer: answer) is answer
    assert serve_page(request("/"), lambda: None) is None
