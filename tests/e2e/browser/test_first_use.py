"""First use, in a real browser against a real server: a number typed key by key into a weight box is one
design (one request, one history row), "1e9" typed there is refused naming it and the range, the
flight-path angle gamma has one label (the segment table, its box, the status line), and a notification
closes by itself, titled by its kind.

One server and one page for the module (tests/e2e/browser/conftest.py); the tests run in file order.
"""

from __future__ import annotations

import time

import pytest

# host, page, dash: tests/e2e/browser/conftest.py's fixtures
from tests.e2e.browser.pages import input_of, label_of, set_number, tab
from tests.support.servers import wait_until

P_E = "p_e weight [1/m]"


def p_e(settings) -> float:
    return float(settings.design.weights.vector("state", 12)[6])


def history_ids(dash) -> set[int]:
    return {s.request_id for s in dash.compare.history}


def type_keys(page, label: str, text: str) -> None:
    """``text`` typed into the box labelled ``label`` one key at a time, as a user types (the box's text
    selected first, so that the keys replace it)."""
    box = input_of(page, label)
    box.click()
    box.press("Control+a")
    box.type(text, delay=60)  # one key at a time: each keystroke reaches the server


def notice(page, text: str):
    """The notification (Mantine's) whose text contains ``text``, once shown."""
    note = page.locator(".mantine-Notification-root", has_text=text).first
    note.wait_for(timeout=15_000)
    return note


def test_a_five_character_number_typed_key_by_key_runs_one_design(dash, page):
    from app.model.typed_number import PAUSE_S

    tab(page, "Design")
    wait_until(lambda: input_of(page, P_E).input_value() != "", 10.0, "the p_e box filled")
    dash.wait_published(timeout=60)
    rid, rows, before = dash.state.request_id, history_ids(dash), input_of(page, P_E).input_value()
    type_keys(page, P_E, "3.125")  # "3", "3.", "3.1", "3.12", "3.125": four different numbers on the way
    pub = wait_until(lambda: (p := dash.state.published) is not None and p_e(p.settings) == 3.125 and p, 60.0,
                     "the design with position weight 3.125")
    page.wait_for_timeout(2000 * PAUSE_S)  # deliberate: past another pause, no other request may come
    assert dash.state.request_id == rid + 1 == pub.request_id  # one request, one design
    assert history_ids(dash) - rows == {pub.request_id}  # one history row
    assert input_of(page, P_E).input_value() == "3.125"
    # the row says which weight changed, from what to what
    tab(page, "Compare")
    page.get_by_text(f"position weight p_e [1/m] {before} -> 3.125").first.wait_for(timeout=10_000)


def test_1e9_typed_in_a_weight_box_is_refused_naming_it_and_the_range(dash, page):
    from app.model.weight_sliders import GROUPS

    spec = next(s for _title, specs in GROUPS for s in specs if s.box == P_E)
    lo, hi = spec.value_range
    tab(page, "Design")
    rid, weights = dash.state.request_id, dash.state.requested.design.weights
    type_keys(page, P_E, "1e9")  # viser's number box made this 19, and designed it
    note = notice(page, "1e9")
    assert f"{P_E} = 1e9 is above the slider's range: give a value in [{lo:g}, {hi:g}] 1/m" in note.inner_text()
    wait_until(lambda: input_of(page, P_E).input_value() == "3.125", 10.0, "the box shows the weight in use again",
               lambda: f" (shows {input_of(page, P_E).input_value()!r})")
    assert dash.state.request_id == rid and dash.state.requested.design.weights == weights  # nothing designed


def test_the_flight_path_angle_has_one_label_in_the_table_the_box_and_the_status(dash, page):
    from app.model.state import GAMMA_LABEL
    from core.rotorcraft.family import DesignConfig

    assert GAMMA_LABEL == "flight-path angle gamma [deg]"
    grid = DesignConfig().alpha_grid_deg  # the design grid's range, read from core
    tab(page, "Mission")
    label_of(page, GAMMA_LABEL)  # the segment box
    header = page.locator("table", has_text="kind").first.locator("th").all_inner_texts()
    assert GAMMA_LABEL in header, header  # the segment table
    status = f"{GAMMA_LABEL} designed: [{min(grid):g}, {max(grid):g}]"
    page.get_by_text(status).first.wait_for(timeout=10_000)  # the status line
    text = page.inner_text("body")
    assert "alpha range" not in text and "gamma [deg]" not in text.replace(GAMMA_LABEL, "")
    assert dash.mission.field_range("gamma_deg") == (min(grid), max(grid))  # the box takes what the design covers
    # another design grid: the box takes its range, and refuses what lies outside it by name
    tab(page, "Design")
    set_number(page, "alpha grid [deg]", "-30, 0, 30")
    wait_until(lambda: dash.mission.field_range("gamma_deg") == (-30.0, 30.0), 10.0, "the box's range follows")
    assert "-30 to 30 deg" in dash.mission.seg_fields["gamma_deg"].hint
    tab(page, "Mission")
    type_keys(page, GAMMA_LABEL, "40")
    note = notice(page, f"{GAMMA_LABEL} = 40")
    assert f"{GAMMA_LABEL} = 40 is outside the designed range [-30, 30] deg" in note.inner_text()
    page.get_by_text(f"{GAMMA_LABEL} designed: [-30, 30]").first.wait_for(timeout=60_000)  # the status follows
    tab(page, "Design")
    set_number(page, "alpha grid [deg]", ", ".join(f"{a:g}" for a in grid))
    wait_until(lambda: dash.state.requested.design.alpha_grid_deg == grid, 10.0, "the grid back")


def test_a_notification_closes_by_itself_titled_by_its_kind(dash, page):
    from app.view.notices import close_after

    tab(page, "Sensors")
    rid = dash.state.request_id
    type_keys(page, "seed", "x1")
    body = "seed = 'x1' is not a number"
    note = notice(page, body)
    shown = time.monotonic()
    page.mouse.move(page.viewport_size["width"] / 2, page.viewport_size["height"] - 20)  # hovering pauses it
    assert note.inner_text().startswith("Not applied")
    wait_until(lambda: page.locator(".mantine-Notification-root", has_text=body).count() == 0,
               close_after(body) + 10.0, "the notification closed by itself")
    gone = time.monotonic() - shown
    assert gone == pytest.approx(close_after(body), abs=3.0), gone
    assert dash.state.request_id == rid
    type_keys(page, "seed", "0")  # back as the module found it
    wait_until(lambda: input_of(page, "seed").input_value() == "0", 10.0, "seed 0")
