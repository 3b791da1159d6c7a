"""Exports made off the server: each in a process of its own that exits, one at a time, in turn.

An export's heavy part (titling a rendered view, encoding PNG and GIF, drawing Fig. 6-8, writing
the run's files) is a picklable function of :mod:`app.view.files`, run by :meth:`ExportRunner.run`
in a new process forked from a fork server that has matplotlib imported already (so a start costs
milliseconds, not an import). When the export ends the process exits, and its memory goes back to
the system with it: the server's own memory never holds a 4096 x 4096 figure.

Bounds (docs/security.md):

- at most one export runs at a time across every session; the others wait their turn in the
  order they asked (:meth:`ExportRunner.turn`, first come first served), and a waiting session is
  told how many exports are ahead;
- an export process running longer than ``timeout_s`` is killed, with an error naming the limit;
  one that dies (out of memory) is an error too, never a hung session;
- each session makes one export at a time (app.session), so a session waits for its turn at most
  once.

The browser's render, which only the browser can make, happens while the session holds its turn,
so that no more than one decoded render exists in the server at a time.
"""

from __future__ import annotations

import multiprocessing as mp
import threading
import time
from contextlib import contextmanager
from typing import Any, Callable, Iterator

from core.errors import MRTrackError

#: wall-clock limit of one export process [s]: the longest mission's figures take a few seconds
EXPORT_TIMEOUT_S = 60.0


class ExportError(MRTrackError):
    """An export that failed in its process, ran past its time limit, or lost its process."""


def _child(conn, fn: Callable[..., Any], args: tuple) -> None:
    """In the export process: ``fn(*args)``, its result or its error sent back on ``conn``."""
    try:
        result = fn(*args)
    except Exception as exc:  # noqa: BLE001 - every failure goes back to the session as text
        conn.send(("error", f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__))
    else:
        conn.send(("ok", result))
    conn.close()


class ExportRunner:
    """The dashboard's exports (module docstring); shared by every session."""

    def __init__(self, timeout_s: float = EXPORT_TIMEOUT_S) -> None:
        self.timeout_s = float(timeout_s)
        self._ctx = mp.get_context("forkserver")
        self._ctx.set_forkserver_preload(["app.view.files", "matplotlib.figure", "matplotlib.backends.backend_agg"])
        self._cond = threading.Condition()
        self._tickets = 0  # tickets handed out
        self._serving = 1  # the ticket whose turn it is
        self._abandoned: set[int] = set()
        self.last_pid: int | None = None  # the newest export process (tests)

    @property
    def idle(self) -> bool:
        """No export runs or waits."""
        with self._cond:
            return self._serving > self._tickets

    @contextmanager
    def turn(self, waiting: Callable[[int], None] | None = None, timeout_s: float = 600.0) -> Iterator[None]:
        """Hold the export turn while the block runs; ``waiting(n)`` is called with the number of exports
        ahead whenever it changes. A wait past ``timeout_s`` is an ExportError."""
        with self._cond:
            self._tickets += 1
            mine = self._tickets
            told = None
            deadline = time.monotonic() + timeout_s
            while self._serving != mine:
                ahead = mine - self._serving
                if waiting is not None and ahead != told:
                    told = ahead
                    self._cond.release()
                    try:
                        waiting(ahead)
                    finally:
                        self._cond.acquire()
                    continue
                left = deadline - time.monotonic()
                if left <= 0:
                    self._abandoned.add(mine)
                    raise ExportError(f"waited {timeout_s:g} s for the other sessions' exports: try again later")
                self._cond.wait(min(left, 1.0))
        try:
            yield
        finally:
            with self._cond:
                self._serving += 1
                while self._serving in self._abandoned:  # a ticket whose holder stopped waiting
                    self._abandoned.discard(self._serving)
                    self._serving += 1
                self._cond.notify_all()

    def run(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)`` in a new export process; its result, or an ExportError naming what went wrong."""
        parent, child = self._ctx.Pipe(duplex=False)
        proc = self._ctx.Process(target=_child, args=(child, fn, args), daemon=True, name="mrtrack-export")
        proc.start()
        self.last_pid = proc.pid
        child.close()
        t0 = time.monotonic()
        try:
            while not parent.poll(0.05):
                if not proc.is_alive() and not parent.poll(0.0):
                    raise ExportError(f"the export process ended without a result (exit {proc.exitcode}: "
                                      "out of memory?)")
                if time.monotonic() - t0 > self.timeout_s:
                    raise ExportError(f"the export ran longer than the limit of {self.timeout_s:g} s: stopped")
            try:
                kind, value = parent.recv()
            except (EOFError, OSError):
                raise ExportError("the export process ended without a result") from None
        finally:
            if proc.is_alive():
                proc.kill()
            proc.join(5.0)
            parent.close()
        if kind != "ok":
            raise ExportError(f"the export failed: {value}")
        return value
