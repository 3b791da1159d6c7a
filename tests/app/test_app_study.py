"""The design-study pieces of the dashboard without a browser: sessions as TOML, the weight sliders'
mapping, the study runner (a real spawned process), the metrics table and the history."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

from app.model import session_file
from app.model.state import Settings
from app.model.weight_sliders import (
    GROUPS,
    LOG_STEP,
    SHOWN_FACTOR,
    box_value,
    slider_exponent,
    vector_text,
    with_slider,
    with_value,
    with_vector,
)
from core.errors import InputError
from core.flight.mission import builtin_mission
from core.rotorcraft.presets import load_weights


# -- sessions ------------------------------------------------------------------------------------------
def _changed() -> Settings:
    s = Settings.initial()
    m = builtin_mission("paper-helix")
    from app.model.state import config_following

    w = dataclasses.replace(s.design.weights, input_rate=(100.0, 200.0, 300.0, 400.0))
    d = config_following(m, s.design, position_period=0.2, base_period=0.04, weights=w,
                          alpha_grid_deg=(-30.0, 0.0, 30.0))
    return dataclasses.replace(s, mission=m, design=d, noise=True, seed=7, single_rate=True,
                               noise_std=(0.05, math.radians(0.6), 0.2, math.radians(1.0)))


def test_a_session_file_reads_back_to_the_same_settings():
    s = _changed()
    back = session_file.session_from_toml(session_file.session_toml(s), Settings.initial(), source="s.toml")
    assert back.mission == s.mission and back.design == s.design
    assert (back.noise, back.seed, back.single_rate) == (True, 7, True)
    np.testing.assert_allclose(back.noise_std, s.noise_std, rtol=1e-12)
    # the file says the noise in the Sensors tab's units (deg, deg/s), as the GUI shows it
    text = session_file.session_toml(s)
    assert "noise_omega_deg_s = 0.6" in text and "noise_lambda_deg = 1.0" in text
    # and an angle typed in the segment editor as it was typed (14.9 deg/s, not 14.900000000000002), to the same radians
    from app.model.state import segment_fields, segment_from_fields

    seg = segment_from_fields({**segment_fields(s.mission.segments[0]), "kind": "helix", "yaw_rate_deg": 14.9})
    typed = dataclasses.replace(s, mission=dataclasses.replace(s.mission, segments=(seg, *s.mission.segments[1:])))
    text = session_file.session_toml(typed)
    assert "yaw_rate_deg = 14.9\n" in text and "14.90000" not in text
    back = session_file.session_from_toml(text, Settings.initial(), source="s.toml")
    assert back.mission.segments[0].yaw_rate == seg.yaw_rate


BASE = session_file.session_toml(Settings.initial())


@pytest.mark.parametrize("text, words", [
    (BASE.replace('format = "mrtrack-session-1"', 'format = "other"'), "format = 'other' is not 'mrtrack-session-1'"),
    (BASE + "\ncolour = 1\n", "unknown key 'colour'"),
    (BASE.replace("[sensors]", "[sensors]\nnoize = true"), "[sensors] unknown key 'noize': did you mean noise?"),
    (BASE.replace("base_period_s = 0.02", "base_period_s = 0.03"), "base_period_s = 0.03 s is not one of 0.01, 0.02, 0.04"),
    (BASE.replace("position_period_s = 0.4", "position_period_s = 5.0"),
     "position_period_s = 5.0 s is outside 0.02 to 2 s: the limit is 1 to 100 base ticks of 0.02 s"),
    (BASE.replace("position_period_s = 0.4", "position_period_s = 0.03"),  # the command line's words
     "position_period_s = 0.03 s is not an integer multiple of the base tick of 0.02 s (1.5 ticks)"),
    (BASE.replace("position_period_s = 0.4", "position_period_s = nan"), "position_period_s = nan must be a finite number"),
    (BASE.replace("seed = 0", "seed = -3"), "seed = -3 is outside [0, 2147483647]"),
    (BASE.replace("seed = 0", "seed = 1.5"), "seed = 1.5 must be a whole number"),
    (BASE.replace("noise_p_m = 0.1", "noise_p_m = 99.0"), "noise p [m] = 99.0 is outside the allowed range [0, 10]"),
    (BASE.replace("noise = false", 'noise = "yes"'), "[sensors] noise = 'yes' must be true or false"),
    (BASE.replace("duration = 20.0", "duration = 5000.0", 1), "exceeds the mission limit of 1800 s"),
    (BASE.replace("speed = 1.0", "speed = 100.0", 1), "speed = 100.0 m/s is outside the allowed range [0, 15]"),
    (BASE.replace("[design.weights]", "[design.weights]\nstat = 1.0"), "unknown key 'stat': did you mean state?"),
    (BASE.replace("integrator = 0.0", 'integrator = "big"'), "integrator = 'big' must be a number or an array"),
    (BASE.replace("integrator = 0.0", "integrator = [1.0, 2.0]"), "integrator has 2 entries; it needs 4"),
    (BASE.replace("alpha_grid_deg = [", "alpha_grid_deg = [85.0, "), "alpha_grid_deg"),
    (BASE.replace("[sensors]", "[sensors]\n[sensors.x]"), "[sensors] unknown key 'x'"),
    ("format = \n", "not valid TOML"),
    # nothing a control could not set: the weights within core's ranges, periods that overflow the tick count
    (BASE.replace("state = [0.5, 0.5,", "state = [1e308, 0.5,"), "state[0] = 1e+308 is outside the allowed range [0, 1000]"),
    (BASE.replace("input_rate = [361.4516240192814,", "input_rate = [1e-300,"),
     "input_rate[0] = 1e-300 is outside the allowed range [1, 10000]"),
    (BASE.replace("integrator = 0.0", "integrator = -1.0"), "integrator"),
    (BASE.replace("position_period_s = 0.4", "position_period_s = 1e308"),
     "position_period_s = 1e+308 s is outside 0.02 to 2 s: the limit is 1 to 100 base ticks"),
    (BASE.replace("position_period_s = 0.4", "position_period_s = -inf"), "position_period_s = -inf must be a finite"),
    (BASE.replace('name = "paper-ramp"', 'name = "a\\u202eb"'), "control or format character U+202E"),
    (BASE.replace('name = "paper-ramp"', 'name = "a\\u200bb"'), "control or format character U+200B"),
    (BASE.replace('name = "paper-ramp"', 'name = "a\\u0000b"'), "control or format character U+0000"),
    (BASE + '[[mission.segment]]\nkind = "line"\nduration = 1.0\nspeed = 1.0\n' * 60, "segments: the limit is 50"),
], ids=lambda v: v[-40:] if isinstance(v, str) and len(v) > 60 else v)
def test_a_bad_session_file_is_an_error_naming_the_key_and_the_limit(text, words):
    with pytest.raises(InputError) as exc:
        session_file.session_from_toml(text, Settings.initial(), source="bad.toml")
    assert words in str(exc.value) and "bad.toml" in str(exc.value)


def test_a_session_file_is_bounded_and_text_only():
    with pytest.raises(InputError, match=r"exceed the limit of 100000"):
        session_file.session_from_toml(b"#" * 100_001, Settings.initial(), source="big.toml")
    with pytest.raises(InputError, match="is not UTF-8 text"):
        session_file.session_from_toml(b"\xff\xfe\x00ELF", Settings.initial(), source="x.toml")
    with pytest.raises(InputError, match="NUL bytes"):
        session_file.session_from_toml("a = 1\x00", Settings.initial(), source="x.toml")


def test_the_run_export_records_the_settings_and_the_single_rate_run(tmp_path):
    import json

    from core.flight.simulate import SimResult

    def run(n):
        z = np.zeros((n, 3))
        return SimResult(np.arange(n) * 0.02, np.zeros((n, 16)), np.zeros((n, 4)), z, np.zeros((n, 12)), z, z,
                         np.zeros(n), np.zeros(n, int), np.zeros(0), np.zeros((0, 3)), "ok")

    s = _changed()
    files = session_file.save_run(tmp_path, "r", s, run(5), run(4))
    assert sorted(f.name for f in files) == sorted(f"r{t}.{x}" for t in ("", "-single") for x in "csv gps.csv json npz".split())
    info = json.loads((tmp_path / "r.json").read_text())
    assert info["single_rate_run"] == ["r-single.npz", "r-single.json"] and info["csv"] == ["r.csv", "r.gps.csv"]
    assert info["settings"]["sensors"]["position_period_s"] == 0.2
    assert info["settings"]["design"]["weights"]["input_rate"] == [100.0, 200.0, 300.0, 400.0]
    assert info["settings"]["mission"]["name"] == "paper-helix"
    assert SimResult.load(tmp_path / "r-single").t.size == 4


# -- weight sliders -------------------------------------------------------------------------------------
SPECS = [spec for _, specs in GROUPS for spec in specs]
DEG_ = 180.0 / math.pi  # deg per rad, the shown unit of angles and angular rates


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.label)
def test_a_weight_slider_sets_its_channels_only(spec):
    w = load_weights("paper-calibrated")
    new = with_slider(spec, w, spec.lo + 1.0)
    n = len(SHOWN_FACTOR[spec.field])
    before, after = w.vector(spec.field, n), new.vector(spec.field, n)
    for c in range(n):
        if c in spec.channels:  # 10**e in the shown unit, SI inside
            assert after[c] == pytest.approx(10.0 ** (spec.lo + 1.0) / SHOWN_FACTOR[spec.field][c], rel=1e-12)
        else:
            assert after[c] == before[c]
    assert slider_exponent(spec, new) == pytest.approx(spec.lo + 1.0)
    with pytest.raises(InputError, match="outside"):
        with_slider(spec, w, spec.hi + 1.0)


def test_the_integrator_slider_leftmost_is_zero():
    spec = next(s for s in SPECS if s.field == "integrator")
    w = with_slider(spec, load_weights("default"), spec.lo)
    assert np.all(w.vector("integrator", 4) == 0.0)
    assert box_value(spec, w) == 0.0 and slider_exponent(spec, w) == spec.lo  # the box reads 0, not -4


def positions(spec) -> list[float]:
    """Every position the slider offers (its grid from lo to hi), computed here from the range alone."""
    n = round((spec.hi - spec.lo) / 0.05)
    return [spec.lo + k * (spec.hi - spec.lo) / n for k in range(n + 1)]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.label)
def test_the_box_shows_the_value_in_its_unit_at_every_slider_position(spec):
    assert LOG_STEP == 0.05
    w = load_weights("paper-calibrated")
    for e in positions(spec):
        moved = with_slider(spec, w, e)
        shown = box_value(spec, moved)
        if spec.zero_at_min and e == spec.lo:
            assert shown == 0.0
        else:
            assert shown == pytest.approx(10.0**e, rel=1e-5), (e, shown)  # the value, never the exponent
            assert slider_exponent(spec, moved) == pytest.approx(e, abs=1e-9)
    # a position off the grid (a raw client) is taken on the grid
    assert box_value(spec, with_slider(spec, w, spec.lo + 1.01)) == pytest.approx(10.0 ** (spec.lo + 1.0), rel=1e-5)


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.label)
def test_a_value_typed_in_the_unit_sets_its_channels_to_it(spec):
    w = load_weights("paper-calibrated")
    n = len(SHOWN_FACTOR[spec.field])
    per_si = {"measurement_noise_std": [1, 1, 1, DEG_, DEG_, DEG_, 1, 1, 1, DEG_, DEG_, DEG_],
              "integrator_noise": [DEG_] * 4}.get(spec.field, [1.0] * n)  # the shown unit per SI unit
    before = w.vector(spec.field, n)
    for typed in (10.0 ** spec.lo, 10.0 ** (spec.lo + 0.37), 3.0 * 10.0 ** (spec.hi - 1), 10.0 ** spec.hi):
        new = with_value(spec, w, typed)
        after = new.vector(spec.field, n)
        for c in range(n):
            if c in spec.channels:
                assert after[c] == pytest.approx(typed / per_si[c], rel=1e-12)
            else:
                assert after[c] == before[c]
        assert box_value(spec, new) == pytest.approx(typed, rel=1e-6)  # the box shows what was typed
        e = slider_exponent(spec, new)  # the slider: log10 of it on the 0.05 grid
        assert e == pytest.approx(round(math.log10(typed) / 0.05) * 0.05, abs=1e-9) and spec.lo <= e <= spec.hi
    lo, hi = 10.0**spec.lo, 10.0**spec.hi
    off = "0 (off) or a value in" if spec.zero_at_min else "a value in"
    for bad, words in ((hi * 1.5, "is above the slider's range"), (lo / 2, "is below the slider's range"),
                       (-1.0, "is negative"), (math.nan, "is not a finite number"), (math.inf, "is not a finite number"),
                       ("5", "is not a finite number"), (True, "is not a finite number")):
        with pytest.raises(InputError) as exc:
            with_value(spec, w, bad)
        text = str(exc.value)
        assert text.startswith(f"{spec.box} = ") and words in text, text
        if isinstance(bad, float) and math.isfinite(bad):
            assert f"give {off} [{lo:g}, {hi:g}]" in text, text


def test_zero_turns_the_integrator_off_and_nothing_else():
    spec = next(s for s in SPECS if s.field == "integrator")
    on = with_value(spec, load_weights("default"), 0.5)
    assert np.all(on.vector("integrator", 4) == 0.5) and box_value(spec, on) == 0.5
    off = with_value(spec, on, 0)
    assert np.all(off.vector("integrator", 4) == 0.0) and box_value(spec, off) == 0.0
    assert slider_exponent(spec, off) == spec.lo
    for other in (s for s in SPECS if not s.zero_at_min):  # 0 is below every other range
        with pytest.raises(InputError, match=r"= 0 is below the slider's range: give a value in \["):
            with_value(other, on, 0)


def test_a_design_noise_box_shows_the_sensors_tab_number_for_the_same_level():
    from app.model.state import NOISE_FIELDS, box_number

    level = (0.0123456789, math.radians(0.37), 0.1, math.radians(0.5))  # v m/s, omega rad/s, p m, lambda rad
    w = load_weights("paper-calibrated")
    w = dataclasses.replace(w, measurement_noise_std=tuple(np.repeat(level, 3)))
    noise = {s.label: s for s in SPECS if s.field == "measurement_noise_std"}
    for (label, to_si), x in zip(NOISE_FIELDS, level):
        sensors = box_number(x / to_si)  # what the Sensors tab's box is given (app.session.session)
        design = box_value(noise[f"{label} (design)"], w)
        assert design == sensors, (label, design, sensors)
    assert box_value(noise["noise p [m] (design)"], w) == 0.1  # not -1, the slider's exponent
    assert box_value(noise["noise omega [deg/s] (design)"], w) == 0.37
    assert box_value(noise["noise v [m/s] (design)"], w) == 0.0123457


def test_noise_is_shown_in_the_sensor_tabs_units():
    w = load_weights("paper-calibrated")
    # the paper's sensor noise: 0.02 m/s, 0.3 deg/s, 0.1 m, 0.5 deg (the Sensors tab's numbers)
    assert vector_text(w, "measurement_noise_std") == "0.02, 0.02, 0.02, 0.3, 0.3, 0.3, 0.1, 0.1, 0.1, 0.5, 0.5, 0.5"
    assert vector_text(w, "regulated_noise_std") == "0.1, 0.1, 0.1, 0.5"
    back = with_vector(w, "measurement_noise_std", vector_text(w, "measurement_noise_std"))
    np.testing.assert_allclose(back.measurement_noise_std, w.measurement_noise_std, rtol=1e-6)
    with pytest.raises(InputError, match="give 1 value or 12"):
        with_vector(w, "state", "1, 2, 3")


# -- the study runner (a real spawned process) ------------------------------------------------------------
def counting_study(progress, steps: int, pause_s: float) -> dict:
    """A picklable study for the runner tests: ``steps`` progress calls ``pause_s`` apart."""
    for i in range(steps):
        progress(i / steps, f"step {i}")
        time.sleep(pause_s)  # deliberate: a study step that takes this long
    return {"steps": steps}


def failing_study(progress) -> None:
    raise InputError("study input is bad: x = 3 exceeds the limit of 2")


@pytest.fixture
def runner():
    from app.runtime.study_runner import StudyRunner

    events = []
    r = StudyRunner(events.append, timeout_s=20.0)
    r.events = events
    yield r
    r.stop()


def _wait(events, kind, sid, timeout=60.0):
    from tests.support.servers import wait_until

    return wait_until(lambda: [e for e in events if e.kind == kind and e.study_id == sid], timeout,
                      f"a {kind} event of study {sid}", lambda: f"; events: {[(e.kind, e.study_id) for e in events]}")


def test_the_study_runner_runs_reports_progress_and_returns(runner):
    sid = runner.submit("count", counting_study, steps=5, pause_s=0.2)
    done = _wait(runner.events, "done", sid)
    assert done[0].result == {"steps": 5}
    assert any(e.kind == "progress" and e.study_id == sid for e in runner.events)


def test_a_newer_study_cancels_the_running_one(runner):
    first = runner.submit("count", counting_study, steps=200, pause_s=0.05)
    from tests.support.servers import wait_until

    wait_until(lambda: any(e.kind == "progress" and e.study_id == first and e.fraction > 0 for e in runner.events),
               60.0, "the first study running")
    second = runner.submit("count", counting_study, steps=2, pause_s=0.01)
    _wait(runner.events, "cancelled", first, timeout=10.0)
    assert _wait(runner.events, "done", second)[0].result == {"steps": 2}
    assert not any(e.kind == "done" and e.study_id == first for e in runner.events)


def test_a_cancelled_study_ends_and_an_error_is_reported(runner):
    sid = runner.submit("count", counting_study, steps=200, pause_s=0.05)
    from tests.support.servers import wait_until

    wait_until(lambda: runner.running is not None, 30.0, "running")
    assert runner.cancel()
    _wait(runner.events, "cancelled", sid, timeout=30.0)
    bad = runner.submit("fail", failing_study)
    err = _wait(runner.events, "error", bad)
    assert "x = 3 exceeds the limit of 2" in err[0].text


def test_a_study_past_its_time_limit_is_stopped():
    from app.runtime.study_runner import StudyRunner

    events = []
    r = StudyRunner(events.append, timeout_s=2.0)
    try:
        sid = r.submit("count", counting_study, steps=1, pause_s=60.0)  # never calls progress again
        err = _wait(events, "error", sid, timeout=60.0)
        assert "ran longer than the limit of 2 s" in err[0].text
        assert r.worker_pids() == []  # the process was killed
        again = r.submit("count", counting_study, steps=1, pause_s=0.0)
        assert _wait(events, "done", again)[0].result == {"steps": 1}  # on a fresh process
    finally:
        r.stop()


# -- one runner shared by sessions (owners) ------------------------------------------------------------------
def touching_study(progress, path: str, steps: int, pause_s: float) -> dict:
    """counting_study that writes "started" to ``path`` first and "finished" at its end (a test sees
    whether and how far it ran even when its owner gets no events)."""
    from pathlib import Path

    Path(path).write_text("started")
    out = counting_study(progress, steps, pause_s)
    Path(path).write_text("finished")
    return out


@pytest.fixture
def shared():
    """A runner without a default owner; ``shared.log`` records (owner label, kind, study id) in arrival order."""
    from app.runtime.study_runner import StudyRunner

    r = StudyRunner(timeout_s=20.0)
    r.log = []
    yield r
    r.stop()


def _owner(runner, label: str):
    events = []

    def on_event(ev):
        events.append(ev)
        runner.log.append((label, ev.kind, ev.study_id, ev.text))

    o = runner.owner(on_event)
    o.events = events
    return o


def _stepping(owner, sid):
    from tests.support.servers import wait_until

    wait_until(lambda: any(e.kind == "progress" and e.study_id == sid and e.fraction > 0 for e in owner.events),
               60.0, f"study {sid} running", lambda: f"; events: {[(e.kind, e.study_id) for e in owner.events]}")


def _waiting_texts(owner, sid):
    return [e.text for e in owner.events if e.kind == "progress" and e.study_id == sid and e.text.startswith("waiting")]


def _started_at(log, sid):
    """Where the log shows study ``sid``'s first step (the runner relays the newest progress of each poll)."""
    return next(i for i, (_, kind, s, text) in enumerate(log) if s == sid and not text.startswith("waiting"))


