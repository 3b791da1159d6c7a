"""The vehicle choice in a real browser against a real server: "hummingbird" chosen above the tabs designs
and flies the quadrotor's start mission (a helix, GPS every 0.2 s) beside its single-rate twin, draws the
quadrotor's mesh, and every tab follows it; the X-Cell 60 comes back as the first view was. One server and
one page for the module; the tests run in file order.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.e2e.browser.pages import by_label, choose, label_of, open_folder, tab
from tests.support.servers import wait_until


def wait_result(dash, page, what: str, cond, timeout: float = 120.0):
    pub = wait_until(lambda: (p := dash.state.published) is not None and cond(p) and p, timeout, what,
                     lambda: f" (last error: {dash.state.last_error})")
    wait_until(lambda: page.locator("#result").first.inner_text() == str(pub.request_id), 15.0,
               f"the page shows result {pub.request_id}")
    return pub


def test_the_vehicle_control_sits_above_the_tabs(dash, page):
    vehicle = by_label(page, "vehicle")
    mission_tab = page.get_by_role("tab", name="Mission", exact=True)
    assert vehicle.bounding_box()["y"] < mission_tab.bounding_box()["y"]
    assert vehicle.input_value() == "xcell60"


def test_the_analysis_tab_gives_each_inputs_margins_multi_rate_beside_single_rate(dash, page):
    """The helicopter's first view: once its analyses arrive the Analysis tab tabulates each plant input's gain,
    delay and disk margins at level flight for the multi-rate loop and its single-rate twin, the worst bold."""
    wait_until(lambda: (p := dash.state.published) is not None and p.analysis is not None, 120.0, "the analyses")
    m = dash.state.published.analysis["margins"]
    tab(page, "Analysis")
    worst = page.locator("#worst-input").first
    worst.wait_for(timeout=30_000)
    assert worst.inner_text() == min(m["multi"], key=lambda c: c["disk"])["name"]
    row = page.locator("tr", has=page.locator("#worst-input")).first.inner_text()
    a, b = (c for c in (m["multi"], m["single"]))
    i = [c["name"] for c in a].index(worst.inner_text())
    assert f"{a[i]['delay_ticks']:.3g} ({a[i]['delay_s']:.3g}) / {b[i]['delay_ticks']:.3g}" in row
    # the loop at the plant input: S and T against frequency, multi-rate beside single-rate, as computed
    r = dash.state.published.analysis["responses"]
    data = dash.analysis.resp_plot.data
    assert np.array_equal(data[0], r["omega"]) and np.array_equal(data[1], r["multi"]["S_max"])
    assert np.array_equal(data[2], r["single"]["S_max"]) and r["omega"][-1] == pytest.approx(np.pi / 0.4)
    page.get_by_text("S and T at the plant input (largest singular value)").first.wait_for(timeout=10_000)


def test_choosing_the_hummingbird_flies_its_helix_beside_the_single_rate_twin(dash, page):
    from core.fleet.registry import vehicle
    from core.quadrotor.family import QuadDesignConfig

    before = dash.state.published
    choose(page, "vehicle", "hummingbird")
    pub = wait_result(dash, page, "the quadrotor's first view", lambda p: p.settings.vehicle == "hummingbird")
    s = pub.settings
    assert isinstance(s.design, QuadDesignConfig) and s.mission.name == vehicle("hummingbird").start_mission
    assert s.mission.name == "quad-helix" and any(seg.kind == "helix" for seg in s.mission.segments)
    assert s.design.position_period == pytest.approx(0.2) and s.design.base_period == pytest.approx(0.01)
    assert pub.single_run is not None and pub.single_run.meta["vehicle"] == pub.run.meta["vehicle"] == "hummingbird"
    assert pub.request_id > before.request_id
    body = page.inner_text("body")
    assert "quad-helix" in body and "GPS every 0.2 s" in body and "t_s = 0.01 s" in body
    ratio = float(page.locator("#rms-ratio").first.inner_text())
    assert ratio > 1.0  # what the 0.2 s GPS costs against every sensor at the 0.01 s tick
    # the quadrotor's own mesh, at its own size, where the run starts
    assert dash.scene.mesh == "quadrotor" and dash.scene.heli.name == "/vehicle/quadrotor"
    assert pub.run.x[:, 6:9].max() - pub.run.x[:, 6:9].min() > 10.0  # a quadrotor-scale helix, metres across


def test_every_tab_follows_the_quadrotor(dash, page):
    tab(page, "Mission")
    by_label(page, "built-in mission").click()
    for name in ("quad-ramp", "quad-helix"):
        page.get_by_role("option", name=name, exact=True).wait_for(timeout=5_000)
    assert page.get_by_role("option", name="paper-ramp", exact=True).count() == 0
    page.keyboard.press("Escape")
    tab(page, "Sensors")
    label_of(page, "GPS period [s]")
    open_folder(page, "actuators")
    for u in ("w_fl", "w_fr", "w_rr", "w_rl"):
        label_of(page, f"{u} update period [s]")
    assert page.get_by_text("theta_0 update period [s]", exact=True).count() == 0
    tab(page, "Design")
    assert by_label(page, "weight preset").is_disabled()  # the helicopter's presets: off for the quadrotor
    assert "Hummingbird" in page.locator("#weights-in-use").first.inner_text()
    # the Analysis tab's Table 1 and dense check arrive for the quadrotor's family too
    wait_until(lambda: (p := dash.state.published) is not None and p.analysis is not None, 120.0,
               "the quadrotor's analyses")
    periods, norms = dash.state.published.analysis["table1"]
    assert list(norms) == sorted(norms)  # the slower the GPS, the higher the H2 norm
    # the margins of its rotor inputs, multi-rate / single-rate, the worst one named
    tab(page, "Analysis")
    worst = page.locator("#worst-input").first
    worst.wait_for(timeout=30_000)
    assert worst.inner_text() in ("w_fl", "w_fr", "w_rr", "w_rl")
    assert "Margins at level flight" in page.inner_text("body")


def test_a_gps_step_redesigns_the_quadrotor(dash, page):
    tab(page, "Sensors")
    before = dash.state.published
    thumb = page.get_by_role("slider", name="GPS period [s]", exact=True)
    thumb.focus()
    thumb.press("ArrowRight")
    pub = wait_result(dash, page, "the quadrotor with GPS every 0.21 s",
                      lambda p: p.settings.vehicle == "hummingbird" and p.settings.design.position_period == 0.21)
    assert pub.request_id > before.request_id
    assert pub.single_run is not None
    assert "GPS every 0.21 s" in page.inner_text("body")


def test_the_helicopter_comes_back_as_the_first_view(dash, page):
    from app.model.state import Settings

    choose(page, "vehicle", "xcell60")
    pub = wait_result(dash, page, "the helicopter again", lambda p: p.settings.vehicle == "xcell60")
    assert pub.settings == Settings.initial()
    assert dash.scene.mesh == "helicopter" and pub.single_run is not None
    assert "paper-ramp" in page.inner_text("body")
    tab(page, "Design")
    assert not by_label(page, "weight preset").is_disabled()
