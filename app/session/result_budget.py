"""A session's results held to its share of the server's memory budget (app.guard.budget).

A session holds its current run and single-rate twin at full tick resolution (the run export writes
them), a pinned baseline thinned for drawing, and its studies' results. Past its share it drops the
baseline's runs (their metrics stay in the Compare table), then the Monte Carlo's drawn flights (its
numbers stay), each with a note to its browser. No heap trim here (it costs about 0.1 s after large
frees, on every publish): with the mmap threshold pinned (app.guard.memory), a replaced run's arrays go
back to the system as they are freed.
"""

from __future__ import annotations

from typing import Any

from app.guard.memory import arrays_nbytes
from app.view.notices import notify

__all__ = ["held_bytes", "keep_within_budget"]


def held_bytes(session: Any) -> int:
    """The bytes of result arrays ``session`` (an app.session.session.Session) holds: the current run and its
    single-rate twin, the pinned baseline (thinned), the studies' results (the history holds no runs)."""
    pub = session.state.published
    n = 0 if pub is None else sum(r.nbytes for r in (pub.run, pub.single_run) if r is not None)
    base = session.compare.baseline
    n += base.nbytes if base is not None else 0
    return n + arrays_nbytes(session.robustness.result) + arrays_nbytes(session.study.result)


def keep_within_budget(session: Any) -> None:
    """Past ``session.budget_bytes``, drop the baseline's runs, then the Monte Carlo's paths, each with a note."""
    base = session.compare.baseline
    if held_bytes(session) > session.budget_bytes and base is not None and base.run is not None:
        session.compare.baseline = base.light()
        session.redraw_overlays()
        _note_dropped(session, "the baseline's runs", "the baseline keeps its metrics only")
    r = session.robustness.result
    if held_bytes(session) > session.budget_bytes and r is not None and r.get("paths") is not None:
        session.robustness.result = dict(r, paths=None)
        session.robustness.redraw()
        _note_dropped(session, "the Monte Carlo's flights", "the tab keeps the numbers only")


def _note_dropped(session: Any, dropped: str, what: str) -> None:
    notify(session.client, "dropped", f"{dropped}: this session's results exceed its memory budget of "
           f"{session.budget_bytes / 2**20:.0f} MB: {what}")
