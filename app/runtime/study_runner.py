"""Background studies: one cancellable job at a time, in its own worker process, with progress.

A study is a module-level function ``fn(progress, **kwargs) -> result`` (picklable: it runs in
a spawned process) that calls ``progress(fraction, text)`` between its steps. The GPS-period
sweep (app/session/gps_study.py) is one; a Monte Carlo of the current design would be another.

:class:`StudyRunner` keeps the dashboard's own worker (app/runtime/worker.py) free for the designs a
slider asks for: studies run on a second, single-process pool started at the first study.
Several sessions (browser tabs) share one runner, each through its own :class:`StudyOwner`
(``runner.owner(on_event)``): a study's events go to its owner's ``on_event`` only. A runner
made with ``on_event`` has a default owner, which its own ``submit``/``cancel``/``running`` use.

Bounds (docs/security.md): one study runs at a time across all sessions, and each session has
at most one waiting; waiting studies of different sessions run in the order they were submitted
(FIFO), and one that waits behind other sessions' studies is told so (a "progress" event at
fraction 0, "waiting for another session's study (n ahead)"). A session's newer submit replaces
its own waiting study and cancels its own running one (its next ``progress`` call raises
core.errors.Cancelled), never another session's: the worker process runs a study only while the
shared "allowed" id is that study's, set when it starts and cleared when it is cancelled. A study
running longer than ``timeout_s`` after its first report is stopped by killing its process (and
the next study gets a fresh one); a study process whose heartbeat stops for ``heartbeat_timeout_s``
(stopped, hung outside Python) is killed and its study run once more on a new one, so the
studies waiting behind it go on. A study process that dies (kill -9, the OOM killer), idle or
mid-study, is replaced by a new one within ``IDLE_CHECK_S`` of the death being seen; a study it was
running ends with an error that says so, and the next study runs on the new process. Results are
whatever ``fn`` returns, so a study must return a small summary (the sweep returns a few hundred
numbers), never runs.

Threads: ``submit``/``cancel``/``close`` come from the GUI's callback threads while the runner's
thread runs the queue; events are delivered outside the runner's lock, under the owner's own
lock, so an owner's ``close()`` waits for an event being delivered to it (call it without
holding a lock that its ``on_event`` takes) and no event reaches it once ``close()`` returned.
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
from typing import TYPE_CHECKING, Any, Callable

from app.runtime import process_pool
from core.errors import Cancelled, MRTrackError

if TYPE_CHECKING:
    import ctypes
    from multiprocessing.queues import Queue

#: wall-clock limit of one study [s]: a seven-period, three-seed sweep takes about 15 s
STUDY_TIMEOUT_S = 300.0
#: a new study process may take this long to start (spawn, imports) before its clock runs
STARTUP_S = 60.0
#: a study process silent this long (stopped, hung outside Python) is replaced and its study run again:
#: it beats every 0.2 s (app.runtime.jobs.HEARTBEAT_S), so a stopped one is replaced within 10 s of stopping
HEARTBEAT_TIMEOUT_S = 8.0

#: how often the idle runner looks for a dead study process [s]: a death is mended within this
IDLE_CHECK_S = 0.5

_queue: Queue[tuple[int, float, str]] | None = None
_allowed: ctypes.c_longlong | None = None


def _init(queue: Queue[tuple[int, float, str]], allowed: ctypes.c_longlong, beat: ctypes.c_double) -> None:
    """Worker initializer: keep the progress queue and the id allowed to run, start the heartbeat;
    ignore Ctrl-C."""
    import signal

    from app.runtime.jobs import start_heartbeat

    global _queue, _allowed
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _queue, _allowed = queue, allowed
    start_heartbeat(beat)


def _ready() -> None:
    """A no-op: submitted to a new pool, it starts the study process ahead of the next study."""


def _run(study_id: int, fn: Callable[..., Any], kwargs: dict) -> Any:
    """In the worker: ``fn`` with a progress callback that stops it once it is no longer allowed to run."""

    def progress(fraction: float, text: str) -> None:
        if _allowed is not None and _allowed.value != study_id:
            raise Cancelled(f"study {study_id} cancelled")
        try:
            if _queue is not None:  # set by _init, the pool's initializer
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


@dataclass(eq=False)
class _Study:
    """A submitted study; ``reported_ahead``: the queue position last told its owner (0: none)."""

    sid: int
    name: str
    fn: Callable[..., Any]
    kwargs: dict
    owner: StudyOwner
    reported_ahead: int = 0


class StudyOwner:
    """One session's view of a shared :class:`StudyRunner` (made by ``runner.owner(on_event)``)."""

    def __init__(self, runner: StudyRunner, on_event: Callable[[StudyEvent], None]) -> None:
        self._runner = runner
        self._on_event: Callable[[StudyEvent], None] | None = on_event
        self._lock = threading.RLock()  # held while an event is delivered; re-entrant for on_event's calls
        self._closed = False

    def submit(self, name: str, fn: Callable[..., Any], **kwargs: Any) -> int:
        """Queue study ``fn(**kwargs)``; this owner's running study is cancelled and its waiting one
        replaced (other owners' are untouched). Returns its id (unique across owners); after
        ``close()`` nothing is queued."""
        return self._runner._submit(self, name, fn, kwargs)

    def cancel(self) -> bool:
        """Cancel this owner's running and waiting study; True when there was one."""
        return self._runner._cancel(self)

    @property
    def running(self) -> tuple[int, str] | None:
        """(id, name) of this owner's running study (until its process let it go), else None."""
        return self._runner._running_of(self)

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """The session is gone: its running and waiting study are cancelled without events, and no
        event reaches it any more (one being delivered is waited for). Idempotent, also after
        the runner's ``stop()``."""
        self._runner._close(self)


