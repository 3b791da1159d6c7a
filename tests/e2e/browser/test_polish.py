"""Dashboard correctness and polish in a real browser: headless Debian chromium, a real server.

One server and one tab for the module (tests/e2e/browser/conftest.py's fixtures), as tests/e2e/browser/test_dashboard.py;
the tests run in file order and each leaves the dashboard in a valid state for the next.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

# browser, host, page, dash: tests/e2e/browser/conftest.py's fixtures (module-scoped: this module gets its own
# server and page)
from app.session.compare import level_norm
from tests.e2e.browser.pages import VIEWPORT, by_label, choose, input_of, next_frames, open_page, set_number, tab
from tests.support.servers import wait_until


def box_value(page, label: str) -> float:
    return float(input_of(page, label).input_value())


def wait_box(page, label: str, value: float, timeout: float = 10.0) -> None:
    wait_until(lambda: abs(box_value(page, label) - value) < 1e-9, timeout, f"the {label} box shows {value}",
               lambda: f" (shows {input_of(page, label).input_value()!r})")


def notification(page, pattern: str):
    note = page.get_by_text(re.compile(pattern)).first
    note.wait_for(timeout=15_000)
    return note.inner_text()


def close_notifications(page) -> None:
    for b in page.locator(".mantine-Notification-closeButton, .mantine-Notifications-root button").all():
        try:
            b.click(timeout=500)
        except Exception:
            pass


# -- one range table ---------------------------------------------------------------------
FIRST_GRID: dict = {}  # the paper-ramp grid of the first result, for the names test's return to it


def test_every_control_range_is_the_server_limit(dash):
    from app.model.state import LIMITS, NOISE_FIELDS

    FIRST_GRID.update(width=dash.scene.grid.width, section=dash.scene.grid.section_size)

    base = dash.state.requested.design.base_period
    lo, hi = LIMITS["position_ticks"]
    assert (dash.sensors.pos_period.min, dash.sensors.pos_period.max) == pytest.approx((lo * base, hi * base))
    from core.rotorcraft.family import DesignConfig

    # the typed boxes take LIMITS' ranges (each hint names its range); the flight-path angle's, the design
    # grid's (core's DesignConfig default, -50 to 50 deg), which lies within LIMITS'
    for key, h in dash.mission.seg_fields.items():
        lo, hi = dash.mission.field_range(key)
        if key == "gamma_deg":
            grid = DesignConfig().alpha_grid_deg
            assert (lo, hi) == (min(grid), max(grid)) and LIMITS[key][0] <= lo < hi <= LIMITS[key][1]
            assert f"{lo:g} to {hi:g} deg" in h.hint
        else:
            assert (lo, hi) == LIMITS[key], key
    assert "{:g} to {:g} m/s".format(*LIMITS["speed"]) in dash.mission.design_speed.hint
    for (label, _), h in zip(NOISE_FIELDS, dash.sensors.noise_fields.values()):
        assert "{:g} to {:g}".format(*LIMITS[label]) in h.hint
    assert "{} to {}".format(*LIMITS["seed"]) in dash.sensors.seed.hint
    assert (dash.export.render_w.min, dash.export.render_w.max) == LIMITS["png_px"] \
        == (dash.export.render_h.min, dash.export.render_h.max)


def test_gps_period_above_the_maximum_is_refused_not_clamped(dash, page):
    tab(page, "Sensors")
    accepted = dash.state.requested.design.position_period
    rid = dash.state.request_id
    set_number(page, "GPS period [s]", 3.0)  # past the maximum (2 s), Enter, then click elsewhere
    text = notification(page, r"GPS period \[s\] = 3(\.0)? is outside the offered range")
    assert "[0.02, 2]" in text
    wait_box(page, "GPS period [s]", accepted)  # back to the last accepted value
    page.locator("body").click(position={"x": 200, "y": 400})  # blur: the box must not send a clamped 2.0
    time.sleep(1.0)  # deliberate: time for a clamped value to arrive, were one sent (none may be)
    assert dash.state.request_id == rid and dash.state.requested.design.position_period == accepted
    assert f"every {accepted:g} s" in page.inner_text("body")
    set_number(page, "GPS period [s]", 2.0)  # the slider's maximum is accepted
    wait_until(lambda: dash.state.requested.design.position_period == 2.0, 5.0, "2 s recorded")
    pub = dash.wait_published(timeout=90)
    assert pub.settings.design.position_period == 2.0
    set_number(page, "GPS period [s]", 0.4)
    dash.wait_published(dash.state.request_id, timeout=60)
    close_notifications(page)


# -- a refused edit reverts and blocks nothing; another session sees none of it ------------
def test_refused_edit_reverts_and_blocks_nothing(dash, browser, page):  # noqa: F811
    other = open_page(browser, dash)
    other_settings = other.mrtrack_session.state.requested
    try:
        tab(page, "Mission")
        tab(other, "Mission")
        pub = dash.state.published
        set_number(page, "flight-path angle gamma [deg]", 55)  # the design range is -50..50 deg
        text = notification(page, "outside the designed range")
        assert "flight-path angle gamma [deg] = 55 is outside the designed range [-50, 50] deg" in text
        assert "gamma_deg" not in text
        for p in (page, other):
            wait_box(p, "flight-path angle gamma [deg]", 0.0)
        assert dash.state.requested.mission == pub.settings.mission  # never recorded
        assert "| 55 |" not in page.inner_text("body")
        # a valid edit of another field goes through at once
        tab(page, "Sensors")
        set_number(page, "GPS period [s]", 0.2)
        pub2 = wait_until(lambda: (p := dash.state.published) is not pub and p.settings.design.position_period == 0.2
                          and p, 60.0, "the 0.2 s design published")
        assert pub2.settings.mission == pub.settings.mission
        page.get_by_text("GPS every 0.2 s").first.wait_for(timeout=10_000)
        assert dash.state.last_error is None or "0.2" not in dash.state.last_error
        # the other tab is another session: none of this reached it
        assert other.mrtrack_session.state.requested == other_settings
        assert "GPS every 0.4 s" in other.inner_text("body")
        wait_box(other, "flight-path angle gamma [deg]", 0.0)
    finally:
        other.context.close()


def test_worker_refusal_reverts_the_request(dash):
    """A request the worker refuses (here: a mission whose flight the design cannot fly, sent past the
    GUI's own check) returns the request and the controls to the last accepted settings."""
    import dataclasses
    import math

    from core.flight.mission import Segment

    pub = dash.wait_published(timeout=60)
    bad = dataclasses.replace(pub.settings.mission, segments=(Segment("line", 5.0, 1.0, gamma=math.radians(70)),))
    rid = dash.state.request(dataclasses.replace(pub.settings, mission=bad))
    wait_until(lambda: dash.state.requested == pub.settings, 30.0, "the request reverted",
               lambda: f" (last error {dash.state.last_error!r})")
    assert dash.state.request_id == rid and dash.state.published is pub
    assert "segment 1: flight-path angle 70 deg" in dash.state.last_error
    assert dash.mission.seg_fields["gamma_deg"].value == "0" and "(5 s)" not in dash.mission.segments_md.content


# -- the camera framed to every new mission --------------------------------------------------
def the_client(dash):
    """The one browser connected in these tests (the module's page)."""
    clients = list(dash.server.get_clients().values())
    assert len(clients) == 1, f"{len(clients)} browsers connected"
    return clients[0]


_REPORTS: dict = {}  # id(client) -> (client, the camera poses its browser reported)


def camera_reports(client) -> list:
    """The (position, look_at) of every camera message ``client``'s browser sent since the first call."""
    if id(client) not in _REPORTS:
        reports: list = []

        async def record(camera):  # on the server's event loop, right after it took the browser's message
            reports.append((np.array(camera.position), np.array(camera.look_at)))

        client.camera.on_update(record)
        _REPORTS[id(client)] = (client, reports)
    return _REPORTS[id(client)][1]


def move_camera(page, dash, position, look_at) -> None:
    """Set the browser's camera from the server, then until the browser reports it there and has drawn
    a frame through it (the server's own camera handle takes the new pose at once, before the browser)."""
    client = the_client(dash)
    reports = camera_reports(client)
    n = len(reports)
    client.camera.position = tuple(position)
    client.camera.look_at = tuple(look_at)
    wait_until(lambda: any(np.allclose(p, position, atol=1e-2) and np.allclose(q, look_at, atol=1e-2)
                           for p, q in reports[n:]), 10.0, "the browser's camera at the new pose",
               lambda: f" (reported {reports[n:][-3:]})")
    next_frames(page)


def seen(dash, points) -> np.ndarray:
    """Normalized image coordinates of ``points`` through the camera the browser reports."""
    from app.view.scene import project

    cam = the_client(dash).camera
    return project(points, cam.position, cam.look_at, cam.fov, cam.aspect)


def free_x() -> float:
    """The right end, in normalized x, of the part of the window the GUI panel does not cover."""
    from app.view.scene import PANEL_PX

    return 1.0 - 2.0 * PANEL_PX / VIEWPORT["width"]


def in_free_view(uv: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(uv)) and np.all(uv[:, 0] >= -1) and np.all(uv[:, 0] <= free_x())
                and np.all(np.abs(uv[:, 1]) <= 1))


