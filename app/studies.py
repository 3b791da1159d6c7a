"""Background studies: one cancellable job at a time, in its own worker process, with progress.

A study is a module-level function ``fn(progress, **kwargs) -> result`` (picklable: it runs in
a spawned process) that calls ``progress(fraction, text)`` between its steps. The GPS-period
sweep (app/gps_study.py) is one; a Monte Carlo of the current design would be another.

:class:`StudyRunner` keeps the dashboard's own worker (app/worker.py) free for the designs a
slider asks for: studies run on a second, single-process pool started at the first study.

Bounds (docs/security.md): one study runs at a time and at most one waits (a newer submit
replaces the waiting one and cancels the running one: its next ``progress`` call raises
core.errors.Cancelled); a study running longer than ``timeout_s`` is stopped by killing its
process (and the next study gets a fresh one); results are whatever ``fn`` returns, so a
study must return a small summary (the sweep returns a few hundred numbers), never runs.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import queue as queue_mod
import threading
import time
import traceback
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable

from core.errors import Cancelled, MRTrackError

#: wall-clock limit of one study [s]: a seven-period, three-seed sweep takes about 15 s
STUDY_TIMEOUT_S = 300.0
#: a new study process may take this long to start (spawn, imports) before its clock runs
STARTUP_S = 60.0

_queue = None
_newest = None


def _init(queue, newest) -> None:
    """Worker initializer: keep the progress queue and the newest study id; ignore Ctrl-C."""
    import signal

    global _queue, _newest
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _queue, _newest = queue, newest


def _run(study_id: int, fn: Callable[..., Any], kwargs: dict) -> Any:
    """In the worker: ``fn`` with a progress callback that stops it once a newer study was asked for."""

    def progress(fraction: float, text: str) -> None:
        if _newest is not None and _newest.value != study_id:
            raise Cancelled(f"study {study_id} cancelled: a newer request arrived")
        try:
            _queue.put_nowait((study_id, float(fraction), str(text)))
        except Exception:  # a full or closed queue never fails a study
            pass

    progress(0.0, "starting")
    return fn(progress=progress, **kwargs)


@dataclass(frozen=True)
class StudyEvent:
    """What the runner reports: ``kind`` is "progress", "done", "cancelled" or "error"."""

    kind: str
    study_id: int
    name: str
    fraction: float = 0.0
    text: str = ""
    result: Any = None


class StudyRunner:
    """Runs one study at a time (module docstring); ``on_event(StudyEvent)`` is called from its thread."""

    def __init__(self, on_event: Callable[[StudyEvent], None], timeout_s: float = STUDY_TIMEOUT_S) -> None:
        self.on_event = on_event
        self.timeout_s = float(timeout_s)
        self._ctx = mp.get_context("spawn")
        self._newest = self._ctx.RawValue("q", 0)
        self._cond = threading.Condition()
        self._next_id = 0
        self._pending: tuple[int, str, Callable, dict] | None = None
        self.running: tuple[int, str] | None = None
        self._pool: cf.ProcessPoolExecutor | None = None
        self._queue = None
        self._stopping = False
        self._thread = threading.Thread(target=self._loop, name="mrtrack-studies", daemon=True)
        self._thread.start()

    # -- the dashboard's side ------------------------------------------------------------
    def submit(self, name: str, fn: Callable[..., Any], **kwargs: Any) -> int:
        """Queue study ``fn(**kwargs)``; a running or waiting study is cancelled. Returns its id."""
        with self._cond:
            self._next_id += 1
            sid = self._next_id
            if self._pending is not None:
                old = self._pending
                self._emit(StudyEvent("cancelled", old[0], old[1], text="replaced by a newer request"))
            self._pending = (sid, name, fn, kwargs)
            self._newest.value = sid  # the running study stops at its next progress call
            self._cond.notify_all()
            return sid

    def cancel(self) -> bool:
        """Cancel the running and the waiting study; True when there was one."""
        with self._cond:
            had = self._pending is not None or self.running is not None
            if self._pending is not None:
                old = self._pending
                self._pending = None
                self._emit(StudyEvent("cancelled", old[0], old[1], text="cancelled"))
            self._next_id += 1
            self._newest.value = self._next_id
            return had

    def stop(self) -> None:
        with self._cond:
            self._stopping = True
            self._newest.value = -1
            self._cond.notify_all()
        self._thread.join(5.0)
        self._kill_pool()

    def worker_pids(self) -> list[int]:
        return [p.pid for p in getattr(self._pool, "_processes", {}).values() if p.is_alive()]

    # -- the runner's thread -------------------------------------------------------------
    def _emit(self, ev: StudyEvent) -> None:
        try:
            self.on_event(ev)
        except Exception:  # a callback error must not end the runner
            traceback.print_exc()

    def _ensure_pool(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._queue = self._ctx.Queue(maxsize=1000)
            self._pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=self._ctx, initializer=_init,
                                                initargs=(self._queue, self._newest))
        return self._pool

    def _kill_pool(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())
        for p in procs:
            try:
                p.kill()
            except (OSError, ValueError):
                pass
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.join(5.0)
        try:
            self._queue.close()
            self._queue.cancel_join_thread()
        except (OSError, ValueError, AttributeError):
            pass

    def _drain(self, sid: int, name: str) -> bool:
        """Relay the newest progress of study ``sid``; True when it reported any."""
        last = None
        while True:
            try:
                item = self._queue.get_nowait()
            except (queue_mod.Empty, OSError, ValueError):
                break
            if item[0] == sid:
                last = item
        if last is not None and self._newest.value == sid:
            self._emit(StudyEvent("progress", sid, name, last[1], last[2]))
        return last is not None

    def _loop(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._stopping or self._pending is not None)
                if self._stopping:
                    return
                sid, name, fn, kwargs = self._pending
                self._pending = None
                self.running = (sid, name)
            try:
                self._run_one(sid, name, fn, kwargs)
            except Exception:
                traceback.print_exc()
                self._emit(StudyEvent("error", sid, name, text=traceback.format_exc(limit=1).strip().splitlines()[-1]))
            finally:
                with self._cond:
                    self.running = None

    def _run_one(self, sid: int, name: str, fn: Callable, kwargs: dict) -> None:
        fut = self._ensure_pool().submit(_run, sid, fn, kwargs)
        t0, started = time.monotonic(), None  # the limit counts from the study's first report
        while True:
            try:
                result = fut.result(timeout=0.1)
                break
            except cf.TimeoutError:
                pass
            except Cancelled:
                self._emit(StudyEvent("cancelled", sid, name, text="cancelled"))
                return
            except BrokenProcessPool:
                self._kill_pool()
                self._emit(StudyEvent("error", sid, name, text=f"the {name} worker process died (out of memory?)"))
                return
            except MRTrackError as exc:
                self._emit(StudyEvent("error", sid, name, text=str(exc)))
                return
            now = time.monotonic()
            if self._drain(sid, name) and started is None:
                started = now
            if self._stopping:
                return
            if (now - started if started is not None else now - t0 - STARTUP_S) > self.timeout_s:
                self._kill_pool()
                self._emit(StudyEvent("error", sid, name, text=f"the {name} ran longer than the limit of "
                                                              f"{self.timeout_s:g} s: stopped"))
                return
        self._drain(sid, name)
        if self._newest.value != sid:
            self._emit(StudyEvent("cancelled", sid, name, text="finished after a newer request: dropped"))
            return
        self._emit(StudyEvent("done", sid, name, 1.0, "done", result))
