"""The warm-up's progress line (app.runtime.warm): what a first run compiles and how far it is, from its
inputs; the estimate from what is left of the last cold compile's recorded steps; the report a real
warm-up gives at each step, and what it records."""

from __future__ import annotations

import json

import pytest

from app.runtime import warm
from app.runtime.warm import STEPS, WarmReport, WarmUps, estimate_s, warm_text


def test_the_text_says_what_it_compiles_that_it_is_once_and_how_far():
    assert (warm_text("compiling the flight loop", 12.3, 2, 4, 18.4)
            == "compiling the flight loop, first run only: 12 s of about 18 (step 3 of 4)")
    # no record to estimate from (the first run on this machine): the seconds and the step
    assert (warm_text("compiling the flight loop", 3.0, 0, 4, None)
            == "compiling the flight loop, first run only: 3 s (step 1 of 4)")
    # an estimate that the run outlasts is never shown below the seconds so far
    assert warm_text("x", 25.2, 3, 4, 20.0).endswith(": 25 s of about 25 (step 4 of 4)")


def test_the_estimate_is_computed_from_what_is_left_of_the_recorded_steps():
    record = (6.0, 3.0, 8.0, 1.0)
    assert estimate_s(record, (), 0.0) == pytest.approx(18.0)
    # two steps done in their own time, the third 2 s in of its recorded 8: 5 + 4 + 2 + (8 - 2) + 1
    assert estimate_s(record, (5.0, 4.0), 2.0) == pytest.approx(18.0)
    # a step running past its record adds its overrun, no more
    assert estimate_s(record, (6.0, 3.0), 11.0) == pytest.approx(6 + 3 + 11 + 1)
    assert estimate_s(None, (), 1.0) is None and estimate_s((1.0, 2.0), (), 1.0) is None  # none, or of other steps


def test_a_report_gives_the_line_at_any_moment_and_nothing_when_no_first_run_is_under_way():
    r = WarmReport(2, (6.0, 3.0), started=100.0, step_started=109.0, first_run=True, record=(6.0, 3.0, 8.0, 1.0))
    assert r.text(now=112.0) == f"{STEPS[2]}, first run only: 12 s of about 18 (step 3 of 4)"
    assert WarmReport.from_json(r.to_json()) == r
    assert WarmReport(2, (6.0, 3.0), 100.0, 109.0, first_run=False).text(112.0) == ""  # loading, not compiling
    assert WarmReport(4, (1.0,) * 4, 100.0, 104.0, True, finished=True).text(105.0) == ""
    ups = WarmUps()
    ups.report(0, WarmReport(3, (1.0,) * 3, 100.0, 103.0, True).to_json())
    ups.report(1, r.to_json())
    assert ups.text(now=112.0) == r.text(now=112.0)  # the least advanced worker's
    ups.report(1, None)  # that worker replaced
    assert STEPS[3] in ups.text(now=112.0)
    ups.report(0, WarmReport(4, (1.0,) * 4, 100.0, 104.0, True, finished=True).to_json())
    assert ups.text(now=112.0) == ""
    ups.report(0, "not json")  # a garbled message changes nothing
    assert ups.text() == ""


def test_the_record_of_the_last_cold_compile_is_read_from_the_cache_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("MRTRACK_CACHE", str(tmp_path))
    assert warm.recorded_steps() is None
    (tmp_path / warm.TIMES_FILE).write_text(json.dumps({"steps_s": [6.0, 3.0, 8.0, 1.0], "seconds": 18.0}))
    assert warm.recorded_steps() == (6.0, 3.0, 8.0, 1.0)
    (tmp_path / warm.TIMES_FILE).write_text(json.dumps({"steps_s": [6.0, 3.0]}))
    assert warm.recorded_steps() is None  # a record of other steps is no record


def test_a_warm_up_reports_every_step_in_order_and_marks_the_kernels_compiled():
    reports: list[WarmReport] = []
    seconds = warm.warm_up(reports.append)
    assert [r.step for r in reports] == list(range(len(STEPS) + 1)) and reports[-1].finished
    assert len(reports[-1].done_s) == len(STEPS) and sum(reports[-1].done_s) == pytest.approx(seconds, abs=0.05)
    assert all(r.started == reports[0].started for r in reports)
    assert not warm.first_run()  # marked in the numba folder of these sources
    again: list[WarmReport] = []
    warm.warm_up(again.append)
    assert not again[0].first_run and all(r.text() == "" for r in again)  # a later start shows no progress line