def path_pixels(page, legend_too: bool = False, roles=("multirate", "gps")) -> np.ndarray:
    """(row, col) of the screenshot's pixels in the flown path's or the GPS fixes' colour, outside the
    legend and viser's axes gizmo (bottom left)."""
    import io

    import matplotlib.image as mpimg

    from core import style

    img = (mpimg.imread(io.BytesIO(page.screenshot()), format="png")[..., :3] * 255).astype(int)
    mask = np.zeros(img.shape[:2], bool)
    for role in roles:
        mask |= np.all(np.abs(img - np.array(style.RGB[role])) < 40, axis=-1)
    box = page.locator("#legend3d").bounding_box()
    if not legend_too:
        mask[max(0, int(box["y"]) - 2): int(box["y"] + box["height"]) + 2,
             max(0, int(box["x"]) - 2): int(box["x"] + box["width"]) + 2] = False
    mask[-80:, :70] = False
    mask[:, VIEWPORT["width"] - 420:] = False  # the GUI panel (its checkboxes and notifications)
    return np.argwhere(mask)


def test_every_new_mission_is_framed(dash, page):
    tab(page, "Mission")
    rid = dash.state.request_id
    choose(page, "built-in mission", "paper-helix")
    pub = dash.wait_published(rid + 1, timeout=120)
    assert pub.settings.mission.name == "paper-helix"
    pts = dash.scene.points()
    # the browser's own camera (reported back to the server) sees the whole helix, left of the panel
    wait_until(lambda: in_free_view(seen(dash, pts)), 10.0, "the helix in the browser's view",
               lambda: f" (camera {the_client(dash).camera.position}, {the_client(dash).camera.look_at})")
    panel_left = VIEWPORT["width"] - 420  # nothing of the path runs under the panel's edge or the window's

    def framed(px) -> bool:
        rows, cols = px[:, 0], px[:, 1]
        return len(px) > 300 and bool(cols.max() < panel_left - 3 and cols.min() > 3 and rows.min() > 3
                                      and rows.max() < VIEWPORT["height"] - 3)

    # the browser draws the new mission through the new camera a moment after the server set them
    px = wait_until(lambda: framed(px := path_pixels(page)) and [px], 10.0, "the whole helix drawn in the free view",
                    lambda: f" ({len(path_pixels(page))} path pixels)")[0]
    assert len(px) > 300, "the helix's flown path and fixes are drawn on screen"
    rows, cols = px[:, 0], px[:, 1]
    assert cols.max() < panel_left - 3 and cols.min() > 3 and rows.min() > 3 and rows.max() < VIEWPORT["height"] - 3
    # the helicopter stays in view during the maneuver (before the framing it left the view by t = 45 s)
    set_number(page, "time [s]", 45)
    wait_until(lambda: abs(float(dash.playback.time_slider.value) - 45) < 1e-9, 5.0, "t = 45 s")
    assert in_free_view(seen(dash, np.asarray(dash.scene.heli.position)[None]))
    # the grid lies under the whole mission
    g = dash.scene.grid
    half = g.width / 2
    xy = dash.scene.view["flown"][:, :2]
    assert np.all(np.abs(xy - np.asarray(g.position)[:2]) <= half)
    assert g.width == g.height and g.width < 4 * np.ptp(xy, axis=0).max()  # sized to it, not a fixed 120 m
    assert g.cell_size * 5 == pytest.approx(g.section_size)