class StudyRunner:
    """Runs one study at a time for its owners (module docstring); events come from its thread.

    ``on_event``: the default owner's callback (``submit``/``cancel``/``running`` of the runner
    are that owner's); None: no default owner, sessions use ``owner(on_event)``."""

    def __init__(self, on_event: Callable[[StudyEvent], None] | None = None,
                 timeout_s: float = STUDY_TIMEOUT_S, heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S) -> None:
        self.on_event = on_event
        self.timeout_s = float(timeout_s)
        self.heartbeat_timeout_s = float(heartbeat_timeout_s)
        self.replaced: list[str] = []  # why study processes were replaced (tests, the log)
        self._ctx = mp.get_context("spawn")
        self._allowed = self._ctx.RawValue("q", 0)  # the id the worker may run; 0: none, -1: stopping
        self._cond = threading.Condition()
        self._next_id = 0
        self._waiting: list[_Study] = []  # FIFO, at most one per owner
        self._current: _Study | None = None
        self._pool: cf.ProcessPoolExecutor | None = None
        self._queue: Queue[tuple[int, float, str]] | None = None
        self._stopping = False
        self._default = StudyOwner(self, on_event) if on_event is not None else None
        self._thread = threading.Thread(target=self._loop, name="mrtrack-studies", daemon=True)
        self._thread.start()

    # -- the dashboard's side ------------------------------------------------------------
    def owner(self, on_event: Callable[[StudyEvent], None]) -> StudyOwner:
        """A new session's owner: its studies' events go to ``on_event`` (from the runner's thread,
        or from the thread of its own ``submit``/``cancel`` for a replaced waiting study)."""
        return StudyOwner(self, on_event)

    def submit(self, name: str, fn: Callable[..., Any], **kwargs: Any) -> int:
        """The default owner's submit (:meth:`StudyOwner.submit`)."""
        if self._default is None:
            raise RuntimeError("this StudyRunner has no default owner: submit through runner.owner(on_event)")
        return self._default.submit(name, fn, **kwargs)

    def cancel(self) -> bool:
        """The default owner's cancel (:meth:`StudyOwner.cancel`); False without a default owner."""
        return self._default.cancel() if self._default is not None else False

    @property
    def running(self) -> tuple[int, str] | None:
        """The default owner's running study (None without a default owner)."""
        return self._default.running if self._default is not None else None

    def stop(self) -> None:
        with self._cond:
            self._stopping = True
            self._allowed.value = -1
            self._cond.notify_all()
        self._thread.join(5.0)
        self._kill_pool()

    def worker_pids(self) -> list[int]:
        return process_pool.live_pids(self._pool)

    # -- the owners' side (under the runner's lock; events delivered after it is released) ------------
    def _waiting_of(self, owner: StudyOwner) -> _Study | None:
        return next((w for w in self._waiting if w.owner is owner), None)

    def _cancel_locked(self, owner: StudyOwner) -> tuple[bool, _Study | None]:
        """Drop ``owner``'s waiting study (returned) and stop its running one; whether there was one."""
        old = self._waiting_of(owner)
        if old is not None:
            self._waiting.remove(old)
        cur = self._current
        mine = cur is not None and cur.owner is owner
        if mine and cur is not None and self._allowed.value == cur.sid:
            self._allowed.value = 0  # it stops at its next progress call
        return old is not None or mine, old

    def _submit(self, owner: StudyOwner, name: str, fn: Callable, kwargs: dict) -> int:
        with self._cond:
            self._next_id += 1
            sid = self._next_id
            if owner._closed:
                return sid
            _, old = self._cancel_locked(owner)
            self._waiting.append(_Study(sid, name, fn, kwargs, owner))
            self._cond.notify_all()
        if old is not None:
            self._deliver(owner, StudyEvent("cancelled", old.sid, old.name, text="replaced by a newer request"))
        return sid

    def _cancel(self, owner: StudyOwner) -> bool:
        with self._cond:
            had, old = self._cancel_locked(owner)
        if old is not None:
            self._deliver(owner, StudyEvent("cancelled", old.sid, old.name, text="cancelled"))
        return had

    def _running_of(self, owner: StudyOwner) -> tuple[int, str] | None:
        with self._cond:
            cur = self._current
            return (cur.sid, cur.name) if cur is not None and cur.owner is owner else None

    def _close(self, owner: StudyOwner) -> None:
        with owner._lock:  # after this block no event reaches it (_deliver checks under this lock)
            with self._cond:
                owner._closed = True
                self._cancel_locked(owner)
            owner._on_event = None  # the session's callback (and what it holds) is let go

    def _deliver(self, owner: StudyOwner, ev: StudyEvent, still: Callable[[], bool] | None = None) -> None:
        """``owner``'s on_event(ev), unless it is closed or ``still()`` (under the runner's lock) is false."""
        with owner._lock:
            if owner._closed or owner._on_event is None:
                return
            if still is not None:
                with self._cond:
                    if not still():
                        return
            try:
                owner._on_event(ev)
            except Exception:  # a callback error must not end the runner
                traceback.print_exc()

    # -- the runner's thread -------------------------------------------------------------
    def _ahead(self, w: _Study) -> int:
        """Other owners' studies before ``w``: the running one (unless cancelled) and those waiting ahead."""
        cur = self._current
        running = int(cur is not None and cur.owner is not w.owner and self._allowed.value == cur.sid)
        return running + self._waiting.index(w)

    def _report_waiting(self) -> None:
        """Tell each waiting study's owner how many other sessions' studies are ahead, when that changed."""
        with self._cond:
            todo = [(w, n) for w in self._waiting if (n := self._ahead(w)) > 0 and n != w.reported_ahead]
        for w, n in todo:
            def still(w=w, n=n) -> bool:
                if w not in self._waiting or self._ahead(w) != n:
                    return False
                w.reported_ahead = n
                return True

            self._deliver(w.owner, StudyEvent("progress", w.sid, w.name, 0.0,
                                              f"waiting for another session's study ({n} ahead)"), still)

    def _ensure_pool(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._queue = self._ctx.Queue(maxsize=1000)
            self._beat = self._ctx.RawValue("d", 0.0)  # a fresh heartbeat per process
            self._pool_started = time.monotonic()
            self._pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=self._ctx, initializer=_init,
                                                initargs=(self._queue, self._allowed, self._beat))
        return self._pool

    def _submit_job(self, st: _Study) -> cf.Future:
        """Submit ``st`` to the study process; a pool left broken by a death (kill -9, the OOM killer,
        whenever it came) is replaced first, so a dead process never fails the next study."""
        try:
            return self._ensure_pool().submit(_run, st.sid, st.fn, st.kwargs)
        except (BrokenProcessPool, RuntimeError):  # broken, or shut down by its manager thread
            self._kill_pool()
            return self._ensure_pool().submit(_run, st.sid, st.fn, st.kwargs)

    def _replace_dead_pool(self) -> None:
        """Idle check (the runner's thread, every IDLE_CHECK_S): a study process that died while idle is
        replaced at once by a new one, started with a no-op so that it is up before the next study."""
        pool = self._pool
        if pool is None or not process_pool.processes(pool) or process_pool.live_pids(pool):
            return
        self.replaced.append("the idle study process died: replaced by a new one")
        self._fresh_pool()

    def _fresh_pool(self) -> None:
        """Replace the study process by a new one, started now (a no-op job) rather than at the next study."""
        self._kill_pool()
        try:
            self._ensure_pool().submit(_ready)
        except (BrokenProcessPool, RuntimeError, OSError):
            self._kill_pool()  # the next study starts one

    def _kill_pool(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        process_pool.kill(pool)
        try:
            if self._queue is not None:  # made with the pool
                self._queue.close()
                self._queue.cancel_join_thread()
        except (OSError, ValueError, AttributeError):
            pass

    def _drain(self, st: _Study) -> bool:
        """Relay the newest progress of study ``st`` (unless it was cancelled); True when it reported any."""
        last = None
        q = self._queue
        assert q is not None  # made with the pool the study was submitted to
        while True:
            try:
                item = q.get_nowait()
            except (queue_mod.Empty, OSError, ValueError):
                break
            if item[0] == st.sid:
                last = item
        if last is not None and self._allowed.value == st.sid:
            self._deliver(st.owner, StudyEvent("progress", st.sid, st.name, last[1], last[2]))
        return last is not None

    def _loop(self) -> None:
        while True:
            with self._cond:
                if not self._cond.wait_for(lambda: self._stopping or bool(self._waiting), IDLE_CHECK_S):
                    self._replace_dead_pool()
                    continue
                if self._stopping:
                    return
                st = self._waiting.pop(0)
                self._current = st
                self._allowed.value = st.sid  # the worker runs it while this holds
            try:
                self._report_waiting()  # the queue moved
                self._run_one(st)
            except Exception:
                traceback.print_exc()
                self._deliver(st.owner, StudyEvent("error", st.sid, st.name,
                                                   text=traceback.format_exc(limit=1).strip().splitlines()[-1]))
            finally:
                with self._cond:
                    self._current = None

    def _silent(self, now: float) -> bool:
        """The study process has not beaten for ``heartbeat_timeout_s`` (or not started in STARTUP_S)."""
        last = self._beat.value
        if last == 0.0:
            return now - self._pool_started > STARTUP_S
        return now - last > self.heartbeat_timeout_s

    def _run_one(self, st: _Study) -> None:
        """Run ``st`` to its end; a study process that stops answering is replaced and the study run once
        more on the new one (a second silence is an error), so the studies waiting behind it go on."""
        for attempt in (0, 1):
            if self._run_attempt(st, last_try=bool(attempt)):
                return

    def _run_attempt(self, st: _Study, last_try: bool) -> bool:
        """One try of ``st``; False when its process went silent and was replaced (try again)."""
        sid, name, owner = st.sid, st.name, st.owner
        fut = self._submit_job(st)
        t0, started = time.monotonic(), None  # the limit counts from the study's first report
        while True:
            try:
                result = fut.result(timeout=0.1)
                break
            except cf.TimeoutError:
                pass
            except Cancelled:
                self._deliver(owner, StudyEvent("cancelled", sid, name, text="cancelled"))
                return True
            except BrokenProcessPool:
                self._fresh_pool()
                self._deliver(owner, StudyEvent("error", sid, name, text=f"the {name} worker process died "
                                                                         "(out of memory?)"))
                return True
            except MRTrackError as exc:
                self._deliver(owner, StudyEvent("error", sid, name, text=str(exc)))
                return True
            now = time.monotonic()
            if self._drain(st) and started is None:
                started = now
            self._report_waiting()  # studies submitted meanwhile
            if self._stopping:
                return True
            if self._silent(now):
                why = (f"the study process stopped answering (no heartbeat for {self.heartbeat_timeout_s:g} s): "
                       "replaced by a new one")
                self.replaced.append(why)
                self._kill_pool()
                if last_try or self._allowed.value != sid:
                    self._deliver(owner, StudyEvent("error", sid, name, text=why))
                    return True
                self._deliver(owner, StudyEvent("progress", sid, name, 0.0, why + f"; the {name} runs again"))
                return False
            if (now - started if started is not None else now - t0 - STARTUP_S) > self.timeout_s:
                self._kill_pool()
                self._deliver(owner, StudyEvent("error", sid, name, text=f"the {name} ran longer than the limit "
                                                                         f"of {self.timeout_s:g} s: stopped"))
                return True
        self._drain(st)
        if self._allowed.value != sid:
            self._deliver(owner, StudyEvent("cancelled", sid, name, text="finished after it was cancelled: dropped"))
            return True
        self._deliver(owner, StudyEvent("done", sid, name, 1.0, "done", result))
        return True
