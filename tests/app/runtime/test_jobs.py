"""The worker's jobs (app.runtime.jobs) reuse a flight flown before, and only that one; two new flights fly at once."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app.model.state import Settings
from app.runtime import jobs
from core.flight.simulate import SimSettings, simulate
from core.rotorcraft.design import design_family


def test_a_redesign_of_the_multi_rate_run_does_not_fly_the_unchanged_single_rate_run_again():
    """A position-period change keeps the single-rate flight (the same object); a mission change flies both,
    concurrently, and each is the flight core.flight.simulate.simulate flies alone."""
    s = Settings.initial()
    short = dataclasses.replace(s.mission, name="short", segments=(s.mission.segments[0],))
    single = s.design.single_rate()
    job = lambda i, design, mission: jobs.Job(i, design, mission, s.sim, single,  # noqa: E731
                                              send_family=True)
    first = jobs.run_job(job(1, s.design, short))
    other = dataclasses.replace(s.design, position_period=s.design.position_period / 2)
    second = jobs.run_job(job(2, other, short))
    assert second.single_run is first.single_run  # the same flight: same design, mission and settings
    assert second.run is not first.run and not np.array_equal(second.run.x, first.run.x)
    # and it is the flight core flies for it
    fresh = simulate(design_family(single), short, SimSettings(noise=False, seed=0, noise_std=s.noise_std))
    assert np.array_equal(fresh.x, second.single_run.x) and np.array_equal(fresh.u, second.single_run.u)
    # another mission is flown anew
    moved = dataclasses.replace(short, start_position=(5.0, 0.0, 0.0))
    third = jobs.run_job(job(3, other, moved))  # both flights new: flown at once, the second on a thread
    assert third.single_run is not first.single_run
    assert not np.array_equal(third.single_run.p_ref, first.single_run.p_ref)
    sim = SimSettings(noise=False, seed=0, noise_std=s.noise_std)
    for got, fam in ((third.run, design_family(other)), (third.single_run, design_family(single))):
        ref = simulate(fam, moved, sim)  # the same flight flown alone
        assert got.status == ref.status == "ok"
        assert np.array_equal(got.x, ref.x) and np.array_equal(got.u, ref.u)


def test_a_job_sends_the_family_without_its_controllers_and_the_dashboard_reads_what_it_needs():
    """The result sent to the dashboard's process holds the family's grid, norms, trims and Theorem III.3
    reports (what the status line, the analysis tab and the metrics read), not the controllers and fit
    that only the worker flies: the pickled result is smaller by those."""
    import pickle

    from app.model.state import Published
    from app.session.compare import Snapshot, level_norm

    s = Settings.initial()
    res = jobs.run_job(jobs.Job(1, s.design, s.mission, s.sim, None, send_family=True))
    fam = design_family(s.design)  # the same family (the disk cache)
    summary = res.family
    assert isinstance(summary, jobs.FamilySummary) and not hasattr(summary, "controllers")
    assert np.array_equal(summary.alphas, fam.alphas) and np.array_equal(summary.norms, fam.norms)
    assert summary.reports == fam.reports and summary.alpha_range == fam.alpha_range
    assert summary.trims[0].params.u_max == fam.trims[0].params.u_max
    snap = Snapshot.of(Published(1, s, summary, res.run, None))
    assert snap.h2_norm == level_norm(fam)
    sent = len(pickle.dumps(summary, protocol=pickle.HIGHEST_PROTOCOL))
    assert sent < 0.05 * len(pickle.dumps(fam, protocol=pickle.HIGHEST_PROTOCOL))


def test_a_design_made_ahead_is_flown_ahead_on_the_sessions_mission_and_the_step_reuses_both():
    """jobs.design_ahead with the session's flight designs the family and flies it into the flight cache:
    the request for that design then takes the same family and the same flight (the same objects), and the
    flight is the one core flies for it. A mission outside the family's flight-path range is not flown
    (the request names it), and the design is still made."""
    s = Settings.initial()
    short = dataclasses.replace(s.mission, name="ahead", segments=(s.mission.segments[0],))
    step = dataclasses.replace(s.design, position_period=round(s.design.position_period + s.design.base_period, 12))
    summary = jobs.design_ahead(step, -1, (short, s.sim))
    assert np.array_equal(summary.norms, design_family(step).norms)
    sim = SimSettings(noise=False, seed=0, noise_std=s.noise_std)
    ahead = jobs._runs[(step, short, sim)]
    res = jobs.run_job(jobs.Job(7, step, short, s.sim, None, send_family=False))
    assert not res.designed and res.run is ahead  # designed and flown before it was asked for
    ref = simulate(design_family(step), short, sim)
    assert np.array_equal(ref.x, res.run.x) and np.array_equal(ref.u, res.run.u)
    steep = dataclasses.replace(short, name="steep", segments=(dataclasses.replace(
        short.segments[0], gamma=np.deg2rad(80.0)),))
    jobs.design_ahead(step, -1, (steep, s.sim))  # no error: nobody asked for it
    assert (step, steep, sim) not in jobs._runs


def test_the_flight_cache_is_bounded_in_bytes_and_keeps_the_flights_just_flown(monkeypatch):
    """Past _RUN_CACHE_BYTES the oldest flights go, never those of the job that just flew; a design made
    ahead on a mission longer than FLY_AHEAD_MAX_TICKS is designed but not flown."""
    s = Settings.initial()
    short = dataclasses.replace(s.mission, name="bytes", segments=(s.mission.segments[0],))
    single = s.design.single_rate()
    jobs._runs.clear()
    first = jobs.run_job(jobs.Job(1, s.design, short, s.sim, single, send_family=True))
    size = lambda run: sum(getattr(run, a).nbytes for a in run.ARRAYS)  # noqa: E731  (no views: a whole flight)
    a, b = size(first.run), size(first.single_run)
    assert jobs._runs_bytes() == a + b
    # room for the next pair and the older single-rate flight, not for the older multi-rate one too
    monkeypatch.setattr(jobs, "_RUN_CACHE_BYTES", a + 2 * b + 1)
    moved = dataclasses.replace(short, start_position=(3.0, 0.0, 0.0))  # the same sizes
    second = jobs.run_job(jobs.Job(2, s.design, moved, s.sim, single, send_family=True))
    sim = SimSettings(noise=False, seed=0, noise_std=s.noise_std)
    assert list(jobs._runs) == [(single, short, sim), (s.design, moved, sim), (single, moved, sim)]  # the oldest went
    assert jobs._runs[(s.design, moved, sim)] is second.run and jobs._runs_bytes() == a + 2 * b
    monkeypatch.setattr(jobs, "_RUN_CACHE_BYTES", a // 2)  # not even one: the job's own pair stays
    third = jobs.run_job(jobs.Job(3, s.design, short, s.sim, single, send_family=True))
    assert list(jobs._runs.values()) == [third.run, third.single_run]
    step = dataclasses.replace(s.design, position_period=round(s.design.position_period + s.design.base_period, 12))
    monkeypatch.setattr(jobs, "FLY_AHEAD_MAX_TICKS", int(short.duration / step.base_period) - 1)
    jobs.design_ahead(step, -1, (short, s.sim))
    assert (step, short, sim) not in jobs._runs and step in jobs._families


def test_a_flight_that_ended_early_counts_the_buffers_it_keeps():
    """A run that stopped before the mission's end holds views of its whole-mission arrays: the flight
    cache counts their bases."""
    from types import SimpleNamespace

    from core.flight.simulate import SimResult

    whole = {name: np.zeros((1000, 4)) for name in SimResult.ARRAYS}
    early = SimpleNamespace(ARRAYS=SimResult.ARRAYS, **{name: arr[:10] for name, arr in whole.items()})
    saved = dict(jobs._runs)
    try:
        jobs._runs.clear()
        jobs._runs["early"] = early
        assert jobs._runs_bytes() == sum(arr.nbytes for arr in whole.values())
        jobs._runs["again"] = early  # the same buffers once
        assert jobs._runs_bytes() == sum(arr.nbytes for arr in whole.values())
    finally:
        jobs._runs.clear()
        jobs._runs.update(saved)


def test_the_docs_state_the_flight_ahead_limit_the_code_enforces():
    from tests.support.paths import ROOT

    page = (ROOT / "docs" / "dashboard.md").read_text()
    assert f"longer than {jobs.FLY_AHEAD_MAX_TICKS:,} ticks" in " ".join(page.split())


def test_the_analysis_gives_way_inside_the_dense_check(monkeypatch):
    """A request arriving while the dense multiplier check runs stops it at the next frozen alpha
    (Cancelled), not after all 201 (about half a second)."""
    from types import SimpleNamespace

    import core.rotorcraft.design as dsg
    from core.errors import Cancelled

    s = Settings.initial()
    newest = SimpleNamespace(value=0)
    loops = []
    real = dsg._frozen_loop

    def counted(*args):
        loops.append(1)
        if len(loops) == 5:
            newest.value = 10**9  # a newer request arrives after the fifth frozen alpha
        return real(*args)

    monkeypatch.setattr(jobs, "_newest", newest)
    monkeypatch.setattr(dsg, "_frozen_loop", counted)
    with pytest.raises(Cancelled):
        jobs.run_analysis(s.design, (0.02, 0.4), after=1)
    assert len(loops) == 5
