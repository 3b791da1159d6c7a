"""The dashboard as a design-study tool, in a real browser against a real server:
metrics, the pinned baseline, sessions, the GPS-period study, the weight sliders with their boxes in
units and the presets, and a diverging design shown as a flight failure. One server and
one page for the module; the tests run in file order, each leaving the dashboard valid for the next.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

# host, page, dash: tests/e2e/browser/conftest.py's fixtures (module-scoped: this module gets its own server and page)
from tests.e2e.browser.pages import by_label, choose, input_of, label_of, set_number, shown_norm, tab
from tests.support.servers import wait_until

RED = "rgb(200, 0, 0)"  # core.style.RGB["failure"]


def current(dash):
    return dash.compare.current


def wait_result(dash, page, what: str, cond, timeout: float = 60.0):
    """Until the published result satisfies ``cond`` and the page shows its result number."""
    pub = wait_until(lambda: (p := dash.state.published) is not None and cond(p) and p, timeout, what)
    wait_until(lambda: page.locator("#result").first.inner_text() == str(pub.request_id), 15.0,
               f"the page shows result {pub.request_id}")
    return pub


def body(page) -> str:
    return page.inner_text("body")


def test_metrics_appear_and_change_with_the_gps_period_with_noise(dash, page):
    tab(page, "Compare")
    m0 = current(dash).metrics
    page.get_by_text("RMS |p_E| [m]").first.wait_for(timeout=10_000)
    assert f"{m0.rms_p_E_m:.4g}" in body(page) and f"{m0.peak_p_E_m:.4g}" in body(page)
    tab(page, "Sensors")
    label_of(page, "sensor noise").click()
    wait_result(dash, page, "a noisy run", lambda p: p.settings.noise)
    noisy = current(dash).metrics
    set_number(page, "GPS period [s]", 1.0)
    wait_result(dash, page, "the noisy run at t_sp = 1 s",
                lambda p: p.settings.noise and p.settings.design.position_period == pytest.approx(1.0))
    slow = current(dash).metrics
    assert slow.rms_p_E_m > noisy.rms_p_E_m  # a slower GPS costs tracking (noise on)
    tab(page, "Compare")
    page.get_by_text(f"{slow.rms_p_E_m:.4g}").first.wait_for(timeout=10_000)
    assert f"{noisy.rms_p_E_m:.4g}" not in page.locator("table").first.inner_text()
    tab(page, "Sensors")
    set_number(page, "GPS period [s]", 0.4)
    label_of(page, "sensor noise").click()
    wait_result(dash, page, "back to the noise-free run at 0.4 s",
                lambda p: not p.settings.noise and p.settings.design.position_period == pytest.approx(0.4))


def test_pin_then_change_shows_the_baseline_overlay_and_differences(dash, page):
    tab(page, "Compare")
    pinned = current(dash)
    n_published = dash.published_count
    page.get_by_role("button", name="pin as baseline").click()
    page.get_by_text("current - baseline").first.wait_for(timeout=5_000)
    assert dash.published_count == n_published  # no design, no flight: drawn from the snapshot
    assert dash.compare.baseline is pinned and "baseline" in dash.scene.handles
    np.testing.assert_array_equal(dash.scene.view["baseline"], dash.scene.view["flown"])
    tab(page, "Sensors")
    set_number(page, "GPS period [s]", 1.0)
    pub = wait_result(dash, page, "the run at t_sp = 1 s", lambda p: p.settings.design.position_period == pytest.approx(1.0))
    assert dash.compare.baseline is pinned and dash.scene.handles["baseline"].visible
    assert np.abs(dash.scene.view["baseline"] - dash.scene.view["flown"]).max() > 1e-3
    # every time plot holds the baseline's series, in the baseline's colour and dash, listed once in the
    # legend; the single-rate run's in its own dash, each channel's twin in the channel's colour (core.style),
    # the run listed once
    from app.view.plot_data import NO_LEGEND
    from core import style

    for plot in dash.analysis.plots.values():
        ser = [s for s in plot.series if s.get("stroke") == style.hex_color("baseline")]
        assert len(ser) >= 3 and all(s["dash"] == list(style.DASH["baseline"]) for s in ser), plot.series
        assert ser[0]["label"] == "baseline" and "class" not in ser[0]  # listed once in the legend
        assert all(s.get("class") == NO_LEGEND for s in ser[1:])
        twins = [s for s in plot.series if s["label"].endswith(" single-rate")]
        assert len(twins) >= 3 and all(s["dash"] == list(style.DASH["single"]) and s.get("class") == NO_LEGEND
                                       and s["stroke"] in style.CHANNEL_HEX for s in twins), plot.series
        assert [s["label"] for s in plot.series].count("single-rate") == 1
    assert style.DASH["baseline"] != style.DASH["single"]
    tab(page, "Analysis")
    plot = page.locator(".uplot", has_text="p_E [m]").first
    legend = plot.locator(".u-legend").first
    legend.get_by_text("baseline", exact=True).wait_for(timeout=10_000)  # in the p_E plot's legend, once
    assert legend.get_by_text("baseline", exact=True).count() == 1
    for title in dash.analysis.plots:  # every time plot's legend on one line: channels, single-rate, baseline
        legend = page.locator(".uplot", has_text=title).first.locator(".u-legend").first
        rows = legend.locator(".u-series").evaluate_all(
            "rs => rs.filter(r => getComputedStyle(r).display !== 'none').map(r => r.getBoundingClientRect().top)")
        assert len(rows) >= 5 and max(rows) - min(rows) < 2, f"{title}: the legend wraps: entry tops {rows}"
    plot = page.locator(".uplot", has_text="p_E [m]").first
    plot.scroll_into_view_if_needed()
    # the canvas only (the legend's swatches would pass for a drawn series): 16 px of the y colour when
    # the plot is blank (checked by blanking it), 79 and more when drawn; the current run's y (a channel
    # colour, none of a run's) and the baseline's dotted series, once the scrolled-to plot is drawn
    canvas = plot.locator("canvas").first
    wait_until(lambda: near(img := pixels(canvas.screenshot()), rgb(style.CHANNEL_HEX[1])) > 40
               and near(img, style.RGB["baseline"]) > 40, 10.0, "the y and baseline series drawn in the p_E plot")
    tab(page, "Compare")
    diff = current(dash).metrics.rms_p_E_m - pinned.metrics.rms_p_E_m
    page.get_by_text(f"{diff:+.3g}").first.wait_for(timeout=10_000)
    assert abs(diff) > 0
    # toggling the overlay: no recomputation either
    label_of(page, "show baseline").click()
    wait_until(lambda: "baseline" not in dash.scene.handles, 5.0, "the baseline hidden")
    label_of(page, "show baseline").click()
    wait_until(lambda: "baseline" in dash.scene.handles, 5.0, "the baseline shown again")
    assert dash.published_count == n_published + 1 and dash.state.published is pub
    # the history lists both; a click restores the pinned one's settings
    assert f"#{pinned.request_id}" in dash.compare.history.keys()
    page.get_by_role("button", name=f"#{pinned.request_id}", exact=True).click()
    wait_result(dash, page, "the pinned settings restored", lambda p: p.settings == pinned.settings)
    page.get_by_role("button", name="clear baseline").click()
    wait_until(lambda: "baseline" not in dash.scene.handles, 5.0, "the baseline cleared")


def test_session_save_then_load_restores_the_settings(dash, page):
    tab(page, "Compare")
    saved = dash.state.requested
    page.get_by_role("button", name="save session").click()
    files = wait_until(lambda: sorted(dash.export_dir.glob("*-session.toml")), 15.0, "a session file saved")
    text = files[-1].read_text()
    assert 'format = "mrtrack-session-1"' in text and "[design.weights]" in text
    tab(page, "Sensors")
    set_number(page, "GPS period [s]", 0.2)
    set_number(page, "seed", 5)
    wait_until(lambda: dash.state.requested.seed == 5 and dash.state.requested.design.position_period == 0.2,
               10.0, "the settings changed")
    tab(page, "Compare")
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="load session TOML").click()
    chooser.value.set_files(str(files[-1]))
    wait_result(dash, page, "the saved settings restored", lambda p: p.settings == saved)
    assert dash.sensors.seed.value == str(saved.seed)
    assert dash.sensors.pos_period.value == pytest.approx(saved.design.position_period)
    # a bad session file: a named error, nothing changes
    rid = dash.state.request_id
    bad = text.replace("position_period_s = 0.4", "position_period_s = 99.0")
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="load session TOML").click()
    chooser.value.set_files(files=[{"name": "bad.toml", "mimeType": "text/plain", "buffer": bad.encode()}])
    page.get_by_text(re.compile(r"position_period_s = 99\.0 s is outside 0\.02 to 2 s: the limit is 1 to 100 base ticks")
                     ).first.wait_for(timeout=10_000)
    assert dash.state.request_id == rid


def test_the_gps_period_study_runs_and_can_be_cancelled(dash, page):
    tab(page, "GPS")
    page.get_by_role("button", name="run GPS-period study").click()
    # the study's own cancel button enabled (not any "running" on the page: viser's WebGL notice has one)
    wait_until(lambda: page.get_by_role("button", name="cancel study").is_enabled(), 15.0, "the study running")
    page.get_by_role("button", name="cancel study").click()
    page.get_by_text("study cancelled").first.wait_for(timeout=30_000)
    assert dash.study.state == "cancelled" and dash.study.result is None
    page.get_by_role("button", name="run GPS-period study").click()
    page.get_by_text("study done").first.wait_for(timeout=120_000)
    r = dash.study.result
    assert r["noise"] and r["seeds"] == 3 and len(r["rows"]) == 7
    t_sp, rms, single, mark = dash.study.rms_plot.data
    np.testing.assert_allclose(np.unique(t_sp), [0.02, 0.04, 0.1, 0.2, 0.4, 1.0, 2.0])
    assert rms[-1] > rms[0]  # the trade-off: a slower GPS, a larger RMS |p_E|
    assert np.ptp(single) == 0.0  # the single-rate design does not depend on t_sp
    # the current 0.4 s marked by a vertical line: two samples at 0.4 s, from the mark scale's bottom to its top
    assert np.nonzero(np.isfinite(mark))[0].tolist() == [4, 5] and t_sp[4] == t_sp[5] == 0.4
    assert mark[4] == 0.0 and mark[5] == 1.0
    assert dash.study.rms_plot.scales["x"]["range"][1] < 2.5  # the axis ends at the data (2 s), not at 10 s
    t_h2, h2 = dash.study.h2_plot.data[:2]
    keep = np.r_[True, np.diff(t_h2) > 0]  # without the mark's two samples at 0.4 s
    assert np.all(np.diff(h2[keep]) > 0)  # the H2 norm grows with t_sp (Table 1)
    assert "current t_sp = 0.4 s marked" in body(page)


def test_a_monte_carlo_of_the_current_design_runs_and_can_be_cancelled(dash, page):
    """The Robustness tab: seeds of the design on screen, their flights in 3-D, the histogram
    and the success rate; cancelled by its button; hidden once the design changes."""
    from app.session.robustness import robustness_study  # noqa: F401  (the study function the tab submits)

    tab(page, "Robustness")
    choose(page, "Monte Carlo seeds", "64")
    page.get_by_role("button", name="run Monte Carlo").click()
    wait_until(lambda: page.get_by_role("button", name="cancel Monte Carlo").is_enabled(), 15.0,
               "the Monte Carlo running")
    page.get_by_role("button", name="cancel Monte Carlo").click()
    page.get_by_text("Monte Carlo cancelled").first.wait_for(timeout=60_000)
    assert dash.robustness.result is None and "montecarlo" not in dash.scene.handles
    choose(page, "Monte Carlo seeds", "8")
    page.get_by_role("button", name="run Monte Carlo").click()
    page.get_by_text("Monte Carlo done").first.wait_for(timeout=120_000)
    r = dash.robustness.result
    shown = dash.state.published.settings
    assert r["seeds"] == 8 and len(r["status"]) == 8 and r["paths"].shape[0] == 8
    assert dash.robustness.result_settings.design == shown.design
    ok = sum(st == "ok" for st in r["status"])
    assert f"{ok} of 8" in body(page)
    assert "montecarlo" in dash.scene.handles and dash.scene.handles["montecarlo"].visible
    x, counts = dash.robustness.hist.data
    assert counts.sum() == 2 * np.isfinite(r["peak_p_E_m"]).sum()  # each bin's count held across the bin
    # the noisy flights differ from each other: the paths spread around the reference
    assert np.nanmax(np.nanstd(r["paths"], axis=0)) > 1e-3
    # a new design: the flights are of an earlier one, and hidden
    tab(page, "Sensors")
    rid = dash.state.request_id
    set_number(page, "GPS period [s]", 0.2)
    wait_result(dash, page, "the 0.2 s design", lambda p: p.request_id > rid)
    wait_until(lambda: "montecarlo" not in dash.scene.handles, 10.0, "the stale flights hidden")
    tab(page, "Robustness")
    page.get_by_text("of an earlier design or mission").first.wait_for(timeout=10_000)
    tab(page, "Sensors")
    rid = dash.state.request_id
    set_number(page, "GPS period [s]", 0.4)
    wait_result(dash, page, "back at 0.4 s", lambda p: p.request_id > rid)


def test_a_monte_carlo_with_model_error_and_gusts_names_its_worst_flight(dash, page):
    """The Robustness tab's factors: a mass error of +-10 % and gusts up to 1 m/s drawn per seed beside the
    sensor noise; the result says what it drew and names the worst flight by its factors; the sliders back
    at 0 fly the noise alone again."""
    from core.studies.robustness_factors import FactorRanges, draw_factors

    tab(page, "Robustness")
    set_number(page, "mass error +- [%]", 10)
    set_number(page, "gusts up to [m/s]", 1)
    wait_until(lambda: dash.robustness.factors["turbulence_mps"].value == 1.0
               and dash.robustness.factors["mass_pct"].value == 10.0, 10.0, "the factors set")
    choose(page, "Monte Carlo seeds", "8")
    page.get_by_role("button", name="run Monte Carlo").click()
    worst = page.locator("#mc-worst").first
    worst.wait_for(timeout=120_000)
    r = dash.robustness.result
    assert r["ranges"]["mass_pct"] == 10.0 and r["ranges"]["turbulence_mps"] == 1.0
    w = r["worst"]
    assert w["factors"] == draw_factors(FactorRanges(mass_pct=10, turbulence_mps=1), w["seed"], "xcell60")
    assert f"worst: seed {w['seed']} (mass" in worst.inner_text() and "gusts" in worst.inner_text()
    assert w["peak_p_E_m"] == max(r["peak_p_E_m"])
    for label in ("mass error +- [%]", "gusts up to [m/s]"):
        set_number(page, label, 0)
    wait_until(lambda: not any(h.value for h in dash.robustness.factors.values()), 10.0, "the factors back at 0")


def box_text(page, label: str) -> str:
    """What the number box labelled ``label`` shows."""
    return input_of(page, label).input_value()


def thumb_percent(page, label: str) -> float:
    """Where the thumb of the log slider labelled ``label`` sits, in % of its track (read from the page)."""
    style = by_label(page, label).locator(".multi-slider-thumb").first.get_attribute("style")
    return float(re.search(r"left:\s*([-0-9.e]+)%", style).group(1))


def track_percent(exponent: float, lo: float, hi: float) -> float:
    return 100.0 * (exponent - lo) / (hi - lo)


def test_the_weight_boxes_show_and_take_values_in_their_units(dash, page):
    """The box after "position weight p_e [1/m]" shows the preset's weight in 1/m (not log10 of it); 5 typed
    in it is the weight; the slider's thumb moves to log10 5 on its track; a drag of the thumb to the mark
    "10" puts 10 in the box; 0.25 typed key by key is 0.25, one design once the typing pauses; the design
    noise box shows the Sensors tab's number for the same level."""
    from core.rotorcraft.presets import START_PRESET, load_weights

    assert START_PRESET == "paper-calibrated" and dash.state.requested.design.weights == load_weights(START_PRESET)
    preset = load_weights("paper-calibrated")
    p_e = float(preset.vector("state", 12)[6])  # 1/m, the SI unit: 2.29 (log10: 0.36)
    tab(page, "Design")
    wait_until(lambda: box_text(page, "p_e weight [1/m]") != "", 10.0, "the p_e box filled")
    assert float(box_text(page, "p_e weight [1/m]")) == pytest.approx(p_e, rel=1e-5)
    assert float(box_text(page, "v_e weight [s/m]")) == pytest.approx(float(preset.vector("state", 12)[0]))  # 0.5
    assert float(box_text(page, "integrator weight [1/rad]")) == 0.0  # off, read as 0 (the slider's leftmost)
    assert thumb_percent(page, "integrator weight") == pytest.approx(0.0, abs=0.01)
    lo, hi = -2.0, 3.0  # the position weight's range: 0.01 to 1000 1/m
    before = thumb_percent(page, "position weight p_e [1/m]")
    assert before == pytest.approx(track_percent(round(np.log10(p_e) / 0.05) * 0.05, lo, hi), abs=0.01)
    norm = shown_norm(page)
    set_number(page, "p_e weight [1/m]", 5)
    pub = wait_result(dash, page, "the design with position weight 5",
                      lambda p: p.settings.design.weights.vector("state", 12)[6] == 5.0)
    w = pub.settings.design.weights.vector("state", 12)
    assert np.all(w[6:9] == 5.0) and w[0] == pytest.approx(0.5) and w[9] == pytest.approx(1.0)  # only p_e's
    assert dash.state.requested.design.weights.vector("state", 12)[6] == 5.0
    wait_until(lambda: thumb_percent(page, "position weight p_e [1/m]") == pytest.approx(
        track_percent(0.7, lo, hi), abs=0.01), 10.0, "the thumb at log10 5 = 0.7 on the grid")
    assert box_text(page, "p_e weight [1/m]") == "5"
    wait_until(lambda: shown_norm(page) != norm, 10.0, "the shown H2 norm changes")
    wait_until(lambda: page.locator("#weights-in-use").inner_text().endswith("(edited)"), 10.0,
               "weights in use: ... (edited)")
    # the slider: its thumb dragged to the mark labelled 10 (1/m, the value, not its exponent 1)
    slider = by_label(page, "position weight p_e [1/m]")
    slider.scroll_into_view_if_needed()
    thumb = slider.locator(".multi-slider-thumb").first.bounding_box()
    mark = slider.locator(".multi-slider-mark-label", has_text=re.compile(r"^10$")).first.bounding_box()
    y = thumb["y"] + thumb["height"] / 2
    page.mouse.move(thumb["x"] + thumb["width"] / 2, y)
    page.mouse.down()
    page.mouse.move(mark["x"] + mark["width"] / 2, y, steps=8)
    page.mouse.up()
    wait_result(dash, page, "the design with position weight 10",
                lambda p: p.settings.design.weights.vector("state", 12)[6] == pytest.approx(10.0))
    wait_until(lambda: box_text(page, "p_e weight [1/m]") == "10", 10.0, "the box shows 10",
               lambda: f" (shows {box_text(page, 'p_e weight [1/m]')!r})")
    # typed key by key, as a user does: "0.25" reaches the server as "0", "0.", "0.2", "0.25", taken once the
    # typing pauses (a "0" refused at once would reset the box under the cursor and make it 0.255)
    from app.model.typed_number import PAUSE_S

    box = input_of(page, "v_e weight [s/m]")
    box.click()
    box.press("Control+a")
    rid = dash.state.request_id
    box.press_sequentially("0.25", delay=150)
    wait_result(dash, page, "the design with velocity weight 0.25",
                lambda p: p.settings.design.weights.vector("state", 12)[0] == 0.25)
    page.wait_for_timeout(2000 * PAUSE_S)  # deliberate: past another pause, nothing may change the box
    assert box.input_value() == "0.25" and dash.state.requested.design.weights.vector("state", 12)[0] == 0.25
    assert dash.state.request_id == rid + 1  # one request: 0.25, not one per keystroke
    assert page.get_by_text("is below the slider's range").count() == 0
    # the design noise level and the Sensors tab's: one quantity, one number (0.1 m, 0.3 deg/s)
    design = {q: box_text(page, f"design noise {q}") for q in ("p [m]", "omega [deg/s]")}
    assert float(design["p [m]"]) == pytest.approx(float(preset.vector("measurement_noise_std", 12)[6]))
    tab(page, "Sensors")
    sensors = {q: box_text(page, f"noise {q}") for q in ("p [m]", "omega [deg/s]")}
    assert design == sensors == {"p [m]": "0.1", "omega [deg/s]": "0.3"}, (design, sensors)


