"""The first view in a real browser against a dashboard started as a user starts it (the start design's
GPS-period study computed at server start): the study one click away, the status block that neither
repeats what runs nor moves the panel, the legend never under a notification. Read from the page.
"""

from __future__ import annotations

import numpy as np
import pytest

# browser, page, dash: tests/e2e/browser/conftest.py's fixtures, on this module's own host (the start study precomputed)
from tests.e2e.browser.capture import chart
from tests.e2e.browser.pages import VIEWPORT, open_page, set_number, tab
from tests.support.servers import running_dashboard, wait_until


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    """A dashboard with the user's default: the start study precomputed."""
    yield from running_dashboard(tmp_path_factory.mktemp("exports"), precompute_study=True)


def test_the_gps_period_study_is_precomputed_and_one_click_away(host, dash, page):
    from app.session.gps_study import START_STUDY_SEEDS, curves, study_periods, study_request

    request = study_request(host.start_settings, START_STUDY_SEEDS)
    wait_until(lambda: host.study_cache.get(request) is not None, 240.0, "the start study cached")
    tabs = page.get_by_role("tab").all_inner_texts()
    assert tabs.index("GPS") == 1  # next to the Mission tab the page opens on: one click
    tab(page, "GPS")
    page.get_by_text("study done").first.wait_for(timeout=10_000)
    assert dash.study.study_id == 0  # shown from the server's study: this session ran none
    result = host.study_cache.get(request)
    assert dash.study.result is result
    d = host.start_settings.design
    periods = study_periods(d.base_period, d.position_period)
    assert [r["position_period_s"] for r in result["rows"]] == list(periods) and result["seeds"] == 3
    assert result["mission"] == host.start_settings.mission.name and result["noise"]
    # the plot on the page is that study's: the RMS curves, the current t_sp a vertical line at 0.4 s
    c = curves(result)
    x, multi, single, mark = (np.asarray(v, dtype=float) for v in dash.study.rms_plot.data)
    k = np.flatnonzero(~np.isnan(mark))
    np.testing.assert_allclose(x[k], d.position_period)
    keep = np.ones(len(x), bool)
    keep[k] = False
    np.testing.assert_array_equal(x[keep], c["t_sp"])
    np.testing.assert_array_equal(multi[keep], c["rms_multi"])
    np.testing.assert_array_equal(single[keep], c["rms_single"])
    plot = page.locator(".uplot", has_text="RMS |p_E| [m] vs GPS period").first
    plot.wait_for(timeout=10_000)
    assert plot.is_visible()
    # both plots' x axes on the page span the periods studied, from the first to the last, and label no period
    # outside them (not 0.018 s, a tenth below the first), read from the page's charts
    for handle in (dash.study.rms_plot, dash.study.h2_plot):
        c = wait_until(lambda h=handle: (c := chart(page, h)) is not None and c["samples"] == len(h.data[0]) and c,
                       10.0, "the study's chart on the page")
        assert c["x_range"] == pytest.approx([periods[0], periods[-1]], rel=1e-9), c["x_range"]
        assert c["x_labels"] and all(periods[0] <= float(v) * (1 + 1e-12) and float(v) <= periods[-1] * (1 + 1e-12)
                                     for v in c["x_labels"]), c["x_labels"]
    # a second session (a new tab) shows it as well, without a run
    other = open_page(browser_of(page), host)
    try:
        tab(other, "GPS")
        other.get_by_text("study done").first.wait_for(timeout=10_000)
        assert other.mrtrack_session.study.result is result
    finally:
        other.context.close()


def browser_of(page):
    return page.context.browser


def test_working_shows_once_and_the_panel_never_jumps(dash, page):
    """While a request runs (every one says what it does, designed or cached), "working: ..." is on the page
    once (in the status block), and the tabs below the status block stay where they were: recorded in the
    page at every change of the page (a cached design's flights take some 50 ms, too short to poll)."""
    tab(page, "Sensors")
    page.evaluate("""() => {
        const tabs = document.querySelector('[role=tablist]');
        const y = () => { const v = tabs.closest('.mantine-ScrollArea-viewport');
            return tabs.getBoundingClientRect().top - v.getBoundingClientRect().top + v.scrollTop; };
        window.__busy = {idle: y(), seen: []};
        window.__busyObs = new MutationObserver(() => {
            const text = document.body.innerText;
            if (text.includes('working:')) window.__busy.seen.push([text.split('working:').length - 1, y()]);
        });
        window.__busyObs.observe(document.body, {subtree: true, childList: true, characterData: true});
    }""")
    assert "ready" in page.locator("#busy").first.inner_text()
    rid = dash.state.request_id
    set_number(page, "GPS period [s]", 0.26)
    wait_until(lambda: (p := dash.state.published) is not None and p.request_id > rid and not dash.state.busy, 60.0,
               "the 0.26 s result")
    # the page past the request: its progress seen and "ready" shown again
    wait_until(lambda: page.evaluate("() => window.__busy.seen.length > 0")
               and "ready" in page.locator("#busy").first.inner_text(), 10.0, "the page back at ready after the request")
    rec = page.evaluate("() => { window.__busyObs.disconnect(); return window.__busy; }")
    y_end = page.get_by_role("tablist").first.evaluate(
        "e => { const v = e.closest('.mantine-ScrollArea-viewport');"
        " return e.getBoundingClientRect().top - v.getBoundingClientRect().top + v.scrollTop; }")
    assert rec["seen"], "no progress seen while the request ran"
    assert max(n for n, _ in rec["seen"]) == 1, f"'working:' shown {max(n for n, _ in rec['seen'])} times"
    ys = [y for _, y in rec["seen"]] + [y_end]
    assert max(abs(y - rec["idle"]) for y in ys) < 1.0, (rec["idle"], ys)


def test_a_notification_never_hides_the_legend(dash, page):
    legend = page.locator("#legend3d")
    tab(page, "Design")
    set_number(page, "alpha grid [deg]", "1, 2")  # two angles, three needed: refused, with a notification
    note = page.locator(".mantine-Notification-root").first
    note.wait_for(timeout=10_000)
    a, b = legend.bounding_box(), note.bounding_box()
    overlap_x = min(a["x"] + a["width"], b["x"] + b["width"]) - max(a["x"], b["x"])
    overlap_y = min(a["y"] + a["height"], b["y"] + b["height"]) - max(a["y"], b["y"])
    assert overlap_x <= 0 or overlap_y <= 0, (a, b)
    assert a["y"] + a["height"] <= VIEWPORT["height"] and a["x"] >= 0
