"""What a picture of the page waits for, read from the page itself (not a sleep): the |p_E|(t) strip drawn over
the run on screen (its x range the run's span, its samples those the server sent, laid out), the 3-D scene
holding the view's paths and drawn through the camera the server put there. docs/polish/make_screenshots.py
takes every picture after these, and records beside it what the page showed (:func:`capture`); the browser
tests check the same conditions.

The page is read through viser's own test points: ``window.__viserTestpoints.uplots`` (each uPlot chart by
its GUI handle's uuid), ``__viserTestpoints.rendererInfo`` (three.js' frame count), ``__viserSceneTree``
and ``__viserMutable`` (the scene's nodes, the three.js camera and its controls).

Not a test module: imported by docs/polish/make_screenshots.py and the ``test_*.py`` modules here.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from tests.e2e.browser.pages import next_frames
from tests.support.servers import wait_until

#: the chart of a GUI plot (its uuid): x and y ranges, samples, the last x, width drawn, the axes' labels, the
#: series' labels; null until the page built it
CHART_JS = """(uuid) => { const tp = window.__viserTestpoints;
    const c = tp && tp.uplots && tp.uplots[uuid] && tp.uplots[uuid].chart;
    if (!c || !c.data || !c.data[0] || !c.data[0].length) return null;
    const x = c.data[0];
    return {x_range: [c.scales.x.min, c.scales.x.max], y_range: [c.scales.y.min, c.scales.y.max],
            samples: x.length, x_last: x[x.length - 1], width: c.bbox.width,
            x_labels: (c.axes[0]._values || []).filter(v => v !== null && v !== '').map(String),
            y_labels: (c.axes[1] && c.axes[1]._values || []).filter(v => v !== null && v !== '').map(String),
            series: c.series.map(s => s.label), data: Array.from(c.data, d => Array.from(d))}; }"""

#: the scene as the page holds it: its node names, three.js' frame count, the camera's position and look-at
#: point in the server's world frame (the scene root's rotation undone: viser's z-up world)
SCENE_JS = """() => { const tree = window.__viserSceneTree, m = window.__viserMutable, tp = window.__viserTestpoints;
    if (!tree || !m || !m.camera || !m.cameraControl || !tp || !tp.rendererInfo) return null;
    const nodes = tree.getState(), root = nodes[""];
    const q = root && root.wxyz ? root.wxyz : [1, 0, 0, 0];
    const back = (v) => { // the root's rotation (w, x, y, z) undone: v rotated by its conjugate
        const [w, x, y, z] = [q[0], -q[1], -q[2], -q[3]];
        const tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]), tz = 2 * (x * v[1] - y * v[0]);
        return [v[0] + w * tx + y * tz - z * ty, v[1] + w * ty + z * tx - x * tz, v[2] + w * tz + x * ty - y * tx]; };
    const p = m.camera.position, t = m.cameraControl.getTarget(p.clone());
    return {nodes: Object.keys(nodes), frame: tp.rendererInfo.render.frame,
            position: back([p.x, p.y, p.z]), look_at: back([t.x, t.y, t.z])}; }"""


def chart(page, handle) -> dict | None:
    """The page's uPlot chart of the GUI plot ``handle`` (CHART_JS), or None before the page built it."""
    return page.evaluate(CHART_JS, handle._impl.uuid)


def run_span(session) -> float:
    """The span [s] of the run ``session`` (an app.session.session.Session) shows: its last tick's time."""
    run = session.state.published.run
    return float(run.t[-1])


def strip_spans_run(page, session) -> dict | None:
    """The strip's chart (:func:`chart`) when it shows the run on screen: x from 0 to the run's span, the samples
    the server sent it (their last at the span), laid out with a y range of its own and y labels that differ
    (not "0" twice); else None."""
    c = chart(page, session.status.strip)
    if c is None:
        return None
    span, sent = run_span(session), session.status.strip.data
    ok = (np.allclose(c["x_range"], [0.0, span], rtol=0, atol=1e-6) and c["samples"] == len(sent[0])
          and abs(c["x_last"] - span) <= 1e-6 and c["width"] > 0 and c["y_range"][1] > c["y_range"][0]
          and len(c["x_labels"]) >= 2 and len(set(c["y_labels"])) == len(c["y_labels"]) >= 2)
    return c if ok else None


def wait_strip(page, session, timeout: float = 30.0) -> dict:
    """Until the strip shows the run on screen (:func:`strip_spans_run`) and the page has drawn it; its chart."""
    c = wait_until(lambda: strip_spans_run(page, session), timeout, "the |p_E|(t) strip over the run's span",
              lambda: f" (the page's strip: {_brief(chart(page, session.status.strip))})")
    next_frames(page)
    return c


def scene_drawn(page, session) -> dict | None:
    """The page's scene (SCENE_JS) when it holds every path the view draws and the helicopter, and its camera
    is where the server put it (the session's client camera, within a centimetre); else None."""
    from app.view.scene import PATH_NODES

    s = page.evaluate(SCENE_JS)
    if s is None:
        return None
    want = {PATH_NODES[k] for k in session.scene.handles} | {"/helicopter"}
    cam = session.client.camera
    ok = (want <= set(s["nodes"]) and np.allclose(s["position"], cam.position, rtol=0, atol=1e-2)
          and np.allclose(s["look_at"], cam.look_at, rtol=0, atol=1e-2))
    return s if ok else None


def wait_scene(page, session, timeout: float = 30.0, frames: int = 3) -> dict:
    """Until the scene holds the view's paths and camera (:func:`scene_drawn`) and three.js has drawn
    ``frames`` more frames; the scene's state."""
    s = wait_until(lambda: scene_drawn(page, session), timeout, "the scene's paths and camera on the page")
    wait_until(lambda: page.evaluate("() => window.__viserTestpoints.rendererInfo.render.frame") >= s["frame"] + frames,
          timeout, f"{frames} frames drawn with the scene's paths")
    next_frames(page)
    return s


def _brief(c: dict | None) -> str:
    return "not built" if c is None else json.dumps({k: v for k, v in c.items() if k != "data"})


def record_path(png: Path) -> Path:
    """The record of what the page showed when ``png`` was taken: ``<stem>.capture.json`` beside it."""
    return png.with_name(png.stem + ".capture.json")


def capture(page, session, png: Path, timeout: float = 30.0) -> dict:
    """The page's picture taken as ``png`` once the strip and the scene show the run on screen
    (:func:`wait_strip`, :func:`wait_scene`), and beside it (:func:`record_path`) what the page showed then:
    the mission, the run's span, the strip's x range, samples and axis labels (read from the page at capture
    time), the picture's sha256. Returns the record."""
    wait_scene(page, session, timeout)
    strip = wait_strip(page, session, timeout)
    page.screenshot(path=str(png))
    again = strip_spans_run(page, session)  # still so once taken: nothing changed it meanwhile
    assert again is not None and again["x_range"] == strip["x_range"], _brief(chart(page, session.status.strip))
    record = {"picture": png.name, "mission": session.state.published.settings.mission.name,
              "run_span_s": run_span(session), "strip_x_range": strip["x_range"], "strip_samples": strip["samples"],
              "strip_x_labels": strip["x_labels"], "strip_y_labels": strip["y_labels"],
              "sha256": hashlib.sha256(png.read_bytes()).hexdigest()}
    record_path(png).write_text(json.dumps(record, indent=1) + "\n")
    return record