def test_owners_share_the_runner_one_study_at_a_time_first_come_first_served(shared):
    from tests.support.servers import wait_until

    a, b, c = (_owner(shared, x) for x in "abc")
    first = a.submit("count", counting_study, steps=40, pause_s=0.05)
    _stepping(a, first)
    second = b.submit("count", counting_study, steps=2, pause_s=0.01)
    third = c.submit("count", counting_study, steps=3, pause_s=0.01)
    assert a.running == (first, "count") and b.running is None and c.running is None
    # each waiting study is told why nothing happens, and C again once A's ended
    wait_until(lambda: _waiting_texts(b, second) and _waiting_texts(c, third), 10.0, "the waiting reports")
    assert _waiting_texts(b, second)[0] == "waiting for another session's study (1 ahead)"
    assert _waiting_texts(c, third)[0] == "waiting for another session's study (2 ahead)"
    assert _wait(a.events, "done", first)[0].result == {"steps": 40}  # not cancelled by B's or C's submit
    assert _wait(b.events, "done", second)[0].result == {"steps": 2}
    assert _wait(c.events, "done", third)[0].result == {"steps": 3}
    assert "waiting for another session's study (1 ahead)" in _waiting_texts(c, third)
    assert all(e.fraction == 0.0 for e in b.events + c.events if e.text.startswith("waiting"))
    assert not any(e.kind in ("cancelled", "error") for e in a.events + b.events + c.events)
    # one at a time, in the order submitted: each starts after the previous one's end
    log = shared.log
    done = {sid: log.index(next(x for x in log if x[1] == "done" and x[2] == sid)) for sid in (first, second, third)}
    assert done[first] < _started_at(log, second) < done[second] < _started_at(log, third) < done[third]
    # a study's events go to its owner only
    assert {e.study_id for e in a.events} == {first}
    assert {e.study_id for e in b.events} == {second}
    assert {e.study_id for e in c.events} == {third}


