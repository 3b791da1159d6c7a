"""The server's memory budget: one number, and every bound the dashboard sets derived from it.

A hosted demo runs in a container with a memory limit (``docker run --memory 2g``); past it the
kernel kills the container. So the server starts from one budget [bytes] and divides it:

- the processes: the server itself, each design worker lane, the study process and the export
  process, at what they were measured to hold (:data:`PROCESS_BYTES`);
- the websocket messages: every connection may send one message of at most :data:`MESSAGE_BYTES`
  at a time (viser's own limit is 50 MB), the one render reply being awaited at most
  ``app.guard.client_guard.MAX_RENDER_BYTES``; at most :attr:`MemoryBudget.max_connections` connections;
- the design cache, when it lives on a tmpfs (a container's ``--tmpfs /tmp``, which the kernel charges
  to the container's memory): its bound, ``MRTRACK_CACHE_MB``, is cut to :data:`CACHE_SHARE` of the budget;
- the sessions: what is left, less :data:`MARGIN`, shared by ``max_sessions`` sessions and, per
  worker lane, two more flights (the one it flies and the ones it keeps for the next request). One
  session's share bounds its result arrays (app.session) and the ticks of one flight:
  :attr:`MemoryBudget.flight_ticks`, so that a flight and its single-rate twin fit in it.

The budget is the ``--memory-budget`` of ``mrtrack serve`` when given, else the cgroup limit of the
container (cgroup v2 ``memory.max``, v1 ``memory.limit_in_bytes``), else the machine's memory. Past
its share, a visitor gets a named refusal: a flight longer than ``flight_ticks`` (naming the limit
and the budget), a connection past ``max_connections`` (HTTP 503), a message past its size (the
websocket is closed with code 1009), a session past ``max_sessions`` (the busy page).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from core.errors import InputError, fmt
from core.flight.mission import MAX_TICKS

__all__ = ["MemoryBudget", "cgroup_limit_bytes", "machine_bytes", "budget_for", "on_tmpfs"]

MiB = 2**20
#: what each process may hold: the RSS measured idle (a started dashboard with its start design flown: server
#: 160 MB, design worker 347 MB, study process 279 MB), plus room for a job's growth: the server with viser
#: and its sessions' scene and plot data aside, one design worker lane with a job's transient arrays (its kept
#: flights are counted with the sessions), the study process, the export process with its fork server.
#: tests/e2e/test_docker.py checks the division against the container's measured peak
PROCESS_BYTES = {"server": 260 * MiB, "lane": 420 * MiB, "study": 330 * MiB, "export": 260 * MiB}
#: the largest message a browser may send (a GUI value, an upload part of at most 100 kB, a camera)
MESSAGE_BYTES = 1 * MiB
#: connections per session the budget allows for (tabs on the busy page hold one each)
CONNECTIONS_PER_SESSION = 8
#: the share of the budget the design cache may take when it lives in memory (a tmpfs)
CACHE_SHARE = 0.08
#: the share of the budget held back for what the estimate misses (allocator slack, viser's buffers)
MARGIN = 0.15
#: bytes of one flight's arrays per base tick (core.flight.simulate.SimResult.nbytes, measured: 354)
FLIGHT_BYTES_PER_TICK = 360
#: the most one session holds when the budget is ample (the longest flight and its twin, a baseline, studies)
SESSION_CAP_BYTES = 160 * MiB
#: the least one session may get: a budget that leaves less refuses to start
MIN_SESSION_BYTES = 8 * MiB
#: a cgroup limit this large means no limit (v1 reports 2^63 rounded down to a page)
_NO_LIMIT = 2**60
_TMPFS_MAGIC = 0x01021994


def cgroup_limit_bytes(root: Path = Path("/sys/fs/cgroup")) -> int | None:
    """This process's cgroup memory limit [bytes] (v2 ``memory.max``, else v1's), or None for no limit."""
    for path in (root / "memory.max", root / "memory" / "memory.limit_in_bytes"):
        try:
            text = path.read_text().strip()
        except OSError:
            continue
        if text == "max":
            return None
        try:
            v = int(text)
        except ValueError:
            continue
        return v if 0 < v < _NO_LIMIT else None
    return None


def machine_bytes() -> int:
    """The machine's memory [bytes] (MemTotal), 4 GiB where unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 4 * 2**30


