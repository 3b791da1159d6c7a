"""The dashboard in a real browser: headless Debian chromium via playwright, a real server.

One in-process server (app.server.dashboard.Dashboard, its worker a real process
running the real core) and one tab for the whole module, in the run's one browser
(tests/e2e/browser/conftest.py); ``dash`` is the session of the module's page (each tab
is its own session). The tests run in file order and each leaves that session in a
valid state for the next.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import re
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

# the fixtures (browser, host, page, dash) are tests/e2e/browser/conftest.py's; the page helpers tests/e2e/browser/pages.py's
from app.session.compare import level_norm
from tests.e2e.browser.pages import VIEWPORT, by_label, choose, input_of, next_frames, open_page, set_number, shown_norm, tab
from tests.support.servers import wait_until

H2_RE = re.compile(r"H2 norm \(alpha = 0\): ([-+0-9.eE]+)")


def flown(dash) -> np.ndarray:
    return dash.scene.view["flown"].copy()


def test_page_loads_with_tabs_and_paths(dash, page):
    tabs = page.get_by_role("tab").all_inner_texts()
    assert tabs == ["Mission", "GPS", "Sensors", "Design", "Analysis", "Compare", "Robustness", "Export"]
    assert "paper-ramp" in page.inner_text("body")
    # the scene holds the reference and the flown path of the paper-ramp run, and the GPS fixes
    pub = dash.state.published
    assert pub.settings.mission.name == "paper-ramp" and pub.run.status == "ok"
    for key in ("reference", "flown", "gps"):
        assert key in dash.scene.handles
    assert dash.scene.view["reference"].shape == (len(pub.run.t), 3)
    assert np.ptp(dash.scene.view["flown"][:, 2]) > 5.0  # the ramp climbs (z up in the view)
    assert page.locator("canvas").count() >= 1  # the pixels are checked by the PNG export test


def test_the_first_view_states_what_the_slower_gps_costs(dash, page):
    """With no click, the status line gives the multi-rate and the single-rate run's RMS and peak |p_E|
    and their ratio, read from the page and checked against core.flight.metrics of the published runs."""
    from app.session.compare import metrics_of

    pub = dash.wait_published(timeout=60)
    assert pub.single_run is not None and "single" in dash.scene.handles  # both runs flown and drawn
    page.locator("#rms-ratio").wait_for(timeout=20_000)
    multi, single = (metrics_of(r, pub.family, pub.settings.mission) for r in (pub.run, pub.single_run))
    shown = {k: float(page.locator(f"#{k}").inner_text()) for k in ("rms-multi", "rms-single", "rms-ratio")}
    assert shown["rms-multi"] == pytest.approx(multi.rms_p_E_m, rel=6e-3)
    assert shown["rms-single"] == pytest.approx(single.rms_p_E_m, rel=6e-3)
    assert shown["rms-ratio"] == pytest.approx(multi.rms_p_E_m / single.rms_p_E_m, rel=6e-3)
    assert shown["rms-ratio"] > 1.0  # the slower GPS tracks worse
    status = page.locator("p:has(#status)").first.inner_text()
    assert "with GPS every 0.4 s" in status and "single-rate" in status
    # the |p_E|(t) strip of both runs is in sight without scrolling
    title = page.locator(".u-title", has_text="|p_E|(t) [m]").first
    title.wait_for(timeout=10_000)
    box = page.locator(".uplot", has=title).first.bounding_box()
    assert box is not None and box["y"] >= 0 and box["y"] + box["height"] <= VIEWPORT["height"], box
    t, multi, single, cursor = dash.status.strip.data
    t, multi, single = (v[cursor < 0] for v in (t, multi, single))  # without the playback cursor's two samples
    k = np.searchsorted(pub.run.t, t)
    np.testing.assert_allclose(multi, np.linalg.norm(pub.run.p_E[k], axis=1), rtol=1e-12)
    np.testing.assert_allclose(single, np.linalg.norm(pub.single_run.p_E[k], axis=1), rtol=1e-12)
    # the page's plot spans the whole flight (its x scale, read from the uPlot chart itself)
    uuid = dash.status.strip._impl.uuid
    span = page.wait_for_function("""(uuid) => { const tp = window.__viserTestpoints;
        const c = tp && tp.uplots && tp.uplots[uuid] && tp.uplots[uuid].chart;
        return c && c.scales.x.max > 1 ? [c.scales.x.min, c.scales.x.max] : null; }""", arg=uuid,
                                  timeout=10_000).json_value()
    assert span == pytest.approx([0.0, float(pub.run.t[-1])], abs=1e-6)


def test_position_slider_redesigns(dash, page):
    before_norm, before_path = shown_norm(page), flown(dash)
    tab(page, "Sensors")
    t0 = time.monotonic()
    set_number(page, "GPS period [s]", 0.2)
    wait_until(lambda: shown_norm(page) != before_norm, 10.0, "the shown H2 norm changes")
    assert time.monotonic() - t0 < 10.0
    pub = dash.state.published
    assert pub.settings.design.position_period == pytest.approx(0.2)
    assert level_norm(pub.family) == pytest.approx(shown_norm(page), rel=1e-5)
    after = flown(dash)
    assert after.shape != before_path.shape or np.abs(after - before_path).max() > 1e-6


def test_fifty_slider_changes_stay_responsive(dash, page):
    tab(page, "Sensors")
    thumb = by_label(page, "GPS period [s]").locator("[role=slider]")
    start = float(thumb.get_attribute("aria-valuenow"))
    published_before = dash.published_count
    rid_before = dash.state.request_id
    thumb.focus()
    # 50 keyboard steps, paced like a fast drag; dispatched in the page, since a playwright
    # round trip per key costs more than the 100 ms a step may take here
    ms = thumb.evaluate("""async (el) => {
        const t0 = performance.now();
        const keys = Array(35).fill('ArrowRight').concat(Array(15).fill('ArrowLeft'));
        for (const k of keys) {
            el.dispatchEvent(new KeyboardEvent('keydown', {key: k, bubbles: true}));
            await new Promise(r => setTimeout(r, 40));
        }
        return performance.now() - t0; }""")
    # a stall detector, not a timing target (those live in benchmarks/bench_dashboard.py): the 50
    # timers take 2 s; the page applying the scene updates that arrive meanwhile (software WebGL on
    # the 2 cores the server and its worker share) has taken 5.8-7.8 s in CI runs
    assert ms < 20_000.0
    next_frames(page)  # the slider drawn at the last key's value
    target = float(thumb.get_attribute("aria-valuenow"))
    assert target != start
    # responsive: the HTTP server answers at once while the worker catches up
    t1 = time.monotonic()
    with urllib.request.urlopen(f"http://127.0.0.1:{dash.port}/", timeout=5) as r:
        assert r.status == 200
    assert time.monotonic() - t1 < 2.0
    wait_until(lambda: abs(dash.state.requested.design.position_period - target) < 1e-9, 5.0,
               "the server recorded the last value")
    pub = dash.wait_published(timeout=20)
    assert pub.settings.design.position_period == pytest.approx(target)
    page.get_by_text(f"GPS every {target:g} s").first.wait_for(timeout=10_000)
    assert dash.state.request_id - rid_before >= 10  # many requests arrived ...
    assert dash.published_count - published_before < dash.state.request_id - rid_before  # ... stale ones dropped


def test_bad_segment_is_refused_and_result_stays(dash, page):
    pub = dash.state.published
    norm, path = shown_norm(page), flown(dash)
    tab(page, "Mission")
    set_number(page, "flight-path angle gamma [deg]", 55)  # the family spans [-50, 50] deg
    note = page.get_by_text(re.compile("outside the designed range")).first
    note.wait_for(timeout=15_000)
    assert "flight-path angle gamma [deg] = 55 is outside the designed range [-50, 50] deg" in note.inner_text()
    assert dash.state.published is pub and shown_norm(page) == norm
    np.testing.assert_array_equal(flown(dash), path)
    set_number(page, "flight-path angle gamma [deg]", 0)
    dash.wait_published(timeout=20)
    pub = dash.state.published
    set_number(page, "duration [s]", 0)
    # the box takes LIMITS' range (app/model/state.py, one table for the GUI and the server): 0 s is refused
    page.get_by_text(re.compile(r"duration \[s\] = 0 is outside the allowed range \[0\.1, 600\] s")).first.wait_for(
        timeout=10_000)
    time.sleep(0.3)  # deliberate: nothing may be recorded or published after the refusal (no condition to wait on)
    assert dash.state.published is pub and dash.state.requested.mission.segments[0].duration == 20.0
    set_number(page, "duration [s]", 20)


def test_segment_editor_mission_file_and_playback(dash, page):
    tab(page, "Mission")
    segs0 = dash.state.requested.mission.segments
    page.get_by_role("button", name="add", exact=True).click()  # a copy of segment 1 after it, selected
    wait_until(lambda: len(dash.state.requested.mission.segments) == len(segs0) + 1, 5.0, "a segment added")
    choose(page, "kind", "helix")
    set_number(page, "yaw rate [deg/s]", 12)
    wait_until(lambda: dash.state.requested.mission.segments[1].kind == "helix"
               and abs(dash.state.requested.mission.segments[1].yaw_rate - np.radians(12)) < 1e-9,
               5.0, "segment 2 became a 12 deg/s helix")
    page.get_by_role("button", name="up", exact=True).click()
    wait_until(lambda: dash.state.requested.mission.segments[0].kind == "helix", 5.0, "the helix moved up")
    page.get_by_role("button", name="remove", exact=True).click()
    wait_until(lambda: dash.state.requested.mission.segments == segs0, 5.0, "back to the three segments")
    pub = dash.wait_published(timeout=30)
    assert pub.settings.mission.segments == segs0
    toml = (b'name = "short hop"\ndesign_speed = 2.0\n[[segment]]\nkind = "line"\nduration = 8.0\n'
            b'speed = 2.0\ngamma_deg = 10.0\n')
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": "hop.toml", "mimeType": "text/plain", "buffer": toml}])
    page.get_by_text("short hop").first.wait_for(timeout=30_000)
    pub = dash.wait_published(timeout=30)
    assert pub.settings.mission.name == "short hop" and pub.run.t[-1] == pytest.approx(8.0)
    assert pub.settings.design.speed == 2.0  # the family is designed at the file's design speed
    page.locator("label", has_text=re.compile("^play$")).first.click()
    pos = tuple(dash.scene.heli.position)
    wait_until(lambda: tuple(dash.scene.heli.position) != pos, 5.0, "the helicopter moves while playing")
    page.locator("label", has_text=re.compile("^play$")).first.click()
    choose(page, "built-in mission", "paper-helix")
    choose(page, "built-in mission", "paper-ramp")
    # the request first: wait_published waits for the newest request at the time of the call
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 10.0, "paper-ramp requested")
    pub = dash.wait_published(timeout=30)
    assert pub.settings.mission.name == "paper-ramp" and pub.settings.mission.segments == segs0


def test_screenshot_export_png(dash, page):
    import matplotlib.image as mpimg

    tab(page, "Export")
    set_number(page, "PNG width [px]", 640)
    set_number(page, "PNG height [px]", 360)
    wait_until(lambda: dash.export.render_w.value == 640 and dash.export.render_h.value == 360, 5.0, "size recorded")
    input_of(page, "file name").fill("view test/../x")
    page.get_by_role("button", name="3-D view (PNG)").click()
    pngs = wait_until(lambda: sorted(dash.export_dir.glob("*-3d.png")), 30.0, "a PNG in the export folder")
    assert re.fullmatch(r"[A-Za-z0-9._-]+-3d\.png", pngs[-1].name) and ".." not in pngs[-1].name
    img = mpimg.imread(pngs[-1])
    assert img.shape[:2] == (360, 640)
    assert float(np.var(img[..., :3])) > 0.0
    page.get_by_role("button", name="run (.npz + JSON + CSV)").click()
    npz = wait_until(lambda: [p for p in sorted(dash.export_dir.glob("*-run.npz")) if p.with_suffix(".json").is_file()],
                     15.0, "the run saved as .npz + .json")
    with np.load(npz[-1]) as data:
        assert data["x"].shape[1] >= 16 and data["t"].size == dash.state.published.run.t.size
        x = data["x"]
    # its CSV beside it: one row per tick, the truth state to the bit
    csv = wait_until(lambda: [p for p in [npz[-1].with_suffix(".csv")] if p.is_file()], 15.0, "the run's CSV")
    table = np.loadtxt(csv[0], delimiter=",", skiprows=1)
    assert table.shape[0] == x.shape[0] and np.array_equal(table[:, 1:1 + x.shape[1]], x)
    # the design as a MATLAB .mat: the library's fields of the design on screen, to the bit
    from core.multirate.design_objects import design_arrays, read_design
    from core.rotorcraft.design import design_family, linearize

    page.get_by_role("button", name="design (MATLAB .mat)").click()
    mat = wait_until(lambda: sorted(dash.export_dir.glob("*-design.mat")), 60.0, "the design file")
    back = read_design(mat[-1])
    want = design_arrays(design_family(dash.state.published.settings.design), linearize)
    for key in ("P_A", "K_B", "K_D", "alpha", "norm"):
        assert np.array_equal(back[key], want[key]), key
    # one click downloads (no notification to click), and the page names the file, never a server path
    downloads = []
    page.on("download", downloads.append)  # every export's files arrive as downloads (the run's four too)
    page.get_by_role("button", name="figures (PDF)").click()
    pdf = wait_until(lambda: sorted(dash.export_dir.glob("*-fig6.pdf")), 30.0, "the figures saved")
    assert pdf[-1].read_bytes()[:4] == b"%PDF"
    for _ in range(600):  # events reach a sync playwright page only while it waits
        got = [d for d in downloads if d.suggested_filename.endswith("-fig6.pdf")]
        if got:
            break
        page.wait_for_timeout(100)
    assert got, [d.suggested_filename for d in downloads]
    assert Path(got[-1].path()).read_bytes() == pdf[-1].read_bytes()
    wait_until(lambda: "downloaded" in page.inner_text("body"), 10.0, "the export's note")
    assert str(dash.export_dir) not in page.inner_text("body")


def test_two_browsers_are_two_sessions(dash, browser, page):
    """Each tab is its own session: A changes the GPS period, B the mission, and neither sees the
    other's change (settings, status line, Table 1 marker, 3-D paths)."""
    a, b = page, open_page(browser, dash)
    sa, sb = dash, b.mrtrack_session
    assert sa is not sb and sa.state is not sb.state and sa.scene is not sb.scene
    try:
        before_a = sa.state.published.settings
        tab(a, "Sensors")
        set_number(a, "GPS period [s]", 0.3)
        tab(b, "Mission")
        choose(b, "built-in mission", "paper-helix")
        a.get_by_text("GPS every 0.3 s").first.wait_for(timeout=15_000)
        b.get_by_text("paper-helix").first.wait_for(timeout=15_000)
        pa = wait_until(lambda: (p := sa.state.published).settings.design.position_period == 0.3 and p, 60.0, "A's 0.3 s")
        pb = wait_until(lambda: (p := sb.state.published).settings.mission.name == "paper-helix" and p, 60.0, "B's helix")
        wait_until(lambda: a.locator("#result").first.inner_text() == str(pa.request_id), 15.0, "A shows its result")
        wait_until(lambda: b.locator("#result").first.inner_text() == str(pb.request_id), 15.0, "B shows its result")
        # A kept its mission, B its GPS period; each page shows its own only
        assert pa.settings.mission == before_a.mission
        assert pb.settings.design.position_period == dash.host.start_settings.design.position_period == 0.4
        status_a, status_b = (p.locator("p:has(#status)").first.inner_text() for p in (a, b))
        assert status_a.startswith(before_a.mission.name) and status_b.startswith("paper-helix"), (status_a, status_b)
        assert before_a.mission.name != "paper-helix"
        assert "GPS every 0.3 s" not in b.inner_text("body")
        assert "GPS every 0.4 s" in b.inner_text("body")
        assert shown_norm(a) != shown_norm(b)
        # the 3-D scenes: each session's own paths (the helix spans far more than the ramp)
        ext_a = np.ptp(sa.scene.view["reference"], axis=0).max()
        ext_b = np.ptp(sb.scene.view["reference"], axis=0).max()
        assert ext_b > 2 * ext_a
    finally:
        b.context.close()
    wait_until(lambda: sb.closed, 15.0, "B's session freed when its tab closed")
    assert not sa.closed and sb.client.client_id not in dash.host.sessions


def test_shutdown_leaves_no_worker_processes(host, dash):
    pids = dash.dispatcher.worker_pids()
    assert pids, "the worker process was running"
    host.stop()
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert mp.active_children() == []
