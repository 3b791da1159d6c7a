"""The Sensors tab's period rows (app.model.suite_edit), against what a suite file says and core designs.

A row's design is checked against the configuration that a suite file, written here by hand in the
documented format, gives through core (``--sensors FILE``); the GPS row against the GPS slider's
``position_period``; the designs made ahead against the panel's own rounding of the slider's float.
"""

from __future__ import annotations

import dataclasses

import pytest

from app.model.limits import NOISE_FIELDS
from app.model.neighbours import design_neighbours, gps_neighbours, period_neighbours
from app.model.noise_levels import box_label
from app.model.session_file import session_from_toml, session_toml
from app.model.state import Settings
from app.model.suite_edit import (
    channel_period,
    moved_channel,
    rows,
    slower_rows,
    twin_of,
    with_base_tick,
    with_channel_period,
)
from app.session.compare import settings_changes
from core.errors import InputError
from core.multirate.suite import SensorSuite
from core.rotorcraft.sensors import INPUTS, MEASURED


@pytest.fixture(scope="module")
def settings():
    return Settings.initial()


@pytest.fixture(scope="module")
def design(settings):
    return settings.design


SUITE_FILE = """
base_period = 0.02
[[sensor]]
name = "velocity"
channels = ["u_B", "v_B", "w_B"]
period = 0.02
noise = [0.02, 0.02, 0.02]
[[sensor]]
name = "gyro"
channels = ["p_B", "q_B", "r_B"]
period = 0.02
noise = [0.005235987755982988, 0.005235987755982988, 0.005235987755982988]
[[sensor]]
name = "gps"
channels = ["x", "y", "z"]
period = 0.4
noise = [0.1, 0.1, 0.1]
[[sensor]]
name = "attitude"
channels = ["phi", "theta", "psi"]
period = 0.1
noise = [0.008726646259971648, 0.008726646259971648, 0.008726646259971648]
[[actuator]]
name = "theta_0t"
period = 0.04
"""


def test_one_row_per_sensor_and_per_input(design):
    assert rows(design) == (("sensor", "velocity"), ("sensor", "gyro"), ("sensor", "gps"), ("sensor", "attitude")) \
        + tuple(("actuator", u) for u in INPUTS)
    assert [channel_period(design, k, n) for k, n in rows(design)] == [0.02, 0.02, 0.4, 0.02] + [0.02] * 4
    # each sensor's noise box is its group of three channels of y_m, under that group's label
    assert [box_label(design.sensor_suite, n) for k, n in rows(design) if k == "sensor"] == [f[0] for f in NOISE_FIELDS]
    assert MEASURED[6:9] == ("x", "y", "z")


def test_a_rows_design_is_the_one_a_suite_file_designs(design):
    """Attitude every 5 ticks and the tail rotor every 2, set on two rows: the configuration of the same
    suite read from a file (the key of the design cache is the configuration)."""
    tab = with_channel_period(with_channel_period(design, "sensor", "attitude", 0.1 + 1e-13),
                              "actuator", "theta_0t", 0.04 - 1e-13)  # a browser's floats, just off the grid
    from_file = SensorSuite.from_toml(SUITE_FILE, "hand-written").check(MEASURED, INPUTS)
    assert tab.suite == from_file
    assert tab == dataclasses.replace(design, suite=from_file)
    assert tab.schedule.h == 20 and not tab.schedule.omega_pattern[1, 3] and tab.schedule.omega_pattern[0, 3]
    assert slower_rows(tab) == "attitude 0.1 s, theta_0t 0.04 s"


def test_the_gps_row_is_the_gps_slider_and_the_paper_suite_stays_none(design):
    assert with_channel_period(design, "sensor", "gps", 0.2) == dataclasses.replace(design, position_period=0.2)
    slow = with_channel_period(design, "sensor", "attitude", 0.1)
    assert slow.suite is not None
    back = with_channel_period(slow, "sensor", "attitude", 0.02)
    assert back == design and back.suite is None  # the same design and cache entry as before any row moved
    acted = with_channel_period(design, "actuator", "theta_0", 0.06)
    assert with_channel_period(acted, "actuator", "theta_0", 0.02) == design
    assert slower_rows(design) == ""


@pytest.mark.parametrize("kind, name, value, words", [
    ("sensor", "attitude", 0.03, "attitude period = 0.03 s is not an integer multiple of the base tick of 0.02 s"),
    ("sensor", "gyro", 2.02, "gyro period"),
    ("actuator", "theta_1s", 0.0, "theta_1s update period"),
    ("sensor", "attitude", 0.14, "h = lcm = 140 ticks; this dashboard designs up to h = 100 ticks"),
    ("sensor", "magnetometer", 0.1, "sensor 'magnetometer' is not one of this design's sensors"),
    ("actuator", "rudder", 0.1, "input 'rudder' is not one of the X-Cell 60 helicopter's inputs"),
])
def test_a_period_the_tab_does_not_offer_is_refused_by_name(design, kind, name, value, words):
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        with_channel_period(design, kind, name, value)


