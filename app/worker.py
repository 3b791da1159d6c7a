"""The one background worker: a single-process pool fed by a dispatcher thread.

The dispatcher waits for a new request in :class:`app.state.AppState`, takes
the newest one (the ones in between are dropped), sends one job to the
process, relays its progress, and hands the result to ``publish`` only if no
newer request arrived meanwhile (a stale result only fills the family cache).
A failure is reported through ``on_error`` and leaves the published result
alone. When idle, it runs the slower analyses of the published design (the
dense multiplier check and Table 1) and hands them to ``on_analysis``.

Bounds (docs/security.md): a newer request cancels the running job inside its
loop (the shared ``newest`` id, see app.jobs); a job running longer than
``job_timeout_s`` is stopped by replacing the worker process, with an error
naming the limit; a worker whose heartbeat stops for ``heartbeat_timeout_s``
(stopped, hung outside Python) is replaced with a notification and the
request is run again on the new one.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import queue as queue_mod
import threading
import time
import traceback
from collections import OrderedDict
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable

from app import jobs
from app.state import AppState, Published, Settings
from core.errors import Cancelled, MRTrackError

TABLE1_TICKS = (1, 2, 5, 10, 20)  # position period in base ticks (paper Table 1: 0.02 ... 0.4 s)
IDLE_S = 0.5  # wait this long without a new request before the analyses
#: wall-clock limit of one job: a 30 min mission with its single-rate twin takes about 20 s
JOB_TIMEOUT_S = 120.0
#: a worker silent this long is replaced (it beats every 0.2 s while alive, even mid-computation)
HEARTBEAT_TIMEOUT_S = 10.0
#: a new worker may take this long to import core before its first heartbeat
STARTUP_S = 60.0


class JobTimeout(MRTrackError):
    """A job ran past the wall-clock limit and its worker was replaced."""


class Dispatcher:
    def __init__(
        self,
        state: AppState,
        publish: Callable[[Published], None],
        on_error: Callable[[str], None],
        on_progress: Callable[[bool, float, str], None],
        on_analysis: Callable[[Any, dict], None],
        job_timeout_s: float = JOB_TIMEOUT_S,
        heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
        on_refused: Callable[[int], None] | None = None,
    ) -> None:
        self.job_timeout_s = float(job_timeout_s)
        self.heartbeat_timeout_s = float(heartbeat_timeout_s)
        self.cancelled: list[int] = []  # ids of jobs stopped by a newer request (for tests and the log)
        self.replaced: list[str] = []  # why a worker was replaced
        self.state = state
        self.publish = publish
        self.on_error = on_error
        self.on_progress = on_progress
        self.on_analysis = on_analysis
        self.on_refused = on_refused  # called with the id of a newest request that failed (after on_error)
        self._ctx = mp.get_context("spawn")
        self._newest = self._ctx.RawValue("q", 0)
        self._pool = self._new_pool()
        self._families: "OrderedDict[Any, Any]" = OrderedDict()
        self._analysis: dict[Any, dict | None] = {}
        self._handled = 0
        self._thread = threading.Thread(target=self._loop, name="mrtrack-dispatcher", daemon=True)

    # -- lifecycle -------------------------------------------------------------------
    def _new_pool(self) -> cf.ProcessPoolExecutor:
        # a fresh queue and heartbeat per process: a killed worker may leave a half-written message
        self._queue = self._ctx.Queue()
        self._beat = self._ctx.RawValue("d", 0.0)
        self._pool_started = time.monotonic()
        pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=self._ctx, initializer=jobs.init_worker,
                                      initargs=(self._queue, self._newest, self._beat))
        pool.submit(jobs.ping)  # start the process (and import core) now, not at the first request
        return pool

    def _worker_silent(self, now: float) -> bool:
        last = self._beat.value
        if last == 0.0:
            return now - self._pool_started > STARTUP_S
        return now - last > self.heartbeat_timeout_s

    def _replace_worker(self, why: str) -> None:
        """Kill the worker process (also when stopped: SIGKILL ends a stopped process) and start another."""
        self.replaced.append(why)
        procs = list(getattr(self._pool, "_processes", {}).values())
        for p in procs:
            try:
                p.kill()
            except (OSError, ValueError):
                pass
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.join(5.0)
        old = self._queue
        self._pool = self._new_pool()
        try:
            old.close()
            old.cancel_join_thread()
        except (OSError, ValueError):
            pass

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        with self.state.cond:
            self.state.stopping = True
            self.state.cond.notify_all()
        self._thread.join(timeout)
        procs = list(getattr(self._pool, "_processes", {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:  # a design still running is not waited for
            p.join(2.0)
            if p.is_alive():
                p.terminate()
                p.join(2.0)
        self._queue.close()
        self._queue.join_thread()

    def worker_pids(self) -> list[int]:
        return [p.pid for p in getattr(self._pool, "_processes", {}).values() if p.is_alive()]

    # -- the loop ----------------------------------------------------------------------
    def _wait_request(self, timeout: float | None) -> tuple[int, Settings] | None:
        with self.state.cond:
            self.state.cond.wait_for(lambda: self.state.stopping or self.state.request_id > self._handled, timeout)
            if self.state.stopping or self.state.request_id <= self._handled:
                return None
            return self.state.request_id, self.state.requested

    def _latest_id(self) -> int:
        with self.state.cond:
            return self.state.request_id

    def _loop(self) -> None:
        while not self.state.stopping:
            req = self._wait_request(IDLE_S)
            if req is None:
                if not self.state.stopping:
                    self._maybe_analysis()
                continue
            try:
                self._run(*req)
            except Exception:  # the dispatcher must survive anything
                traceback.print_exc()
                self.on_error(f"internal error: {traceback.format_exc(limit=1).strip().splitlines()[-1]}")
            finally:
                self._handled = max(self._handled, req[0])

    def _submit(self, fn, *args, what: str = "job") -> Any:
        """Run ``fn(*args)`` in the worker process, relaying progress and the newest request id.

        A broken pool (the worker died) or a silent worker (no heartbeat) is replaced and the job
        run once more; a job past ``job_timeout_s`` is stopped with JobTimeout."""
        for attempt in (0, 1):
            try:
                fut = self._pool.submit(fn, *args)
                t0 = time.monotonic()
                while True:
                    try:
                        return fut.result(timeout=0.05)
                    except cf.TimeoutError:
                        pass
                    self._newest.value = self._latest_id()  # a newer request cancels the job in its loop
                    self._drain_progress()
                    if self.state.stopping:
                        raise Cancelled("the dashboard is stopping")
                    now = time.monotonic()
                    if now - t0 > self.job_timeout_s:
                        self._replace_worker(f"{what} exceeded {self.job_timeout_s:g} s")
                        raise JobTimeout(f"the {what} ran longer than the limit of {self.job_timeout_s:g} s: "
                                         "stopped (the worker process was restarted)")
                    if self._worker_silent(now):
                        why = (f"the worker process stopped answering (no heartbeat for "
                               f"{self.heartbeat_timeout_s:g} s): replaced by a new one")
                        self._replace_worker(why)
                        if attempt or self.state.stopping:
                            raise JobTimeout(why)
                        self.on_error(why + f"; the {what} is run again")
                        break
            except BrokenProcessPool:
                if attempt or self.state.stopping:
                    raise
                self._replace_worker("the worker process died")
            finally:
                self._drain_progress()
        raise JobTimeout(f"the {what} could not be run: the worker process failed twice")

    def _drain_progress(self) -> None:
        last = None
        while True:
            try:
                last = self._queue.get_nowait()
            except (queue_mod.Empty, OSError, ValueError):
                break
        if last is not None:
            _, frac, text = last
            self.on_progress(True, frac, text)

    def _run(self, req_id: int, settings: Settings) -> None:
        t0 = time.perf_counter()
        single = settings.single_rate_design() if settings.single_rate else None
        known = settings.design in self._families
        job = jobs.Job(req_id, settings.design, settings.mission, settings.noise, settings.seed,
                       settings.noise_std, single, send_family=not known)
        self.on_progress(True, 0.0, "simulating" if known else "designing")
        try:
            res: jobs.JobResult = self._submit(jobs.run_job, job, what=f"request {req_id}")
        except Cancelled:
            self.cancelled.append(req_id)
            return  # a newer request is waiting
        except BrokenProcessPool:
            self.on_error(f"request {req_id}: the worker process died twice (out of memory?); try a smaller job")
            return
        except MRTrackError as exc:
            if req_id == self._latest_id() or isinstance(exc, JobTimeout):
                self.on_error(str(exc))
                if self.on_refused is not None:
                    self.on_refused(req_id)
            return
        finally:
            self.on_progress(False, 1.0, "")
        if res.family is not None:
            self._families[res.design] = res.family
            while len(self._families) > 6:
                self._families.popitem(last=False)
        if req_id != self._latest_id():
            return  # stale: a newer request is waiting
        fam = self._families[settings.design]
        self.publish(Published(
            request_id=req_id, settings=settings, family=fam, run=res.run, single_run=res.single_run,
            analysis=self._analysis.get(settings.design),
            designed=res.designed, elapsed_s=time.perf_counter() - t0,
        ))

    def _maybe_analysis(self) -> None:
        pub = self.state.published
        if pub is None or pub.settings.design in self._analysis:
            return
        design = pub.settings.design
        periods = tuple(round(k * design.base_period, 12) for k in TABLE1_TICKS)
        self.on_progress(True, 0.0, "analysis")
        after = self._latest_id()
        try:
            out = self._submit(jobs.run_analysis, design, periods, after, what="analysis")
        except Cancelled:
            return  # a new request came first; the analysis runs again when idle
        except (MRTrackError, BrokenProcessPool) as exc:
            self.on_error(f"analysis of the design: {exc}")
            out = None
        finally:
            self.on_progress(False, 1.0, "")
        self._analysis[design] = out
        if out is not None:
            self.on_analysis(design, out)