def test_an_owners_cancel_stops_its_own_study_and_the_next_session_runs(shared):
    from tests.support.servers import wait_until

    a, b = _owner(shared, "a"), _owner(shared, "b")
    first = a.submit("count", counting_study, steps=200, pause_s=0.05)  # 10 s unless cancelled
    _stepping(a, first)
    second = b.submit("count", counting_study, steps=2, pause_s=0.01)
    wait_until(lambda: _waiting_texts(b, second), 10.0, "B told it waits")
    assert b.running is None
    assert a.cancel()
    assert _wait(a.events, "cancelled", first, timeout=10.0)[0].text == "cancelled"
    assert _wait(b.events, "done", second, timeout=10.0)[0].result == {"steps": 2}
    assert not any(e.kind == "done" for e in a.events)
    assert not any(e.kind in ("cancelled", "error") for e in b.events)


def test_a_second_submit_replaces_the_owners_waiting_study_only(shared):
    a, b = _owner(shared, "a"), _owner(shared, "b")
    long = b.submit("count", counting_study, steps=40, pause_s=0.05)
    _stepping(b, long)
    a1 = a.submit("count", counting_study, steps=2, pause_s=0.01)
    a2 = a.submit("count", counting_study, steps=3, pause_s=0.01)
    assert _wait(a.events, "cancelled", a1, timeout=10.0)[0].text == "replaced by a newer request"
    assert b.running == (long, "count")  # A's submits leave B's study alone
    assert _wait(b.events, "done", long)[0].result == {"steps": 40}
    assert _wait(a.events, "done", a2)[0].result == {"steps": 3}
    assert _started_at(shared.log, a2) > shared.log.index(next(x for x in shared.log if x[1:3] == ("done", long)))
    # the replaced study never ran: no progress of its own, no end but its cancellation
    assert [e.kind for e in a.events if e.study_id == a1 and not e.text.startswith("waiting")] == ["cancelled"]
    assert not any(e.kind in ("cancelled", "error") for e in b.events)


