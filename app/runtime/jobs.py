"""What the background worker process runs (imported there by the process pool).

Everything numeric is a call into core. The worker keeps the last few design
families in a cache keyed by their DesignConfig, so that a mission-only change
costs one simulation. Progress goes to the dashboard through the queue given to
:func:`init_worker`.

Two shared numbers tie the worker to the dispatcher: ``newest`` (the newest
request id; a job whose id is older stops at its next check, raising
core.errors.Cancelled: every 50 ticks of a simulation and after every grid
point of a design) and ``beat`` (time.monotonic() written by a heartbeat
thread every HEARTBEAT_S; a stopped or hung process stops writing it, and the
dispatcher replaces it).
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

from app.model.suite_edit import twin_of
from core.errors import Cancelled, MRTrackError

if TYPE_CHECKING:  # core's numerics load in the worker only (init_worker), not where a Job is made
    import ctypes
    from multiprocessing.queues import Queue

    import numpy as np

    from core.flight.mission import Mission
    from core.flight.simulate import SimResult, SimSettings
    from core.multirate.sampling import Schedule
    from core.rotorcraft.family import DesignConfig, DesignFamily

_queue: Queue[tuple[int, float, str]] | None = None
_newest: ctypes.c_longlong | None = None  # multiprocessing RawValue("q"): the newest request id
_beat: ctypes.c_double | None = None  # multiprocessing RawValue("d"): the worker's last heartbeat (time.monotonic())
HEARTBEAT_S = 0.2
#: the job id of the warm-up's reports on the progress queue (app.runtime.warm.WarmReport as JSON): no job's
WARM_JOB = -2
_families: OrderedDict[DesignConfig, DesignFamily] = OrderedDict()
#: families kept in this process (about 3 MB each at the paper's size): the pair on screen, the four GPS
#: steps and the two weight steps with their twins designed ahead (app.runtime.worker); older ones reload
#: from core's disk cache (about 20 ms)
_CACHE = 12
#: flights by (design, mission, settings): a position-period change redesigns the multi-rate family only, and
#: the single-rate flight, the same to the bit (seeded noise), is not flown again
_runs: OrderedDict[tuple[DesignConfig, Mission, SimSettings], SimResult] = OrderedDict()
#: flights kept: at most _RUN_CACHE (the pair on screen and the twelve flown ahead, app.runtime.worker; about
#: 1 MB each for the 60 s paper-ramp) and at most _RUN_CACHE_BYTES of arrays, the oldest dropped first but
#: never those of the job that just flew (the longest mission's pair is some 140 MB)
_RUN_CACHE = 16
_RUN_CACHE_BYTES = 128 * 2**20
#: a design made ahead is flown ahead only on a mission of at most this many ticks (about 7 MB a flight)
FLY_AHEAD_MAX_TICKS = 20_000
_second: ThreadPoolExecutor | None = None  # the thread of a job's second flight (:func:`_flights`)


def _heartbeat() -> None:
    while True:
        assert _beat is not None  # set by start_heartbeat before it starts this thread
        _beat.value = time.monotonic()
        time.sleep(HEARTBEAT_S)


def start_heartbeat(beat: ctypes.c_double) -> None:
    """Write time.monotonic() to ``beat`` every HEARTBEAT_S from a daemon thread of this process (the
    design workers' and the study worker's watchdogs read it; CLOCK_MONOTONIC is system-wide)."""
    global _beat
    _beat = beat
    threading.Thread(target=_heartbeat, name="mrtrack-heartbeat", daemon=True).start()


def init_worker(queue: Queue[tuple[int, float, str]], newest: ctypes.c_longlong | None = None,
                beat: ctypes.c_double | None = None, run_cache_bytes: int | None = None) -> None:
    """Pool initializer: keep the progress queue and the shared numbers, start the heartbeat,
    import core and run app.runtime.warm.warm_up() ahead of the first job (the heartbeat beats meanwhile).
    ``run_cache_bytes``: the bound of the flights kept (the server's memory budget), else _RUN_CACHE_BYTES.

    The worker ignores Ctrl-C: the dashboard shuts it down (a terminal sends SIGINT to the
    whole process group)."""
    import signal

    global _queue, _newest, _RUN_CACHE_BYTES
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _queue, _newest = queue, newest
    if run_cache_bytes is not None:
        _RUN_CACHE_BYTES = int(run_cache_bytes)
    if beat is not None:
        start_heartbeat(beat)
    from app.runtime.warm import STEPS, WarmReport, warm_up

    def report(r: WarmReport) -> None:  # the warm-up's steps, to the dispatcher: a first run's progress line (app.runtime.warm)
        if _queue is not None:
            try:
                _queue.put_nowait((WARM_JOB, time.monotonic(), r.to_json()))
            except Exception:  # noqa: BLE001 - a full or closed queue must never fail the warm-up
                pass

    try:  # compile the hot path, or load it from the numba cache (about 1 s), before the first flight needs it
        warm_up(report)
    except Exception:  # noqa: BLE001 - a failed warm-up must not break the pool: the first job reports the cause
        now = time.monotonic()
        report(WarmReport(len(STEPS), (), now, now, False, finished=True))  # no progress line stays behind


def ping() -> int:
    """A no-op job, to start the process before the first request."""
    import os

    return os.getpid()


def cancelled(job_id: int) -> bool:
    """True when a request newer than ``job_id`` has arrived (the job's work is stale)."""
    return _newest is not None and _newest.value > job_id


def _check_cancel(job_id: int) -> None:
    if cancelled(job_id):
        raise Cancelled(f"job {job_id} cancelled: a newer request arrived")


def _progress(job_id: int, fraction: float, text: str) -> None:
    if _queue is not None:
        try:
            _queue.put_nowait((job_id, float(fraction), str(text)))
        except Exception:  # a full or closed queue must never fail a design
            pass


@dataclass(frozen=True)
class Job:
    job_id: int
    design: DesignConfig
    mission: Mission
    sim: SimSettings  # the noise switch, seed and levels of the session
    single_rate_design: DesignConfig | None  # the comparison run's, or None
    send_family: bool  # the dashboard does not hold this family yet


@dataclass(frozen=True)
class FamilySummary:
    """What the dashboard's process shows of a design family: core.rotorcraft.design.DesignFamily without
    its controllers and fit, which only the worker flies. Those were 2.4 of the 2.4 MB of the paper-ramp
    family, and a 5 MB job result took 28 ms through the process pool's pipe on the 2-core machine."""

    config: DesignConfig
    alphas: np.ndarray  # [rad]
    trims: tuple
    norms: np.ndarray
    reports: tuple[str, ...]
    design_s: float = 0.0
    residuals: tuple[dict, ...] = ()

    @classmethod
    def of(cls, fam: DesignFamily) -> FamilySummary:
        return cls(fam.config, fam.alphas, fam.trims, fam.norms, fam.reports, fam.design_s, fam.residuals)

    @property
    def schedule(self) -> Schedule:
        return self.config.schedule

    @property
    def alpha_range(self) -> tuple[float, float]:
        return float(self.alphas.min()), float(self.alphas.max())


@dataclass
class JobResult:
    job_id: int
    design: DesignConfig
    family: FamilySummary | None
    run: SimResult
    single_run: SimResult | None
    designed: bool
    design_s: float
    simulate_s: float
    flown: int = 0  # flights flown for this request (0: each was made before, by an earlier job or ahead)


def _family(job_id: int, config: DesignConfig, lo: float, hi: float) -> tuple[DesignFamily, bool]:
    """The design family for ``config`` (cached here, and on disk by core); True when designed now (not
    taken from either cache)."""
    from core.fleet.registry import vehicle_of
    from core.rotorcraft.design import cached_family

    if config in _families:
        _families.move_to_end(config)
        return _families[config], False
    def progress(f: float, s: str) -> None:
        _check_cancel(job_id)  # after each grid point: a stale design stops here
        _progress(job_id, lo + (hi - lo) * f, s)

    vehicle = vehicle_of(config)
    fam = cached_family(config) if vehicle.name == "xcell60" else None  # the helicopter's families also on disk
    designed = fam is None
    if fam is None:
        fam = vehicle.family(config, progress)
    _families[config] = fam
    while len(_families) > _CACHE:
        _families.popitem(last=False)
    return fam, designed


def _flights(wanted: list[tuple[DesignConfig, DesignFamily]], mission: Mission, sim: SimSettings,
             cancel: Callable[[], bool]) -> list[SimResult]:
    """core.flight.simulate.simulate of each (config, family) of ``wanted`` on ``mission``, in order.

    A flight flown before in this worker (same design, mission and settings) is reused. Two new
    flights (the multi-rate and the single-rate run after a mission change) are flown at once, the
    second on a thread: the compiled flight loop releases the GIL (core.flight.simulate).
    """
    from core.flight.simulate import simulate

    global _second
    out = [_runs.get((config, mission, sim)) for config, _fam in wanted]
    todo = [i for i, run in enumerate(out) if run is None]
    fly = lambda i: simulate(wanted[i][1], mission, sim, cancel=cancel)  # noqa: E731
    if len(todo) == 2:
        if _second is None:
            _second = ThreadPoolExecutor(max_workers=1, thread_name_prefix="mrtrack-flight")
        other = _second.submit(fly, todo[1])
        try:
            out[todo[0]] = fly(todo[0])
        finally:
            out[todo[1]] = other.result()  # waited for also when the first failed: no flight outlives its job
    elif todo:
        out[todo[0]] = fly(todo[0])
    done: list[SimResult] = []
    for (config, _fam), run in zip(wanted, out):
        assert run is not None  # flown above, or taken from _runs
        key = (config, mission, sim)
        _runs[key] = run
        _runs.move_to_end(key)
        done.append(run)
    just = len({(config, mission, sim) for config, _fam in wanted})  # the flights of this job, at the warm end
    while len(_runs) > _RUN_CACHE or (len(_runs) > just and _runs_bytes() > _RUN_CACHE_BYTES):
        _runs.popitem(last=False)
    return done


def _runs_bytes() -> int:
    """The bytes the flights kept in :data:`_runs` hold: a flight that ended early keeps views of its
    whole-mission buffers, so each array's base is counted (once)."""
    import numpy as np

    bases: dict[int, int] = {}
    for run in _runs.values():
        for name in run.ARRAYS:
            a = getattr(run, name)
            while isinstance(a.base, np.ndarray):
                a = a.base
            bases[id(a)] = a.nbytes
    return sum(bases.values())


def run_job(job: Job) -> JobResult:
    """Design (only when ``job.design`` is not cached), check the mission against it, fly it."""
    t0 = time.perf_counter()
    share = 0.6 if job.single_rate_design is None else 0.3
    fam, designed = _family(job.job_id, job.design, 0.0, share)
    job.mission.check_alpha_range(*fam.alpha_range)
    single_fam = None
    if job.single_rate_design is not None:
        single_fam, d2 = _family(job.job_id, job.single_rate_design, share, 0.6)
        designed = designed or d2
    t1 = time.perf_counter()
    _progress(job.job_id, 0.65, "simulating")
    sim = job.sim
    cancel = lambda: cancelled(job.job_id)  # noqa: E731
    wanted = [(job.design, fam)]
    if single_fam is not None:
        assert job.single_rate_design is not None  # single_fam is its family
        wanted.append((job.single_rate_design, single_fam))
    flown = len({config for config, _fam in wanted if (config, job.mission, sim) not in _runs})
    flights = _flights(wanted, job.mission, sim, cancel)
    run, single = flights[0], (flights[1] if len(flights) > 1 else None)
    t2 = time.perf_counter()
    _progress(job.job_id, 1.0, "done")
    return JobResult(job.job_id, job.design, FamilySummary.of(fam) if (designed or job.send_family) else None, run,
                     single, designed, t1 - t0, t2 - t1, flown)


def design_ahead(config: DesignConfig, after: int = -1, flight: tuple[Mission, SimSettings] | None = None) -> FamilySummary:
    """Design ``config``'s family (or take it from the caches) before any request asks for it: the
    dispatcher's idle-time design of a slider step away (app.model.neighbours). ``flight``: (mission,
    SimSettings) of the session, flown with it into the flight cache too, unless the mission
    leaves the family's flight-path range (then the request will say so) or is longer than
    FLY_AHEAD_MAX_TICKS. Stops (Cancelled) after any grid point, or inside the flight, when a request
    newer than ``after`` arrives."""
    fam, _ = _family(after, config, 0.0, 1.0)
    if flight is None:
        return FamilySummary.of(fam)
    mission, sim = flight
    try:
        mission.check_alpha_range(*fam.alpha_range)
    except MRTrackError:
        return FamilySummary.of(fam)
    if mission.duration / config.base_period <= FLY_AHEAD_MAX_TICKS:
        _flights([(config, fam)], mission, sim, lambda: cancelled(after))
    return FamilySummary.of(fam)


def run_analysis(config: DesignConfig, periods: tuple[float, ...], after: int = -1) -> dict[str, Any]:
    """The slower analyses of a design: the dense multiplier check over alpha and Table 1.
    Stops (Cancelled) between its steps when a request newer than ``after`` arrives."""
    from core.fleet.registry import vehicle_of

    vehicle = vehicle_of(config)
    fam, _ = _family(after, config, 0.0, 0.5)
    _check_cancel(after)
    _progress(-1, 0.5, "dense multiplier check")
    # cancelled between its frozen alphas: the check takes about half a second, a request must not wait for it
    alphas, radii = vehicle.dense_check(fam, progress=lambda _f, _s: _check_cancel(after))
    _check_cancel(after)
    _progress(-1, 0.7, "margins at level flight")
    twin = _family(after, twin_of(config), 0.7, 0.8)[0]
    margins = level_margins(vehicle, fam, twin)
    _check_cancel(after)
    responses = level_responses(vehicle, fam, twin)
    _check_cancel(after)
    _progress(-1, 0.9, "Table 1 sweep")
    sweep = vehicle.table1(config, periods)
    return {"dense": (alphas, radii), "table1": (sweep.periods, sweep.norms), "table1_errors": sweep.errors,
            "margins": margins, "responses": responses}


#: the frequencies of the Analysis tab's loop responses
RESPONSE_POINTS = 80


def level_responses(vehicle: Any, fam: Any, twin: Any) -> dict[str, Any]:
    """The frozen loops' frequency responses at level flight (core.multirate.grid_margins.frozen_responses),
    multi-rate and single-rate on one grid up to the multi-rate period's Nyquist frequency, broken at all plant
    inputs: the largest singular values of the return ratio, of S and of T (the output side is left to the
    library: a fifty times larger lifted loop)."""
    import numpy as np

    from core.multirate.grid_margins import frozen_responses
    from core.periodic.responses import frequency_grid

    lo, hi = fam.alpha_range
    alpha = float(np.clip(0.0, lo, hi))
    omegas = frequency_grid(fam.schedule.h, fam.config.base_period, RESPONSE_POINTS)
    out: dict[str, Any] = {"alpha": alpha, "omega": omegas}
    for key, f in (("multi", fam), ("single", twin)):
        r = frozen_responses(f, vehicle.linearize, alpha, omegas, sides=("input",))["input"]
        out[key] = {"sigma_max": r["sigma"][:, 0], "S_max": r["S_max"], "T_max": r["T_max"]}
    return out


def level_margins(vehicle: Any, fam: Any, twin: Any) -> dict[str, Any]:
    """The plant inputs' margins (core.periodic.margins: gain [lower, upper], delay [ticks, s], disk alpha) of the
    multi-rate family ``fam`` and its single-rate ``twin`` at level flight (gamma = 0, or the grid's nearest
    angle), each with its interpolated controller, and the disk margin of all inputs at once."""
    import numpy as np

    lo, hi = fam.alpha_range
    alpha = float(np.clip(0.0, lo, hi))
    out: dict[str, Any] = {"alpha": alpha}
    for key, f in (("multi", fam), ("single", twin)):
        loop = vehicle.margins(f, alphas=[alpha], sensors=False, phases=False).loops[0]
        out[key] = [{"name": c.name, "gain": [float(c.gain[0]), float(c.gain[1])], "delay_ticks": float(c.delay_ticks),
                     "delay_s": float(c.delay_s), "disk": float(c.disk)} for c in loop.inputs]
        out[f"{key}_input_disk"] = float(loop.input_disk)
    return out