def on_tmpfs(path: str | os.PathLike) -> bool:
    """Whether ``path`` (or its nearest existing parent) lies on a tmpfs, whose files are memory."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        import ctypes

        from app.guard.memory import _glibc

        class _StatFs(ctypes.Structure):
            _fields_ = [("f_type", ctypes.c_long), ("rest", ctypes.c_byte * 256)]

        buf = _StatFs()
        if _glibc().statfs(str(p).encode(), ctypes.byref(buf)) != 0:
            return False
        return buf.f_type == _TMPFS_MAGIC
    except (OSError, AttributeError):
        return False


@dataclass(frozen=True)
class MemoryBudget:
    """The division of ``total_bytes`` (module docstring). ``source`` says where the number came from."""

    total_bytes: int
    source: str
    max_sessions: int
    workers: int = 1
    cache_in_memory: bool = False

    def __post_init__(self) -> None:
        if self.session_bytes < MIN_SESSION_BYTES:
            need = self.fixed_bytes + (self.max_sessions + 2 * self.workers) * MIN_SESSION_BYTES
            raise InputError(
                f"memory budget = {self.total_bytes / MiB:.0f} MB ({self.source}) leaves "
                f"{max(self.session_bytes, 0) / MiB:.1f} MB per session for {self.max_sessions} sessions and "
                f"{self.workers} worker(s); the least is {MIN_SESSION_BYTES / MiB:.0f} MB: give at least "
                f"{math.ceil(need / (1 - MARGIN) / MiB)} MB or fewer --max-sessions")

    @property
    def processes_bytes(self) -> int:
        p = PROCESS_BYTES
        return p["server"] + self.workers * p["lane"] + p["study"] + p["export"]

    @property
    def max_connections(self) -> int:
        return CONNECTIONS_PER_SESSION * self.max_sessions

    @property
    def render_bytes(self) -> int:
        from app.guard.client_guard import MAX_RENDER_BYTES

        return MAX_RENDER_BYTES

    @property
    def messages_bytes(self) -> int:
        return self.max_connections * MESSAGE_BYTES + self.render_bytes

    @property
    def cache_bytes(self) -> int:
        """The design cache's share when it is in memory; 0 when it is on a disk."""
        return int(CACHE_SHARE * self.total_bytes) if self.cache_in_memory else 0

    @property
    def fixed_bytes(self) -> int:
        return self.processes_bytes + self.messages_bytes + self.cache_bytes

    @property
    def session_bytes(self) -> int:
        """One session's share: the result arrays it may hold (at most SESSION_CAP_BYTES)."""
        free = (1 - MARGIN) * self.total_bytes - self.fixed_bytes
        return int(min(SESSION_CAP_BYTES, free / (self.max_sessions + 2 * self.workers)))

    @property
    def flight_ticks(self) -> int:
        """The most base ticks of one flight: it and its single-rate twin fit in a session's share."""
        return int(min(MAX_TICKS, self.session_bytes // (2 * FLIGHT_BYTES_PER_TICK)))

    @property
    def flight_cache_bytes(self) -> int:
        """What a worker lane keeps of flights made ahead or before (app.runtime.jobs)."""
        return self.session_bytes

    def describe(self) -> str:
        """One line for the start-up message and the docs."""
        cache = f", design cache {self.cache_bytes / MiB:.0f} MB in memory" if self.cache_in_memory else ""
        return (f"memory budget {self.total_bytes / MiB:.0f} MB ({self.source}): {self.max_sessions} sessions of "
                f"{self.session_bytes / MiB:.0f} MB (flights up to {self.flight_ticks} ticks), "
                f"{self.max_connections} connections, messages up to {MESSAGE_BYTES / MiB:.0f} MB{cache}")


def budget_for(memory_budget_mb: float | None, max_sessions: int, workers: int = 1,
               cache_dir: str | os.PathLike | None = None) -> MemoryBudget:
    """The server's budget: ``memory_budget_mb`` (``--memory-budget``) when given, else the cgroup limit,
    else the machine's memory; the cache counts when ``cache_dir`` is on a tmpfs."""
    if memory_budget_mb is not None:
        v = memory_budget_mb
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 256 <= v <= 2**24:
            raise InputError(f"--memory-budget = {fmt(v)} MB is outside [256, {2**24}] MB")
        total, source = int(v * MiB), "--memory-budget"
    else:
        limit = cgroup_limit_bytes()
        total, source = (limit, "the cgroup limit") if limit is not None else (machine_bytes(), "the machine's memory")
        total = min(total, machine_bytes())
    in_memory = cache_dir is not None and on_tmpfs(cache_dir)
    return MemoryBudget(total, source, int(max_sessions), int(workers), in_memory)