def test_fit_view_button_and_follow_mode(dash, page):
    client = the_client(dash)
    pts = dash.scene.points()
    client.camera.position = (500.0, 500.0, 300.0)  # looked away: the user orbited off
    client.camera.look_at = (600.0, 600.0, 0.0)
    wait_until(lambda: not in_free_view(seen(dash, pts)), 10.0, "the view moved off the mission")
    page.get_by_role("button", name="fit view").click()
    wait_until(lambda: in_free_view(seen(dash, pts)), 10.0, "fit view frames the mission again")
    page.locator("label", has_text=re.compile("^follow helicopter$")).first.click()
    wait_until(lambda: dash.playback.follow.value is True, 5.0, "follow on")
    for t in (10, 50):
        set_number(page, "time [s]", t)
        wait_until(lambda: np.allclose(the_client(dash).camera.look_at, dash.scene.heli.position, atol=0.05),
                   10.0, f"the view follows the helicopter at t = {t} s")
    page.locator("label", has_text=re.compile("^follow helicopter$")).first.click()
    wait_until(lambda: dash.playback.follow.value is False, 5.0, "follow off")
    page.get_by_role("button", name="fit view").click()
    wait_until(lambda: in_free_view(seen(dash, pts)), 10.0, "framed again")


# -- legend, axes, fixed-size GPS dots, one colour scheme ---------------------------------------
def css_rgb(rgb) -> str:
    return "rgb({}, {}, {})".format(*rgb)


