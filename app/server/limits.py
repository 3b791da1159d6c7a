"""How many sessions the dashboard serves and for how long: the defaults and the ranges ``mrtrack serve``
accepts (no imports: the command line reads them without loading the dashboard)."""

from __future__ import annotations

__all__ = ["MAX_SESSIONS", "IDLE_TIMEOUT_S", "SESSION_LIMITS", "WAITING_PER_SESSION"]

#: sessions at once, by default (each holds its runs, a history of 10 and the browser's GUI: some MB)
MAX_SESSIONS = 8
#: a session without an accepted edit or camera move for this long is freed [s]
IDLE_TIMEOUT_S = 1800.0
#: sessions at most, and the longest idle limit, that --max-sessions / --idle-minutes accept
SESSION_LIMITS = {"max_sessions": (1, 64), "idle_timeout_s": (10.0, 7 * 24 * 3600.0), "workers": (1, 16)}
#: browsers waiting on the busy page at most, per session (beyond: a "full" page, not queued)
WAITING_PER_SESSION = 4
