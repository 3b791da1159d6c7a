"""The one background worker: a single-process pool fed by a dispatcher thread.

The dispatcher waits for a new request in :class:`app.state.AppState`, takes
the newest one (the ones in between are dropped), sends one job to the
process, relays its progress, and hands the result to ``publish`` only if no
newer request arrived meanwhile (a stale result only fills the family cache).
A failure is reported through ``on_error`` and leaves the published result
alone. When idle, it runs the slower analyses of the published design (the
dense multiplier check and Table 1) and hands them to ``on_analysis``.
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
from core.errors import MRTrackError

TABLE1_TICKS = (1, 2, 5, 10, 20)  # position period in base ticks (paper Table 1: 0.02 ... 0.4 s)
IDLE_S = 0.5  # wait this long without a new request before the analyses


class Dispatcher:
    def __init__(
        self,
        state: AppState,
        publish: Callable[[Published], None],
        on_error: Callable[[str], None],
        on_progress: Callable[[bool, float, str], None],
        on_analysis: Callable[[Any, dict], None],
    ) -> None:
        self.state = state
        self.publish = publish
        self.on_error = on_error
        self.on_progress = on_progress
        self.on_analysis = on_analysis
        self._ctx = mp.get_context("spawn")
        self._queue = self._ctx.Queue()
        self._pool = self._new_pool()
        self._families: "OrderedDict[Any, Any]" = OrderedDict()
        self._analysis: dict[Any, dict | None] = {}
        self._handled = 0
        self._thread = threading.Thread(target=self._loop, name="mrtrack-dispatcher", daemon=True)

    # -- lifecycle -------------------------------------------------------------------
    def _new_pool(self) -> cf.ProcessPoolExecutor:
        pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=self._ctx,
                                      initializer=jobs.init_worker, initargs=(self._queue,))
        pool.submit(jobs.ping)  # start the process (and import core) now, not at the first request
        return pool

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

    def _submit(self, fn, *args) -> Any:
        """Run ``fn(*args)`` in the worker process, relaying progress; re-creates a broken pool once."""
        for attempt in (0, 1):
            try:
                fut = self._pool.submit(fn, *args)
                while True:
                    try:
                        return fut.result(timeout=0.05)
                    except cf.TimeoutError:
                        self._drain_progress()
            except BrokenProcessPool:
                if attempt or self.state.stopping:
                    raise
                self._pool = self._new_pool()
            finally:
                self._drain_progress()
        raise RuntimeError("unreachable")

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
            res: jobs.JobResult = self._submit(jobs.run_job, job)
        except MRTrackError as exc:
            if req_id == self._latest_id():
                self.on_error(str(exc))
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
        try:
            out = self._submit(jobs.run_analysis, design, periods)
        except MRTrackError as exc:
            self.on_error(f"analysis of the design: {exc}")
            out = None
        finally:
            self.on_progress(False, 1.0, "")
        self._analysis[design] = out
        if out is not None:
            self.on_analysis(design, out)
