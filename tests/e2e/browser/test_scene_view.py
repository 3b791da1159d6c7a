"""The 3-D view's exaggerated deviation and the maneuver GIF in a real browser:
headless Debian chromium, a real server (the fixtures of tests/e2e/browser/conftest.py, a server and a
page of this module's own). The tests run in file order; each leaves the dashboard as it found it."""

from __future__ import annotations

import io
import re
import time

import numpy as np

# host, page, dash: tests/e2e/browser/conftest.py's fixtures (module-scoped: this module gets its own server and page)
from tests.e2e.browser.pages import VIEWPORT, set_number, tab
from tests.support.servers import wait_until


def drawn(run, k: float) -> np.ndarray:
    """The flown path as the view must draw it at ``k``, computed here: ref + k (p - ref), in the view frame."""
    ref, p = np.asarray(run.p_ref, float), np.asarray(run.x, float)[:, 6:9]
    out = p if k == 1 else ref + k * (p - ref)
    return np.column_stack([out[:, 0], -out[:, 1], -out[:, 2]])


def toggle(page, dash, want: bool) -> None:
    page.locator("label", has_text=re.compile(r"^exaggerate deviation x20$")).first.click()
    wait_until(lambda: dash.playback.exaggerate.value is want and dash.scene.k == (20.0 if want else 1.0), 10.0,
               f"exaggeration {'on' if want else 'off'}")


def test_the_deviation_is_drawn_x20_by_default_and_true_scale_is_one_click_away(dash, page):
    pub = dash.wait_published(timeout=60)
    assert dash.playback.exaggerate.value is True and dash.scene.k == 20.0
    np.testing.assert_allclose(dash.scene.view["flown"], drawn(pub.run, 20.0), atol=1e-9)
    np.testing.assert_allclose(dash.scene.view["single"], drawn(pub.single_run, 20.0), atol=1e-9)
    # the view says so, under its legend, clear of the GUI panel
    note = page.locator("#scale3d")
    note.wait_for(timeout=10_000)
    assert "deviation from the reference x20" in note.inner_text()
    legend, box = page.locator("#legend3d").bounding_box(), note.bounding_box()
    assert box["y"] >= legend["y"] + legend["height"] and box["x"] + box["width"] < VIEWPORT["width"] - 420
    # true scale: every path as flown, the helicopter where it flew, the note gone
    set_number(page, "time [s]", 20)
    wait_until(lambda: abs(float(dash.playback.time_slider.value) - 20) < 1e-9, 5.0, "t = 20 s")
    toggle(page, dash, False)
    assert np.array_equal(dash.scene.view["flown"], drawn(pub.run, 1.0))
    assert np.array_equal(dash.scene.view["single"], drawn(pub.single_run, 1.0))
    i = int(np.searchsorted(pub.run.t, 20.0))
    np.testing.assert_allclose(dash.scene.heli.position, drawn(pub.run, 1.0)[i], atol=1e-5)
    wait_until(lambda: not page.locator("#scale3d").is_visible(), 10.0, "the note hidden at true scale")
    # and back
    toggle(page, dash, True)
    np.testing.assert_allclose(dash.scene.heli.position, drawn(pub.run, 20.0)[i], atol=1e-5)
    page.locator("#scale3d").wait_for(state="visible", timeout=10_000)
    # a new result is drawn exaggerated too (here: another seed)
    tab(page, "Sensors")
    rid = dash.state.request_id
    set_number(page, "seed", 3)
    pub = dash.wait_published(rid + 1, timeout=90)
    np.testing.assert_allclose(dash.scene.view["flown"], drawn(pub.run, 20.0), atol=1e-9)
    set_number(page, "time [s]", 0)


def test_gif_export_follows_the_helicopter(dash, page):
    """One click: a 40-frame GIF whose camera follows the helicopter (at the centre of every frame, the
    ground and the paths moving under it); the click-to-download time is printed (benchmarks/bench_gif.py
    measures it; here only a generous bound)."""
    from PIL import Image

    from core import style

    dash.wait_published(timeout=60)
    tab(page, "Export")
    set_number(page, "PNG width [px]", 1280)
    set_number(page, "PNG height [px]", 720)
    wait_until(lambda: dash.export.render_w.value == 1280 and dash.export.render_h.value == 720, 5.0, "the size recorded")
    renders = []
    orig = dash.export.render_view
    dash.export.render_view = lambda *a, **k: renders.append(a) or orig(*a, **k)  # the GIF asks the browser for none
    try:
        button = page.get_by_role("button", name="maneuver (GIF)").element_handle()
        button.scroll_into_view_if_needed()
        with page.expect_download(timeout=120_000) as info:
            t0 = time.perf_counter()
            button.evaluate("el => el.click()")  # the page's click (benchmarks/bench_gif.py measures alike)
        download = info.value
        data = open(download.path(), "rb").read()
        dt = time.perf_counter() - t0
    finally:
        dash.export.render_view = orig
    print(f"\nGIF export: click to download {dt:.2f} s ({len(data) / 1e6:.2f} MB)")
    assert download.suggested_filename.endswith("-maneuver.gif")
    assert not renders
    assert dt < 60.0  # a sanity bound only (the target, 10 s, is the benchmark's)
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "GIF" and im.n_frames == 40 and im.size == (640, 360)
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    for k, (a, b) in enumerate(zip(frames, frames[1:])):
        assert np.mean(np.any(a != b, axis=-1)) > 0.005, f"frames {k} and {k + 1} alike"
    body = np.array(style.RGB["multirate"])
    for f in frames[::13]:  # the helicopter (its red body) at the centre of the frame
        patch = f[150:210, 270:370]
        assert np.sum(np.all(np.abs(patch - body) < 70, axis=-1)) > 30
    # the title band (dark text on white) and the legend (the runs' colours) at the bottom left
    assert np.mean(np.all(frames[0][:36, 100:540] < 90, axis=-1)) > 0.01
    legend = frames[0][200:, :260]
    for role in ("reference", "multirate", "single"):
        assert np.sum(np.all(np.abs(legend - np.array(style.RGB[role])) < 30, axis=-1)) > 10, role
    # the browser's view is as it was: the helicopter at the slider's time
    pub = dash.state.published
    i = int(np.clip(np.searchsorted(pub.run.t, float(dash.playback.time_slider.value)), 0, len(pub.run.t) - 1))
    np.testing.assert_allclose(dash.scene.heli.position, drawn(pub.run, dash.scene.k)[i], atol=1e-5)