def test_a_closed_owner_gets_no_events_and_its_studies_do_not_run(shared, tmp_path):
    from tests.support.servers import wait_until

    a, b, c = (_owner(shared, x) for x in "abc")
    # A's waiting study: dropped at close, never started
    long = b.submit("count", counting_study, steps=40, pause_s=0.05)
    _stepping(b, long)
    waiting_marker = tmp_path / "a-waiting"
    sid = a.submit("touch", touching_study, path=str(waiting_marker), steps=2, pause_s=0.01)
    wait_until(lambda: _waiting_texts(a, sid), 10.0, "A told it waits")
    seen = len(a.events)
    a.close()
    assert a.closed and a.running is None and not a.cancel()
    later = a.submit("touch", touching_study, path=str(waiting_marker), steps=1, pause_s=0.0)
    assert later > sid  # ids stay unique, nothing is queued
    assert _wait(b.events, "done", long)[0].result == {"steps": 40}
    assert not any(e.kind in ("cancelled", "error") for e in b.events)
    after = c.submit("count", counting_study, steps=1, pause_s=0.0)
    assert _wait(c.events, "done", after)[0].result == {"steps": 1}
    assert not waiting_marker.exists() and len(a.events) == seen
    # A's running study: stopped at close (its process goes on to the next study), no events
    d, e = _owner(shared, "d"), _owner(shared, "e")
    running_marker = tmp_path / "d-running"
    mine = d.submit("touch", touching_study, path=str(running_marker), steps=200, pause_s=0.05)  # 10 s
    _stepping(d, mine)
    nxt = e.submit("count", counting_study, steps=1, pause_s=0.0)
    seen = len(d.events)
    d.close()
    assert _wait(e.events, "done", nxt, timeout=10.0)[0].result == {"steps": 1}
    assert running_marker.read_text() == "started"  # it did not run to its end
    assert len(d.events) == seen
    shared.stop()
    a.close(), e.close()  # after stop: no error


