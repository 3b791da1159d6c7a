"""A browser's edits in the order its values arrived, one at a time with the server's write-backs.

viser runs a browser's callbacks on a pool of threads, after it has set the control to the new value. So
two quick values (two choices in one dropdown, a slider step and a box) may run their callbacks out of
order, and the write-back of an earlier edit (the session writing every control from the settings) may
overwrite a value whose callback has not run yet. :class:`EditOrder` holds what the session needs:

- :meth:`EditOrder.arrived` keeps each browser value, numbered on viser's event loop as it arrives, until
  its control's callback runs;
- :meth:`EditOrder.turn` runs a callback once the values that arrived before its own were taken, with its
  control first put back at the value its browser sent;
- :meth:`EditOrder.writing` marks the server's own writes (their callbacks are ignored), and
  :meth:`EditOrder.pending` / :meth:`EditOrder.put_back` keep a browser's values across a write-back.
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from typing import Any, Iterator, NamedTuple

from app.guard.client_guard import check_value

__all__ = ["EditOrder", "ARRIVED_S", "ARRIVED_WAIT_S"]

#: a browser value kept for its callback this long at most [s]: the callback runs within milliseconds, but a
#: value viser applied without one (a server write set the same value in between) must not stay for ever
ARRIVED_S = 30.0
#: an edit waits this long at most for the edits of values that arrived before its own [s]
ARRIVED_WAIT_S = 2.0


class _Arrived(NamedTuple):
    """A browser's value for a control whose callback has not run yet."""

    handle: Any
    value: Any
    at: float  # time.monotonic() of its arrival
    seq: int  # its number in arrival order


class EditOrder:
    """One session's edit order (module docstring). ``lock`` (re-entrant) is held by an edit and by a
    write-back; the turn is a condition on it."""

    def __init__(self) -> None:
        self.lock = threading.RLock()
        self._turn = threading.Condition(self.lock)
        self._local = threading.local()  # .syncing: the server is writing GUI values on this thread
        self._values: dict[str, _Arrived] = {}  # control uuid -> the browser's value whose callback has not run
        self._seq = 0
        self._lock = threading.Lock()

    @property
    def syncing(self) -> bool:
        """This thread is writing GUI values for the server (:meth:`writing`)."""
        return getattr(self._local, "syncing", False)

    @contextmanager
    def writing(self) -> Iterator[None]:
        self._local.syncing = True
        try:
            yield
        finally:
            self._local.syncing = False

    @contextmanager
    def turn(self, handle: Any) -> Iterator[None]:
        """The block runs as ``handle``'s edit, in its turn (the values that arrived before it taken first)."""
        with self._turn:
            self._take_arrived(handle)
            try:
                yield
            finally:
                self._turn.notify_all()

    def pending(self) -> list[_Arrived]:
        """The browser values whose callbacks have not run yet (those older than ARRIVED_S dropped)."""
        now = time.monotonic()
        with self._lock:
            for uuid in [u for u, e in self._values.items() if now - e.at > ARRIVED_S]:
                del self._values[uuid]
            return list(self._values.values())

    def __contains__(self, uuid: str) -> bool:
        with self._lock:
            return uuid in self._values

    def __bool__(self) -> bool:
        with self._lock:
            return bool(self._values)

    def arrived(self, handle: Any, value: Any) -> None:
        """The browser's ``value`` for ``handle`` (checked by app.guard.client_guard), on viser's event loop just
        before viser applies it: kept, numbered in arrival order, until that control's callback runs
        (:meth:`turn`). Only a change viser will call back for is kept: a control with a callback (every
        callback goes through Session.edit), not a button, and a value that differs from the control's
        once cast to its type as viser casts it."""
        impl = getattr(handle, "_impl", None)
        if impl is None or getattr(impl, "is_button", False) or not getattr(impl, "update_cb", None):
            return
        try:
            current = impl.value
            if isinstance(current, tuple):
                value = tuple(type(current[0])(x) for x in value) if current else tuple(value)
            else:
                value = type(current)(value)
            if current == value:
                return
        except (TypeError, ValueError):
            return  # viser's own cast fails on it: no callback comes
        with self._lock:
            self._seq += 1
            self._values[impl.uuid] = _Arrived(handle, value, time.monotonic(), self._seq)

    def _take_arrived(self, handle: Any) -> None:
        """Wait (under the edit lock, at most ARRIVED_WAIT_S) until the values that arrived before this
        control's have been taken by their edits, then put ``handle`` back at the value its browser sent
        when a write-back overwrote it (its callback reads it)."""
        impl = getattr(handle, "_impl", None)
        if impl is None:
            return
        with self._lock:
            mine = self._values.get(impl.uuid)
        if mine is None:
            return

        def first() -> bool:
            with self._lock:
                entry = self._values.get(impl.uuid)
                seq = (mine if entry is None else entry).seq
                return not any(e.seq < seq for e in self._values.values())

        self._turn.wait_for(first, ARRIVED_WAIT_S)
        with self._lock:
            entry = self._values.pop(impl.uuid, None)
        if entry is not None:
            self.put_back([entry])

    def put_back(self, entries: list[_Arrived]) -> None:
        """Each control of ``entries`` back at its browser's value, unless the control no longer offers it
        (its options or range changed since: app.guard.client_guard.check_value)."""
        with self.writing():
            for e in entries:
                if e.handle._impl.removed or e.handle.value == e.value or check_value(e.handle, e.value)[1] is not None:
                    continue
                e.handle.value = e.value
