"""What the background worker process runs (imported there by the process pool).

Everything numeric is a call into core. The worker keeps the last few design
families in a cache keyed by their DesignConfig, so that a mission-only change
costs one simulation. Progress goes to the dashboard through the queue given to
:func:`init_worker`.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

_queue = None
_families: "OrderedDict[Any, tuple[Any, Any]]" = OrderedDict()
_CACHE = 6


def init_worker(queue) -> None:
    """Pool initializer: keep the progress queue and import core ahead of the first job."""
    global _queue
    _queue = queue
    import core.rotorcraft.design  # noqa: F401
    import core.simulate  # noqa: F401


def ping() -> int:
    """A no-op job, to start the process before the first request."""
    import os

    return os.getpid()


def _progress(job_id: int, fraction: float, text: str) -> None:
    if _queue is not None:
        try:
            _queue.put_nowait((job_id, float(fraction), str(text)))
        except Exception:  # a full or closed queue must never fail a design
            pass


@dataclass(frozen=True)
class Job:
    job_id: int
    design: Any  # DesignConfig
    mission: Any  # Mission
    noise: bool
    seed: int
    single_rate_design: Any | None  # DesignConfig of the comparison run, or None
    send_family: bool  # the dashboard does not hold this family yet


@dataclass
class JobResult:
    job_id: int
    design: Any
    family: Any | None
    dense: tuple[Any, Any] | None
    run: Any
    single_run: Any | None
    single_family: Any | None
    designed: bool
    design_s: float
    simulate_s: float


def _family(job_id: int, config: Any, lo: float, hi: float) -> tuple[Any, Any, bool]:
    """The design family for ``config`` (cached) and its dense multiplier check; True when designed now."""
    from core.rotorcraft.design import dense_check, design_family

    if config in _families:
        _families.move_to_end(config)
        return (*_families[config], False)
    fam = design_family(config, progress=lambda f, s: _progress(job_id, lo + (hi - lo) * f, s))
    dense = dense_check(fam)
    _families[config] = (fam, dense)
    while len(_families) > _CACHE:
        _families.popitem(last=False)
    return fam, dense, True


def run_job(job: Job) -> JobResult:
    """Design (only when ``job.design`` is not cached), check the mission against it, fly it."""
    from core.simulate import simulate

    t0 = time.perf_counter()
    share = 0.8 if job.single_rate_design is None else 0.4
    fam, dense, designed = _family(job.job_id, job.design, 0.0, share)
    job.mission.check_alpha_range(*fam.alpha_range)
    single_fam = None
    if job.single_rate_design is not None:
        single_fam, _, d2 = _family(job.job_id, job.single_rate_design, share, 0.8)
        designed = designed or d2
    t1 = time.perf_counter()
    _progress(job.job_id, 0.85, "simulating")
    run = simulate(fam, job.mission, noise=job.noise, seed=job.seed)
    single = None
    if single_fam is not None:
        single = simulate(single_fam, job.mission, noise=job.noise, seed=job.seed)
    t2 = time.perf_counter()
    _progress(job.job_id, 1.0, "done")
    return JobResult(
        job.job_id, job.design, fam if (designed or job.send_family) else None, dense, run, single,
        None, designed, t1 - t0, t2 - t1,
    )


def run_table1(config: Any, periods: tuple[float, ...]) -> tuple[Any, Any]:
    """H2 norm against the position sampling period (paper Table 1) for ``config``."""
    from core.rotorcraft.design import table1

    return table1(config, periods)