def test_legend_axes_and_gps_dots(dash, page):
    from app.view.scene import GPS_PX
    from core import style

    legend = page.locator("#legend3d")
    assert legend.is_visible()
    rows = legend.locator("[data-role]")
    # what the view draws ("failure" is the status's and the plots'; no baseline is pinned: test_first_use_view.py)
    shown = ("reference", "multirate", "single", "gps")
    assert [t.strip() for t in rows.all_inner_texts()] == [style.LABELS[r] for r in shown]
    for role in shown:
        sw = legend.locator(f"[data-role={role}] span")
        prop = "background-color" if role == "gps" else "border-top-color"
        assert sw.evaluate(f"e => getComputedStyle(e).getPropertyValue('{prop}')") == css_rgb(style.RGB[role])
    # each run's own dash (core.style.DASH): the single-rate run dashed
    for role, line in (("multirate", "solid"), ("single", "dashed")):
        assert legend.locator(f"[data-role={role}] span").evaluate("e => getComputedStyle(e).borderTopStyle") == line
    box = legend.bounding_box()
    assert box["x"] + box["width"] < VIEWPORT["width"] - 420 and box["y"] + box["height"] <= VIEWPORT["height"]
    # N / E / Up in the scene, on screen
    page.get_by_role("button", name="fit view").click()
    # (viser draws labels in WebGL, not as page text: their places are checked through the browser's camera)
    labels = {name: dash.scene.axes[name] for name in ("N", "E", "Up")}
    assert re.fullmatch(r"N \(\d+ m\)", labels["N"].text) and labels["E"].text == "E" and labels["Up"].text == "Up"
    tips = np.array([h.position for h in labels.values()])
    wait_until(lambda: in_free_view(seen(dash, tips)), 10.0, "the N / E / Up labels in the browser's view")
    o = np.asarray(dash.scene.axes["lines"].points)[:, 0]
    d = np.asarray(dash.scene.axes["lines"].points)[:, 1] - o  # N = +x, E = -y (the view is x north, y west), Up = +z
    assert np.allclose(d / np.linalg.norm(d, axis=1)[:, None], [[1, 0, 0], [0, -1, 0], [0, 0, 1]])
    # the scene's colours are core.style's
    for key, role in (("reference", "reference"), ("flown", "multirate"), ("gps", "gps")):
        assert tuple(np.asarray(dash.scene.handles[key].colors).reshape(-1, 3)[0]) == style.RGB[role]
    # GPS fixes: dots of GPS_PX pixels at any distance. Seen at mission scale ...
    gps = dash.scene.handles["gps"]
    assert gps.thickness_units == "screen" and gps.thickness == GPS_PX
    page.get_by_role("button", name="fit view").click()
    # (a 0.15 m point is a quarter of a pixel from 300 m: the world-sized fixes gave next to none)
    n_fixes = len(dash.scene.view["gps"])
    far = wait_until(lambda: len(px := path_pixels(page, roles=("gps",))) > 0.4 * n_fixes and [px], 10.0,
                     "the fixes seen at mission scale", lambda: f" ({len(path_pixels(page, roles=('gps',)))} pixels)")[0]
    assert len(far) > 0.4 * n_fixes, "the fixes are seen at mission scale"
    # ... and no larger from 4 m away: hide the paths, look at one fix close up
    from scipy import ndimage

    fix = dash.scene.view["gps"][len(dash.scene.view["gps"]) // 3]
    for key in ("reference", "flown"):
        dash.scene.handles[key].visible = False
    dash.scene.heli.visible = False
    try:
        move_camera(page, dash, fix + np.array([0.0, -4.0, 1.0]), fix)
        near = path_pixels(page, roles=("gps",))
        assert len(near) > 0, "the fix is drawn close up"
        mask = np.zeros((VIEWPORT["height"], VIEWPORT["width"]), bool)
        mask[near[:, 0], near[:, 1]] = True
        labels, n = ndimage.label(mask)
        sizes = [np.ptp(np.argwhere(labels == k), axis=0).max() + 1 for k in range(1, n + 1)]
        assert max(sizes) <= 2 * GPS_PX + 2, f"a fix drawn {max(sizes)} px wide close up"
    finally:
        for key in ("reference", "flown"):
            dash.scene.handles[key].visible = True
        dash.scene.heli.visible = True
        page.get_by_role("button", name="fit view").click()


def test_plot_colours_are_the_scheme(dash):
    from core import style

    series = dash.analysis.table1_plot.series
    assert series[1]["stroke"] == style.hex_color("multirate")


# -- names and numbers as the user reads them ---------------------------------------------
def dropdown_text(page, label: str) -> str:
    return by_label(page, label).input_value()


def upload(page, name: str, content: bytes) -> None:
    page.locator("input[type=file]").first.set_input_files(files=[{"name": name, "mimeType": "text/plain",
                                                                   "buffer": content}])


def test_names_and_segment_numbers(dash, page):
    tab(page, "Mission")
    choose(page, "built-in mission", "paper-ramp")
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp", 10.0, "paper-ramp requested")
    dash.wait_published(dash.state.request_id, timeout=120)
    start_grid = (dash.scene.grid.width, dash.scene.grid.section_size)  # this test's own start: it may run alone
    set_number(page, "duration [s]", 15)
    wait_until(lambda: dash.state.requested.mission.name == "paper-ramp (edited)", 10.0, "the edited name")
    wait_until(lambda: dropdown_text(page, "built-in mission") == "paper-ramp (edited)", 10.0, "the dropdown names it")
    dash.wait_published(dash.state.request_id, timeout=60)
    page.get_by_text("paper-ramp (edited)").first.wait_for(timeout=10_000)  # the status line
    set_number(page, "duration [s]", 16)  # a second edit: still "(edited)" once
    wait_until(lambda: dash.state.requested.mission.segments[0].duration == 16, 10.0, "16 s recorded")
    assert dash.state.requested.mission.name == "paper-ramp (edited)"
    # a TOML upload's error numbers its segments from 1, as the segment list does
    bad = (b'name = "hop"\n[[segment]]\nkind = "line"\nduration = 5.0\nspeed = 1.0\n'
           b'[[segment]]\nkind = "line"\nduration = 5.0\nsped = 1.0\n')
    upload(page, "hop.toml", bad)
    text = notification(page, "unknown key 'sped'")
    assert "segment 2: unknown key 'sped'" in text
    steep = (b'name = "steep"\n[[segment]]\nkind = "line"\nduration = 5.0\nspeed = 1.0\ngamma_deg = 55.0\n')
    upload(page, "steep.toml", steep)
    text = notification(page, "steep.*outside")
    assert "segment 1: flight-path angle 55 deg is outside the designed range -50..50 deg" in text
    # an uploaded mission's own name in the dropdown; a built-in is one click away
    good = b'name = "short <hop>"\ndesign_speed = 1.0\n[[segment]]\nkind = "line"\nduration = 6.0\nspeed = 1.0\n'
    upload(page, "hop.toml", good)
    wait_until(lambda: dropdown_text(page, "built-in mission") == "short <hop>", 20.0, "the file's name shown")
    assert dash.mission.builtin.options[-1] == "short <hop>"
    pub = dash.wait_published(dash.state.request_id, timeout=60)
    assert pub.settings.mission.name == "short <hop>"
    from core.flight.mission import builtin_mission

    choose(page, "built-in mission", "paper-ramp")
    wait_until(lambda: dash.state.requested.mission == builtin_mission("paper-ramp"), 10.0, "back to the built-in")
    wait_until(lambda: dropdown_text(page, "built-in mission") == "paper-ramp", 10.0, "the built-in's name")
    assert tuple(dash.mission.builtin.options) == ("paper-ramp", "paper-helix")
    dash.wait_published(dash.state.request_id, timeout=60)
    # after a dozen results, paper-ramp's grid is what it was at the start (it does not grow with each one)
    assert (dash.scene.grid.width, dash.scene.grid.section_size) == start_grid
    if FIRST_GRID:  # and the module's first result, when the range test ran before
        assert start_grid == (FIRST_GRID["width"], FIRST_GRID["section"])
    close_notifications(page)


# -- plots ------------------------------------------------------------------------------------
def test_plot_cursor_table1_mark_and_sticky_status(dash, page):
    from core.report import figures

    pub = dash.wait_published(timeout=60)
    wait_until(lambda: dash.state.published.analysis is not None, 120.0, "the Table 1 analysis")
    tab(page, "Analysis")
    # (a click first: right after the slider's maximum grew, Mantine's box ignores a fill without one)
    input_of(page, "time [s]").click()
    set_number(page, "time [s]", 30)
    wait_until(lambda: abs(float(dash.playback.time_slider.value) - 30) < 1e-9, 5.0, "t = 30 s")
    from app.view.plot_data import FAILURE_SCALE

    for title, plot in dash.analysis.plots.items():
        x, *ys, cursor = plot.data
        assert np.all(np.isfinite(cursor)), title  # a NaN-led series would blank the plot
        hit = np.flatnonzero(cursor > 0)
        assert len(hit) == 2 and hit[1] == hit[0] + 1 and np.all(x[hit] == 30.0), title
        assert cursor[hit].tolist() == [1.0, 1.0] and np.all(np.delete(cursor, hit) == -1.0), title  # a spike
        assert plot.series[-1]["label"] == "playback t" and plot.series[-1]["scale"] == FAILURE_SCALE
        full = dict((name, [y for _, y in series]) for name, _, series in figures.time_series(pub.run))[title]
        for y, y_full in zip(ys, full):  # the lines go through t_now unchanged
            assert y[hit[0]] == y[hit[1]] == pytest.approx(np.interp(30.0, pub.run.t, y_full))
    # the cursor moves with playback
    set_number(page, "time [s]", 12)
    wait_until(lambda: np.all(dash.analysis.plots["p_E [m]"].data[0][dash.analysis.plots["p_E [m]"].data[-1] > 0] == 12.0),
               5.0, "the cursor at 12 s")
    # Table 1: the current period marked with the current design's norm, equal to Table 1's own value there
    p, n, mark = dash.analysis.table1_plot.data
    k = np.flatnonzero(np.isfinite(mark))
    assert len(k) == 1 and p[k[0]] == pytest.approx(dash.state.published.settings.design.position_period)
    assert mark[k[0]] == pytest.approx(level_norm(dash.state.published.family), rel=1e-12)
    if np.isfinite(n[k[0]]):
        assert mark[k[0]] == pytest.approx(n[k[0]], rel=1e-6)  # Table 1's sweep and the family agree
    scales = dash.analysis.table1_plot.scales
    assert scales["x"]["range"][1] > np.max(p) and scales["y"]["range"][1] > np.nanmax(n)
    # nothing clipped: every plot's title fits its width, and the plots fit the panel
    widths = page.evaluate("() => Array.from(document.querySelectorAll('.u-title')).map("
                           "e => [e.textContent, e.scrollWidth, e.clientWidth, "
                           "e.closest('.uplot').getBoundingClientRect().right])")
    panel = page.locator(".mantine-ScrollArea-viewport").first.bounding_box()
    # the time plots, the |p_E|(t) strip, Table 1, the multipliers, the loop's S and T
    assert len(widths) == len(dash.analysis.plots) + 4
    for text, sw, cw, right in widths:
        assert sw <= cw and right <= panel["x"] + panel["width"] + 1, text
    # the status line stays in sight when the panel is scrolled to its end
    page.evaluate("() => { const v = document.querySelector('.mantine-ScrollArea-viewport'); v.scrollTop = v.scrollHeight; }")
    wait_until(lambda: page.evaluate("() => document.querySelector('.mantine-ScrollArea-viewport').scrollTop") > 500,
               5.0, "the panel scrolled to its end")
    next_frames(page)
    box = page.locator("#h2norm").bounding_box()
    assert panel["y"] <= box["y"] and box["y"] + box["height"] <= panel["y"] + 120
    top_el = page.evaluate("([x, y]) => document.elementFromPoint(x, y).closest('p') !== null && "
                           "document.elementFromPoint(x, y).closest('p').querySelector('#status') !== null",
                           [box["x"] + 2, box["y"] + box["height"] / 2])
    assert top_el, "the status is on top, not under the plots"
    page.screenshot(path="/tmp/analysis.png")
    page.evaluate("() => { document.querySelector('.mantine-ScrollArea-viewport').scrollTop = 0; }")


# -- exports that say what they are --------------------------------------------------------
def test_exports_are_named_titled_and_animated(dash, page):
    import matplotlib.image as mpimg
    from PIL import Image

    from core import style

    pub = dash.wait_published(timeout=60)
    assert pub.settings.mission.name == "paper-ramp"
    tab(page, "Export")
    input_of(page, "file name").fill("")
    set_number(page, "PNG width [px]", 640)
    set_number(page, "PNG height [px]", 360)
    wait_until(lambda: dash.export.render_w.value == 640 and dash.export.render_h.value == 360
               and dash.export.export_name.value == "",
               5.0, "size and name recorded")
    page.get_by_role("button", name="3-D view (PNG)").click()
    png = wait_until(lambda: [p for p in dash.export_dir.glob("*.png") if p.name == "paper-ramp-3d.png"], 30.0,
                     "paper-ramp-3d.png")[0]
    img = (mpimg.imread(png)[..., :3] * 255).astype(int)
    assert img.shape[:2] == (360, 640)
    # the sky is white (the render's transparent background composited as the page shows it) ...
    assert np.mean(np.all(img[40:80, 20:100] > 240, axis=-1)) > 0.9
    # ... and the title is dark text in the top band
    top = img[:30, 120:520]
    dark = np.mean(np.all(top < 90, axis=-1))
    assert 0.02 < dark < 0.4
    # the legend: the single-rate run is flown from the start, and its colour has its entry
    assert "single" in dash.scene.handles
    legend = img[200:, :260]
    assert np.sum(np.all(np.abs(legend - np.array(style.RGB["single"])) < 30, axis=-1)) > 20
    assert np.sum(np.all(np.abs(legend - np.array(style.RGB["multirate"])) < 30, axis=-1)) > 20
    assert np.sum(np.all(np.abs(legend - np.array(style.RGB["gps"])) < 30, axis=-1)) > 5
    page.get_by_role("button", name="figures (PDF)").click()
    wait_until(lambda: (dash.export_dir / "paper-ramp-fig6.pdf").is_file(), 30.0, "paper-ramp-fig6.pdf")
    page.get_by_role("button", name="run (.npz + JSON + CSV)").click()
    wait_until(lambda: (dash.export_dir / "paper-ramp-run.npz").is_file()
               and (dash.export_dir / "paper-ramp-run.json").is_file(), 30.0, "paper-ramp-run.npz + .json")
    # the animation: "drawing" while the export process draws it, then a looping 10 fps GIF of the maneuver
    page.get_by_role("button", name="maneuver (GIF)").click()
    gif = dash.export_dir / "paper-ramp-maneuver.gif"
    wait_until(lambda: gif.is_file(), 240.0, "paper-ramp-maneuver.gif")
    page.get_by_text("downloaded paper-ramp-maneuver.gif").first.wait_for(timeout=10_000)
    with Image.open(gif) as im:
        assert im.n_frames == 40 and im.size == (640, 360) and im.info["duration"] == 100 and im.info["loop"] == 0
        frames = []
        for k in (0, 20, 39):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[1]).sum() > 0 and np.abs(frames[1] - frames[2]).sum() > 0  # it moves
    # the scene stays at the slider's time (the GIF is drawn off the browser): the helicopter where the view
    # draws it, at the reference plus k times its deviation (x20 by default)
    i = int(np.clip(np.searchsorted(pub.run.t, float(dash.playback.time_slider.value)), 0, len(pub.run.t) - 1))
    p = pub.run.p_ref[i] + dash.scene.k * (pub.run.x[i, 6:9] - pub.run.p_ref[i])
    assert np.allclose(dash.scene.heli.position, [p[0], -p[1], -p[2]])


