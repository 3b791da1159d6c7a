"""The server's memory: what one session may hold, and giving freed memory back to the system.

A session holds its current result (the run and, when flown, its single-rate twin, at full tick
resolution: the run export writes them), a pinned baseline thinned for drawing
(app.session.compare.OVERLAY_TICKS), the history's settings and metrics (no runs: a restore flies again)
and its studies' summaries (the Monte Carlo's thinned paths, the sweep's numbers).
Its share of the server's memory budget (app.guard.budget.MemoryBudget.session_bytes, at most
160 MB: the longest mission core allows, 1800 s at the 0.01 s tick, with its single-rate twin, and room
for the baseline and the studies) bounds their sum. Past it a session drops its baseline's and then
its Monte Carlo's arrays, keeping their numbers (app.session). The server's total is at most
``max_sessions`` shares plus the shared caches (docs/security.md).

glibc keeps freed blocks below its mmap threshold in its heap, and raises that threshold (up to
32 MB) each time a mapped block is freed, so the arrays of a replaced result, a closed session or a
large transient job would stay in the process's RSS. :func:`fix_mmap_threshold` (called when the
dashboard starts) pins the threshold at :data:`MMAP_THRESHOLD_BYTES`: every larger block is mapped
on its own and goes back to the system when freed. :func:`give_back` returns what the heap holds
free besides (``malloc_trim``) after such work.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from pathlib import Path

__all__ = ["fix_mmap_threshold", "give_back", "rss_bytes", "arrays_nbytes"]

#: blocks above this are mapped on their own (a run's array of 1,000 ticks is 128 kB)
MMAP_THRESHOLD_BYTES = 1 * 2**20
_M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter

_libc = None


def _glibc():
    global _libc
    if _libc is None:
        _libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    return _libc


def fix_mmap_threshold(nbytes: int = MMAP_THRESHOLD_BYTES) -> bool:
    """Pin glibc's mmap threshold at ``nbytes`` (no dynamic raise); False where unavailable."""
    try:
        return bool(_glibc().mallopt(_M_MMAP_THRESHOLD, int(nbytes)))
    except (OSError, AttributeError):
        return False


def give_back() -> bool:
    """Return the heap's free memory to the system (glibc's malloc_trim); False where unavailable."""
    try:
        return bool(_glibc().malloc_trim(0))
    except (OSError, AttributeError):
        return False


def rss_bytes() -> int:
    """This process's resident memory [bytes] (Linux /proc; 0 elsewhere)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def arrays_nbytes(value) -> int:
    """The bytes of the numpy arrays in ``value`` (nested dicts, lists and tuples)."""
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, dict):
        return sum(arrays_nbytes(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return sum(arrays_nbytes(v) for v in value)
    return 0