def test_a_preset_resets_the_weights(dash, page):
    from core.rotorcraft.presets import START_PRESET, load_weights

    tab(page, "Design")
    page.get_by_role("button", name="reset weights").click()
    pub = wait_result(dash, page, "the start preset's weights", lambda p: p.settings.design.weights == load_weights(START_PRESET))
    choose(page, "weight preset", "default")
    wait_result(dash, page, "the default preset", lambda p: p.settings.design.weights == load_weights("default"))
    choose(page, "weight preset", START_PRESET)
    wait_result(dash, page, "the start preset again", lambda p: p.settings.design == pub.settings.design)
    wait_until(lambda: page.locator("#weights-in-use").inner_text() == START_PRESET, 10.0, "the preset's own name")


def test_a_diverging_weight_shows_a_red_status_and_a_flight_failure(dash, page):
    tab(page, "Design")
    set_number(page, "theta_1c weight [1/rad]", 10)  # input-increment weight 10 on the lateral cyclic
    pub = wait_result(dash, page, "the saturating design", lambda p: p.run.status != "ok")
    m = current(dash).metrics
    assert m.failure_t_s is not None and m.failure_t_s < 59.0
    note = page.locator(".mantine-Notification-root", has_text="the linear design checks do not cover this").first
    note.wait_for(timeout=10_000)
    assert note.inner_text().startswith("Failed") and "flight (truth model): " in note.inner_text()
    status = page.locator("#flight-failed").first
    assert f"{m.failure_t_s:.2f} s" in status.inner_text()
    assert status.evaluate("e => getComputedStyle(e).color") == RED
    tab(page, "Analysis")
    design = page.locator("#design-verdict").first.inner_text()
    flight = page.locator("#flight-verdict").first.inner_text()
    assert "design (linear)" in design and "Theorem III.3 pass" in design
    assert "flight (truth model)" in flight and f"{m.failure_t_s:.2f} s" in flight
    page.get_by_text(f"flight stopped at {m.failure_t_s:.2f} s").first.wait_for(timeout=10_000)
    for plot in dash.analysis.plots.values():  # the failure time marked on every time plot: a vertical line
        assert plot.series[-2]["label"] == "flight failure"  # the last series is the playback cursor
        mark = plot.data[-2]
        top = np.nonzero(mark == 1.0)[0]
        assert top.size == 1 and plot.data[0][top[0]] == pytest.approx(m.failure_t_s, abs=0.02)
    assert pub.run.status in ("saturated-too-long", "diverged")
    # the plot is drawn, with the red failure line: count its pixels in a screenshot of the p_E plot
    plot = page.locator(".uplot", has_text=f"p_E [m]: flight stopped at {m.failure_t_s:.2f} s").first
    plot.scroll_into_view_if_needed()
    from core import style

    canvas = plot.locator("canvas").first
    img = wait_until(lambda: near(img := pixels(canvas.screenshot()), (200, 0, 0)) > 40
                     and near(img, rgb(style.CHANNEL_HEX[1])) > 40 and [img], 10.0,
                     "the scrolled-to p_E plot drawn")[0]
    assert near(img, (200, 0, 0)) > 40, "no failure line in the p_E plot"
    assert near(img, rgb(style.CHANNEL_HEX[1])) > 40, "no y series drawn in the p_E plot"


def pixels(png: bytes) -> np.ndarray:
    import io

    import matplotlib.image as mpimg

    return (mpimg.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)


def rgb(hex_color: str) -> tuple[int, int, int]:
    return tuple(int(hex_color[i:i + 2], 16) for i in (1, 3, 5))


def near(img: np.ndarray, rgb, tol: int = 30) -> int:
    """How many pixels of ``img`` are within ``tol`` of ``rgb`` on every channel."""
    return int(np.all(np.abs(img - np.asarray(rgb)) <= tol, axis=-1).sum())