def test_owners_submitting_cancelling_and_closing_from_many_threads_get_one_end_per_study(shared):
    """Six sessions' callback threads at once (seeded): every study of an open owner ends exactly once
    (done, cancelled or error) with nothing after its end; a closed owner gets nothing after close()."""
    import random
    import threading

    from tests.support.servers import wait_until

    owners = [_owner(shared, str(i)) for i in range(6)]
    submitted = {i: [] for i in range(6)}
    after_close = []

    def session(i: int) -> None:
        rng, o = random.Random(i), owners[i]
        for _ in range(25):
            x = rng.random()
            if x < 0.6:
                submitted[i].append(o.submit("count", counting_study, steps=rng.randint(1, 4), pause_s=0.01))
            elif x < 0.9:
                o.cancel()
            time.sleep(rng.random() * 0.1)  # deliberate: random interleaving of the threads
        if i % 3 == 0:
            o.close()
            seen = len(o.events)
            after_close.append((o, seen))

    threads = [threading.Thread(target=session, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60.0)

    def ended(i):
        return {e.study_id for e in owners[i].events if e.kind != "progress"}

    wait_until(lambda: all(set(submitted[i]) <= ended(i) for i in range(6) if i % 3), 60.0, "every study ended",
               lambda: f"; left: {[sorted(set(submitted[i]) - ended(i)) for i in range(6)]}")
    for i in range(6):
        if i % 3 == 0:
            continue
        for sid in submitted[i]:
            kinds = [e.kind for e in owners[i].events if e.study_id == sid]
            assert [k for k in kinds if k != "progress"] == [kinds[-1]] and kinds[-1] != "progress", (sid, kinds)
    assert any(e.kind == "done" for o in owners for e in o.events)
    assert len(after_close) == 2 and all(len(o.events) == seen for o, seen in after_close)
    ids = [sid for i in range(6) for sid in submitted[i]]
    assert len(set(ids)) == len(ids)  # unique across owners


def test_study_periods_are_on_the_base_tick_grid_and_hold_the_current_one():
    from app.session.gps_study import study_periods

    assert study_periods(0.02, 0.4) == (0.02, 0.04, 0.1, 0.2, 0.4, 1.0, 2.0)
    assert study_periods(0.02, 0.3) == (0.02, 0.04, 0.1, 0.2, 0.3, 0.4, 1.0, 2.0)
    assert study_periods(0.04, 0.04) == (0.04, 0.2, 0.4, 1.0, 2.0)
    assert study_periods(0.01, 0.01) == (0.01, 0.02, 0.04, 0.1, 0.2, 0.4, 1.0)  # 2 s is 200 ticks


# -- metrics table and history --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def flown():
    """The paper-ramp flown with the start preset's family (design cached on disk by core)."""
    from app.runtime.jobs import Job, run_job

    s = Settings.initial()
    res = run_job(Job(1, s.design, s.mission, s.sim, None, send_family=True))
    return s, res.family, res.run


def test_the_metrics_table_shows_core_metrics_and_the_differences(flown):
    from app.model.state import Published
    from app.session.compare import Snapshot, metrics_table
    from core.flight.metrics import flight_metrics

    s, fam, run = flown
    snap = Snapshot.of(Published(3, s, fam, run, None))
    m = flight_metrics(run, fam.trims[0].params.u_max, s.mission.duration)
    assert snap.metrics == m
    table = metrics_table(snap)
    assert f"| {m.rms_p_E_m:.4g} |" in table and f"| {m.peak_p_E_m:.4g} |" in table
    assert f"{m.segments[1].settle_s:.4g}" in table and "baseline" not in table
    with_base = metrics_table(snap, snap)
    assert "current - baseline" in with_base and "| +0 |" in with_base


def test_round_off_reads_as_0_in_the_metrics_table(flown):
    """A noise-free flight starts on its reference: its first segment's |p_E| is round-off (some 1e-14 m),
    shown as 0 with a note, never as 2.251e-14; so is a difference within the round-off."""
    import dataclasses

    from app.model.state import Published
    from app.session.compare import ROUND_OFF_NOTE, Snapshot, metrics_table
    from app.view.text import md_text
    from core.flight.metrics import ROUND_OFF, SETTLE_BAND_M

    s, fam, run = flown
    snap = Snapshot.of(Published(3, s, fam, run, None))
    first, later = snap.metrics.segments[0], snap.metrics.segments[1:]
    assert 0 < first.rms_p_E_m <= ROUND_OFF and 0 < first.peak_p_E_m <= ROUND_OFF  # the round-off, not 0
    # the bound lies far below what a flight's errors are (a settled segment's mean error, the settle band)
    assert min(g.steady_p_e_m for g in later) > 1e3 * ROUND_OFF and SETTLE_BAND_M > 1e6 * ROUND_OFF
    table = metrics_table(snap)
    cells = {line.split(" | ")[0].strip("| "): line.split(" | ")[1].strip(" |") for line in table.splitlines()
             if line.startswith("| seg")}
    assert cells[md_text("seg 1 RMS |p_E| [m]")] == cells[md_text("seg 1 peak |p_E| [m]")] == "0"
    assert "e-1" not in table and ROUND_OFF_NOTE in table
    # a baseline whose first segment differs by round-off: the difference reads +0
    m = snap.metrics
    seg1 = dataclasses.replace(first, rms_p_E_m=3 * first.rms_p_E_m)
    other = dataclasses.replace(snap, metrics=dataclasses.replace(m, segments=(seg1,) + m.segments[1:]))
    with_base = metrics_table(snap, other)
    assert f"| {md_text('seg 1 RMS |p_E| [m]')} | 0 | 0 | +0 |" in with_base and "e-1" not in with_base
    # a table without round-off has no note
    clean = dataclasses.replace(m, segments=m.segments[1:])
    assert ROUND_OFF_NOTE not in metrics_table(dataclasses.replace(snap, metrics=clean))


def test_the_history_keeps_the_last_ten_distinct_results(flown):
    from app.model.state import Published
    from app.session.compare import History, Snapshot

    s, fam, run = flown
    h = History()
    for i in range(14):
        h.add(Snapshot.of(Published(i + 1, dataclasses.replace(s, seed=i), fam, run, None)))
    h.add(Snapshot.of(Published(20, dataclasses.replace(s, seed=13), fam, run, None)))  # same settings as #14
    assert len(h) == 10 and h.keys()[0] == "#20" and "#14" not in h.keys() and h.keys()[-1] == "#5"
    assert h.get("#7").settings.seed == 6 and h.get("#1") is None


def test_the_gps_study_flies_the_sessions_noise_levels_and_alpha_grid():
    """The study's rows against flights flown one by one with simulate(): the design of the session's
    alpha grid, the Sensors tab's noise levels (here GPS noise 1 m, the others zero) and each seed."""
    from app.session.gps_study import gps_period_study
    from core.flight.metrics import flight_metrics
    from core.flight.mission import Mission, Segment
    from core.flight.simulate import SimSettings, simulate
    from core.rotorcraft.design import DesignConfig, design_family

    m = Mission("short", (Segment("line", 6.0, 1.0),), design_speed=1.0)
    levels, grid = (0.0, 0.0, 1.0, 0.0), (-20.0, 0.0, 20.0)
    w = load_weights("paper-calibrated")
    r = gps_period_study(lambda f, t: None, mission=m, weights=w, base_period=0.02, periods=(0.4,), seeds=2,
                         noise_std=levels, alpha_grid_deg=grid)
    assert r["noise_std"] == list(levels) and r["alpha_grid_deg"] == list(grid)
    cfg = DesignConfig(speed=1.0, position_period=0.4, alpha_grid_deg=grid, weights=w)
    fam = design_family(cfg)
    got = r["rows"][0]["multi"]
    assert got["h2_norm"] == pytest.approx(float(fam.norms[1]), rel=1e-12)  # the grid point gamma = 0
    want = [flight_metrics(simulate(fam, m, SimSettings(noise=True, seed=s, noise_std=levels)),
                           fam.trims[0].params.u_max, m.duration).rms_p_E_m for s in (0, 1)]
    assert got["rms_p_E_m"]["values"] == pytest.approx(want, rel=1e-12)
    # the paper's levels (GPS 0.1 m) give other flights: the levels did reach the sweep
    paper = flight_metrics(simulate(fam, m, SimSettings(noise=True, seed=0)), fam.trims[0].params.u_max,
                           m.duration).rms_p_E_m
    assert abs(paper - want[0]) > 1e-3 * want[0]


def test_a_stopped_study_process_is_replaced_and_the_waiting_studies_go_on(shared):
    """A SIGSTOPped study process (it cannot even be told to stop) is replaced within 10 s; its study
    runs again on the new process and another session's waiting study runs after it."""
    import os
    import signal

    from tests.support.servers import wait_until

    a, b = _owner(shared, "a"), _owner(shared, "b")
    first = a.submit("count", counting_study, steps=20, pause_s=0.05)
    _stepping(a, first)
    waiting = b.submit("count", counting_study, steps=2, pause_s=0.01)
    (pid,) = shared.worker_pids()
    os.kill(pid, signal.SIGSTOP)
    t0 = time.monotonic()
    try:
        wait_until(lambda: shared.replaced, 30.0, "the stopped study process replaced")
        replaced_s = time.monotonic() - t0
    finally:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert replaced_s < 10.0, replaced_s
    assert "no heartbeat for 8 s" in shared.replaced[0]
    wait_until(lambda: any("runs again" in e.text for e in a.events if e.study_id == first), 5.0,
               "the owner told that its study runs again")
    assert _wait(a.events, "done", first)[0].result == {"steps": 20}
    assert _wait(b.events, "done", waiting)[0].result == {"steps": 2}
    assert shared.worker_pids() and pid not in shared.worker_pids()
    print(f"stopped study process replaced after {replaced_s:.1f} s")


def test_the_current_gps_period_is_a_vertical_line_and_the_axis_spans_the_periods_studied():
    from app.session.gps_study import with_mark, x_range

    t = np.array([0.02, 0.1, 0.4, 1.0, 2.0])
    multi, single = np.array([0.1, 0.12, 0.17, 0.3, 0.5]), np.array([0.1, 0.1, 0.1, 0.1, 0.1])
    x, m, s, mark = with_mark(t, (multi, single), 0.4)
    # two samples at t_sp = 0.4 s, the mark from the bottom (0) to the top (1) of its fixed scale
    assert list(x) == [0.02, 0.1, 0.4, 0.4, 0.4, 1.0, 2.0]
    assert np.isnan(mark[[0, 1, 4, 5, 6]]).all() and list(mark[2:4]) == [0.0, 1.0]
    assert np.allclose(m[2:5], 0.17) and np.allclose(s, 0.1)  # the curves pass through unchanged
    # between study periods: interpolated on the log axis
    x, m, _, mark = with_mark(t, (multi, single), 0.2)
    assert x[2] == x[3] == 0.2 and np.isclose(m[2], 0.12 + (0.17 - 0.12) * np.log(2) / np.log(4))
    assert np.isnan(with_mark(t, (multi, single), 3.0)[-1]).all()  # outside the study: no mark
    assert x_range(t) == [0.02, 2.0]  # the axis spans the periods studied, no more
    assert x_range(x) == [0.02, 2.0]  # with the mark's samples too
    lo, hi = x_range(np.array([0.4]))
    assert lo < 0.4 < hi


def test_comparisons_name_the_baseline_and_never_match_segments_across_missions(flown):
    from app.model.state import Published
    from app.session.compare import History, Snapshot, metrics_table
    from app.view.text import md_text
    from core.flight.mission import builtin_mission

    s, fam, run = flown
    snap = Snapshot.of(Published(3, s, fam, run, None))
    table = metrics_table(snap, snap)
    assert md_text("baseline #3 (paper-ramp, t_sp 0.4 s, multi-rate, paper-calibrated)") in table
    assert md_text("seg 1 RMS") in table
    helix = dataclasses.replace(s, mission=builtin_mission("paper-helix"))
    other = Snapshot.of(Published(4, helix, fam, run, None))
    across = metrics_table(snap, other)
    assert md_text("seg 1") not in across and "whole-run metrics only" in across and md_text("paper-helix") in across
    assert md_text("RMS |p_E| [m]") in across
    # history rows say what changed from the row below (an edited weight is not hidden)
    w = dataclasses.replace(s.design.weights, input_rate=tuple(2.0 * np.atleast_1d(s.design.weights.input_rate)))
    h = History()
    h.add(snap)
    h.add(Snapshot.of(Published(5, dataclasses.replace(s, design=dataclasses.replace(s.design, weights=w)), fam, run,
                                None)))
    h.add(Snapshot.of(Published(6, dataclasses.replace(s, design=dataclasses.replace(s.design, weights=w,
                                                                                      position_period=1.0)),
                                fam, run, None)))
    rows = h.table().splitlines()
    assert md_text("t_sp 0.4 -> 1 s") in rows[2], rows[2]
    assert md_text("Input-increment weight per actuator [1/rad]") in rows[3], rows[3]  # the group, all of it


def test_the_study_cache_keeps_the_newest_studies_by_their_arguments():
    """A study is found by what it depends on (the design, the periods, the seeds, the noise), not by the
    GPS period on screen; the cache holds the newest MAX_ENTRIES."""
    from app.session.gps_study import StudyCache, study_periods, study_request

    s = Settings.initial("paper-ramp")
    at = lambda **kw: dataclasses.replace(s, design=dataclasses.replace(s.design, **kw))  # noqa: E731
    cache = StudyCache()
    r = study_request(s, 3)
    assert r["periods"] == study_periods(0.02, 0.4) and r["seeds"] == 3 and r["noise_std"] == tuple(s.noise_std)
    cache.put(r, {"rows": "start"})
    # t_sp = 0.2 s is one of the sweep's periods: the same study; 0.3 s adds a period: another one
    assert cache.get(study_request(at(position_period=0.2), 3)) == {"rows": "start"}
    assert cache.get(study_request(at(position_period=0.3), 3)) is None
    assert cache.get(study_request(s, 1)) is None
    assert cache.get(study_request(dataclasses.replace(s, noise_std=tuple(2 * v for v in s.noise_std)), 3)) is None
    for k in range(StudyCache.MAX_ENTRIES):  # newer studies push the oldest out
        cache.put(study_request(dataclasses.replace(s, seed=0, noise_std=tuple((k + 2) * v for v in s.noise_std)), 3),
                  {"rows": k})
    assert cache.get(r) is None
    assert cache.get(study_request(dataclasses.replace(s, noise_std=tuple(2 * v for v in s.noise_std)), 3)) == {"rows": 0}


def _kill_the_study_process(runner) -> None:
    """kill -9 of ``runner``'s study process; within 2 s another one is alive and has beaten since the kill (it
    serves the next study; the heartbeat is CLOCK_MONOTONIC, shared by the processes)."""
    import os
    import signal

    from tests.support.servers import wait_until

    (pid,) = runner.worker_pids()
    os.kill(pid, signal.SIGKILL)
    t0 = time.monotonic()
    wait_until(lambda: (pids := runner.worker_pids()) and pid not in pids and runner._beat.value > t0, 10.0,
               "a new study process serving", lambda: f"; pids: {runner.worker_pids()}")
    replaced_s = time.monotonic() - t0
    print(f"study process killed: replaced after {replaced_s:.2f} s")
    assert replaced_s < 2.0, replaced_s


def test_a_study_process_killed_while_idle_is_replaced_and_the_next_study_succeeds(runner):
    """kill -9 of the idle study process (the OOM killer does the same): a new process is up and beating
    within 2 s, and the next study of the session runs on it (the pool was left broken before, and every
    later study failed with BrokenProcessPool)."""
    first = runner.submit("count", counting_study, steps=2, pause_s=0.01)
    assert _wait(runner.events, "done", first)[0].result == {"steps": 2}
    _kill_the_study_process(runner)
    second = runner.submit("count", counting_study, steps=3, pause_s=0.01)
    assert _wait(runner.events, "done", second)[0].result == {"steps": 3}
    assert not [e for e in runner.events if e.kind == "error"]


def test_a_study_process_killed_mid_study_fails_that_study_only(runner):
    """kill -9 of the study process while it runs: a new process is up and beating within 2 s of the kill
    (the broken pool is seen at once, not at the heartbeat timeout), that study ends with a named error,
    and the next study runs on the new process."""
    first = runner.submit("count", counting_study, steps=400, pause_s=0.05)
    _stepping(runner, first)
    _kill_the_study_process(runner)
    assert "worker process died" in _wait(runner.events, "error", first, timeout=10.0)[0].text
    second = runner.submit("count", counting_study, steps=3, pause_s=0.01)
    assert _wait(runner.events, "done", second)[0].result == {"steps": 3}
    assert [e.kind for e in runner.events if e.kind in ("done", "error", "cancelled")] == ["error", "done"]


def test_a_study_process_killed_while_idle_serves_the_next_study_of_every_session(shared):
    """kill -9 of the idle study process that three sessions share: a new one is up and beating within 2 s, and
    the next study of each session (submitted at once: two wait behind the first) runs on it, no error to any."""
    owners = [_owner(shared, x) for x in "abc"]
    _wait(owners[0].events, "done", owners[0].submit("count", counting_study, steps=1, pause_s=0.0))  # the process up
    _kill_the_study_process(shared)
    new = shared.worker_pids()
    asked = [o.submit("count", counting_study, steps=k + 2, pause_s=0.01) for k, o in enumerate(owners)]
    assert [_wait(o.events, "done", sid)[0].result for o, sid in zip(owners, asked)] == [{"steps": k} for k in (2, 3, 4)]
    assert not any(e.kind in ("error", "cancelled") for o in owners for e in o.events)
    assert shared.worker_pids() == new  # all three ran on the one replacement