def test_a_new_base_tick_keeps_every_tick_channels_at_every_tick(design):
    slow = with_channel_period(with_channel_period(design, "sensor", "attitude", 0.1), "actuator", "theta_0t", 0.04)
    fine = with_base_tick(slow, 0.01)
    assert [channel_period(fine, k, n) for k, n in rows(fine)] == [0.01, 0.01, 0.4, 0.1, 0.01, 0.01, 0.01, 0.04]
    assert with_base_tick(design, 0.01) == dataclasses.replace(design, base_period=0.01)
    coarse = with_base_tick(slow, 0.04)  # 0.1 s is no multiple of 0.04 s: the nearest, 2 ticks
    assert [channel_period(coarse, k, n) for k, n in rows(coarse)] == [0.04, 0.04, 0.4, 0.08, 0.04, 0.04, 0.04, 0.04]
    assert coarse.suite.actuators == ()  # at the base tick: no actuator


def test_every_period_has_the_one_twin_of_its_tick(design):
    twin = twin_of(design)
    assert twin == design.single_rate() and twin.suite is None
    for kind, name in rows(design):
        assert twin_of(with_channel_period(design, kind, name, 0.06)) == twin, name


def test_the_row_moved_last_is_designed_ahead_as_the_panel_builds_its_steps(design):
    """One and two steps either side of the attitude row after a step of it, the GPS's always, each equal to
    the panel's design for the slider's float (app.session.sensors_panel calls with_channel_period)."""
    before = with_channel_period(design, "sensor", "attitude", 0.1)
    after = with_channel_period(before, "sensor", "attitude", 0.12)
    assert moved_channel(after, before) == ("sensor", "attitude")
    near = period_neighbours(after, before)
    # 0.14 s is 7 ticks: lcm(7, 20) = 140 is past the tab's h, so that step is left out, as the tab refuses it
    assert [channel_period(d, "sensor", "attitude") for d in near] == [0.1, 0.08, 0.16]
    for d in near:
        assert d == with_channel_period(after, "sensor", "attitude", channel_period(d, "sensor", "attitude") + 1e-13)
        assert dataclasses.replace(d, suite=after.suite) == after  # nothing else moved
    gps = gps_neighbours(after)  # GPS at 19 ticks beside attitude at 6: lcm 114, past the tab's h
    assert [round(d.position_period / 0.02) for d in gps] == [21, 18, 22]
    assert design_neighbours(after, before) == gps + near  # the GPS's first, then the row moved last
    # the GPS steps of the attitude at 5 ticks: lcm(5, 21) = 105 and lcm(5, 22) = 110 are past the tab's h
    assert [d.position_period for d in gps_neighbours(before)] == [0.38, 0.36]
    assert [d.sensor_suite.h for d in gps_neighbours(before)] == [95, 90]
    # the GPS moved, or a weight: no attitude steps
    assert moved_channel(with_channel_period(after, "sensor", "gps", 0.42), after) == ("sensor", "gps")
    assert period_neighbours(with_channel_period(after, "sensor", "gps", 0.42), after) == ()
    assert moved_channel(dataclasses.replace(after, alpha_grid_deg=(-10.0, 0.0, 10.0)), after) is None


def test_a_session_file_keeps_every_rows_period(settings):
    d = with_channel_period(with_channel_period(settings.design, "sensor", "gyro", 0.04), "actuator", "theta_1c", 0.1)
    s = dataclasses.replace(settings, design=d)
    text = session_toml(s)
    assert "gyro_period_s = 0.04" in text and "theta_1c_update_period_s = 0.1" in text
    assert session_from_toml(text, settings) == s
    # a file from before the rows: every other channel at the base tick
    old = "\n".join(line for line in text.splitlines() if "_period_s" not in line or "position" in line
                    or "base" in line)
    assert session_from_toml(old, s).design == settings.design
    bad = text.replace("gyro_period_s = 0.04", "gyro_period_s = 1e308")
    with pytest.raises(InputError, match=r"session file <session>: \[sensors\] gyro_period_s: gyro period = 1e\+308"):
        session_from_toml(bad, settings)


def test_the_history_names_the_row_that_moved(settings):
    d = with_channel_period(settings.design, "sensor", "attitude", 0.1)
    assert settings_changes(dataclasses.replace(settings, design=d), settings) == "attitude period 0.02 -> 0.1 s"
