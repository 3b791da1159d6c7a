"""One place for what the worker lanes (app.runtime.worker) and the study runner (app.runtime.study_runner) do to their
single-process pools beyond concurrent.futures' public API: list the pool's processes, kill them
(a stuck or stopped design), or stop them with a grace period.

concurrent.futures gives no public handle on a ProcessPoolExecutor's processes; ``_processes`` is
read here only, so that a change in Python's private API is mended in one function."""

from __future__ import annotations

import concurrent.futures as cf

__all__ = ["processes", "live_pids", "kill", "stop"]


def processes(pool: cf.ProcessPoolExecutor | None) -> list:
    """The pool's worker processes (multiprocessing.Process), or none."""
    return list((getattr(pool, "_processes", None) or {}).values())


def live_pids(pool: cf.ProcessPoolExecutor | None) -> list[int]:
    """The pids of the pool's processes that are alive."""
    return [p.pid for p in processes(pool) if p.is_alive()]


def kill(pool: cf.ProcessPoolExecutor, join_s: float = 5.0) -> None:
    """SIGKILL every process of ``pool`` (a stopped process ends too), then shut it down without waiting
    for its futures (cancelled) and join each process for up to ``join_s`` seconds."""
    procs = processes(pool)
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError):
            pass
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.join(join_s)


def stop(pool: cf.ProcessPoolExecutor, grace_s: float = 2.0) -> None:
    """Shut ``pool`` down without waiting for a running job; a process still alive after ``grace_s``
    seconds is terminated (SIGTERM) and joined for as long again."""
    procs = processes(pool)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.join(grace_s)
        if p.is_alive():
            p.terminate()
            p.join(grace_s)