# -- the web assets from the top-level static/ ------------------------------------------------
def test_the_helicopter_comes_from_static(dash, page):
    import io

    import matplotlib.image as mpimg

    from app.view.scene import project
    from tests.support.paths import ROOT

    assert bytes(dash.scene.heli.glb_data) == (ROOT / "static" / "helicopter.glb").read_bytes()
    hidden = [dash.scene.handles[k] for k in ("reference", "flown", "gps", "single") if k in dash.scene.handles] + [
        dash.scene.grid] + list(
        dash.scene.axes.values())
    for h in hidden:  # nothing but the mesh at the helicopter's place
        h.visible = False
    try:
        input_of(page, "time [s]").click()
        set_number(page, "time [s]", 10)
        wait_until(lambda: abs(float(dash.playback.time_slider.value) - 10) < 1e-9, 5.0, "t = 10 s")
        client = the_client(dash)
        pos = np.asarray(dash.scene.heli.position)
        move_camera(page, dash, pos + np.array([-2.0, -12.0, 4.0]), pos)
        cam = client.camera
        u, v = project(pos[None], cam.position, cam.look_at, cam.fov, cam.aspect)[0]
        col, row = int((u + 1) / 2 * VIEWPORT["width"]), int((1 - v) / 2 * VIEWPORT["height"])
        img = mpimg.imread(io.BytesIO(page.screenshot()), format="png")[..., :3]
        patch = img[row - 15:row + 15, col - 30:col + 30]
        assert np.mean(np.all(patch > 0.97, axis=-1)) < 0.9, "the helicopter mesh is drawn where it stands"
        dash.scene.heli.visible = False  # the same patch without it: white sky, once the browser hid it
        wait_until(lambda: np.mean(np.all(mpimg.imread(io.BytesIO(page.screenshot()), format="png")[
            row - 15:row + 15, col - 30:col + 30, :3] > 0.97, axis=-1)) > 0.99, 10.0, "white sky where the helicopter was")
        dash.scene.heli.visible = True
    finally:
        for h in hidden:
            h.visible = True
        dash.scene.heli.visible = True
        page.get_by_role("button", name="fit view").click()
