"""What a new user reads off the first view, in a real browser against a real server, read from the page: the
|p_E|(t) strip over the run's span with the playback cursor on it, each channel's single-rate trace in that
channel's colour, no baseline in the legend (and "show baseline" off) until one is pinned, round-off read as
0 in the Compare table, and the Monte Carlo flights labelled with the view's exaggeration.

One server and one page for the module (tests/e2e/browser/conftest.py); the tests run in file order, each
leaving the dashboard valid for the next.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

# host, page, dash: tests/e2e/browser/conftest.py's fixtures
from tests.e2e.browser.capture import capture, chart, record_path, run_span, wait_scene, wait_strip
from tests.e2e.browser.pages import by_label, choose, label_of, set_number, tab
from tests.support.servers import wait_until

#: each series of a GUI plot's chart on the page: label, stroke colour, dash, and whether the legend shows a row
#: of that label
SERIES_JS = """(uuid) => { const c = window.__viserTestpoints.uplots[uuid].chart;
    const shown = new Set(Array.from(c.root.querySelectorAll('.u-legend .u-series'))
        .filter(r => getComputedStyle(r).display !== 'none').map(r => r.textContent.trim()));
    return c.series.map((s, i) => [s.label, typeof s.stroke === 'function' ? s.stroke(c, i) : s.stroke,
        s.dash || null, shown.has(s.label)]); }"""


def cursor_at(page, handle) -> list[float]:
    """The times the playback cursor (the chart's last series, "playback t") marks on the page's chart of
    ``handle``: where it is at the top of its scale."""
    c = chart(page, handle)
    assert c is not None and c["series"][-1] == "playback t", c and c["series"]
    x, mark = np.asarray(c["data"][0]), np.asarray(c["data"][-1])
    return sorted(set(x[mark > 0].tolist()))


def legend_rows(page) -> dict[str, str]:
    """The 3-D view's legend on the page: role -> the row's text."""
    rows = page.locator("#legend3d [data-role]")
    return dict(zip(rows.evaluate_all("rs => rs.map(r => r.dataset.role)"), (t.strip() for t in rows.all_inner_texts())))


def test_the_strip_spans_the_run_and_shows_the_playback_time(dash, page, tmp_path):
    c = wait_strip(page, dash)  # the run's span, as the README's picture waits for it
    assert c["x_range"] == pytest.approx([0.0, run_span(dash)]) and float(c["x_labels"][-1]) <= run_span(dash)
    # the docs' pictures' capture (docs/polish/make_screenshots.py), on this page: the picture and its record
    record = capture(page, dash, tmp_path / "first-view.png")
    assert record["strip_x_range"] == pytest.approx([0.0, float(dash.state.published.settings.mission.duration)])
    assert record_path(tmp_path / "first-view.png").is_file() and (tmp_path / "first-view.png").stat().st_size > 10_000
    for t in (30.0, 12.0):  # the cursor follows the time slider (and so the playback)
        set_number(page, "time [s]", t)
        wait_until(lambda t=t: cursor_at(page, dash.status.strip) == [t], 10.0, f"the strip's cursor at {t} s",
                   lambda: f" (at {cursor_at(page, dash.status.strip)})")
    # the lines go through the cursor's samples unchanged
    c = chart(page, dash.status.strip)
    multi = np.asarray(c["data"][1])
    run = dash.state.published.run
    k = np.flatnonzero(np.asarray(c["data"][-1]) > 0)
    np.testing.assert_allclose(multi[k], np.interp(12.0, run.t, np.linalg.norm(run.p_E, axis=1)), rtol=1e-9)


def test_each_channels_single_rate_trace_is_in_its_colour(dash, page):
    from core import style

    tab(page, "Analysis")
    for title, plot in dash.analysis.plots.items():
        rows = wait_until(lambda p=plot: (c := chart(page, p)) is not None and len(c["series"]) == len(p.series)
                          and page.evaluate(SERIES_JS, p._impl.uuid), 10.0, f"the {title} plot on the page")
        series = {label: (stroke, dash_, shown) for label, stroke, dash_, shown in rows}
        channels = [label for label, *_ in rows[1:] if not label.endswith(("single-rate", "playback t"))
                    and not label.startswith("baseline") and label != "flight failure"]
        assert channels, title
        for ch in channels:
            stroke, dash_, shown = series[f"{ch} single-rate"]
            assert stroke == series[ch][0] and series[ch][1] is None, (title, ch)  # the channel's colour; it solid
            assert dash_ == pytest.approx(style.uplot_dash("single")) and not shown, (title, ch)  # dashed, no row
        assert sum(label.endswith(" single-rate") for label in series) == len(channels), title
        # the run named once in the legend, in no channel's colour
        stroke, _, shown = series["single-rate"]
        assert shown and stroke not in {series[ch][0] for ch in channels}, title


def test_no_baseline_in_the_legend_until_one_is_pinned(dash, page):
    from core import style

    assert dash.compare.baseline is None
    wait_until(lambda: list(legend_rows(page)) == ["reference", "multirate", "single", "gps"], 10.0,
               "the first view's legend", lambda: f" (rows {legend_rows(page)})")
    tab(page, "Compare")
    box = by_label(page, "show baseline")
    assert not box.is_checked() and box.is_disabled()  # nothing to show yet
    page.get_by_role("button", name="pin as baseline").click()
    wait_until(lambda: "baseline" in legend_rows(page), 10.0, "the baseline in the legend")
    assert legend_rows(page)["baseline"] == style.LABELS["baseline"]
    swatch = page.locator("#legend3d [data-role=baseline] span")
    assert swatch.evaluate("e => getComputedStyle(e).borderTopStyle") == "dotted"
    wait_until(lambda: box.is_checked() and box.is_enabled(), 10.0, "show baseline ticked and enabled")
    label_of(page, "show baseline").click()  # hidden: the legend follows
    wait_until(lambda: "baseline" not in legend_rows(page) and "baseline" not in dash.scene.handles, 10.0,
               "the baseline hidden")
    label_of(page, "show baseline").click()
    wait_until(lambda: "baseline" in legend_rows(page), 10.0, "the baseline shown again")
    page.get_by_role("button", name="clear baseline").click()
    wait_until(lambda: "baseline" not in legend_rows(page) and not box.is_checked() and box.is_disabled(), 10.0,
               "the baseline cleared: no row, the box off and disabled")


def test_round_off_reads_as_0_in_the_compare_table(dash, page):
    from app.session.compare import ROUND_OFF_NOTE

    tab(page, "Compare")
    first = dash.compare.current.metrics.segments[0]
    assert 0 < first.rms_p_E_m < 1e-9  # a noise-free first view: its first segment is round-off
    row = page.locator("tr:visible", has_text=re.compile(r"^\s*seg 1 RMS \|p_E\| \[m\]"))
    wait_until(lambda: row.count() == 1, 10.0, "the Compare table's row")
    table = row.locator("xpath=ancestor::table[1]")
    assert [c.strip() for c in row.locator("td").all_inner_texts()][1:] == ["0", "0"]  # multi- and single-rate
    assert "e-1" not in table.inner_text()
    page.get_by_text(ROUND_OFF_NOTE.strip("*")).first.wait_for(timeout=10_000)


def test_the_monte_carlo_flights_say_their_scale(dash, page):
    from app.view.view_geometry import DEVIATION_GAIN
    from core import style

    tab(page, "Robustness")
    assert f"deviation x{DEVIATION_GAIN:g}" in page.locator("#mc-scale").inner_text()
    choose(page, "Monte Carlo seeds", "8")
    page.get_by_role("button", name="run Monte Carlo").click()
    page.get_by_text("Monte Carlo done").first.wait_for(timeout=180_000)
    label = f"{style.LABELS['montecarlo']} (deviation x{DEVIATION_GAIN:g})"
    wait_until(lambda: legend_rows(page).get("montecarlo") == label, 10.0, "the flights in the legend, with the scale",
               lambda: f" (rows {legend_rows(page)})")
    wait_scene(page, dash)  # drawn
    exaggerate = page.locator("label", has_text=re.compile(rf"^exaggerate deviation x{DEVIATION_GAIN:g}$")).first
    exaggerate.click()  # true scale: the flights as flown, their row says nothing more
    wait_until(lambda: legend_rows(page).get("montecarlo") == style.LABELS["montecarlo"], 10.0,
               "the flights' row at true scale")
    exaggerate.click()
    wait_until(lambda: legend_rows(page).get("montecarlo") == label, 10.0, "the flights' row exaggerated again")
