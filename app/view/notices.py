"""The dashboard's notifications, in one style: one title and colour per kind, and every one closes on
its own (:func:`close_after`: a few seconds, more for a longer text).

Every notification of app/ goes through :func:`notify` (tests/app/view/test_notices.py checks that no
other module calls viser's ``add_notification``). The kinds:

- ``"not applied"``: an input refused (by the guard, or a panel's check) or a request turned down (an
  export while another runs): nothing changed;
- ``"failed"``: a job that ran and failed (a design, a flight, an export);
- ``"dropped"``: results dropped to keep the session within its memory budget;
- ``"suggestion"``: a hint the user may follow (a weight preset for a mission).
"""

from __future__ import annotations

from typing import Any

__all__ = ["KINDS", "close_after", "notify"]

#: kind -> (title, colour)
KINDS: dict[str, tuple[str, str | None]] = {
    "not applied": ("Not applied", "red"),
    "failed": ("Failed", "red"),
    "dropped": ("Dropped", "yellow"),
    "suggestion": ("Suggestion", "blue"),
}
#: the shortest time a notification stays [s], and the longest
MIN_SECONDS, MAX_SECONDS = 6.0, 20.0
#: characters read in a second: a longer text stays longer
CHARS_PER_SECOND = 25.0


def close_after(body: str) -> float:
    """Seconds a notification of ``body`` stays: MIN_SECONDS, plus the time to read the text past
    the first few words, at most MAX_SECONDS."""
    return min(MAX_SECONDS, MIN_SECONDS + len(body) / CHARS_PER_SECOND)


def notify(client: Any, kind: str, body: str) -> Any:
    """Show ``body`` to ``client`` (a viser client) as a notification of ``kind`` (one of KINDS), closing
    by itself after :func:`close_after` seconds; returns viser's handle."""
    title, color = KINDS[kind]
    return client.add_notification(title, body, color=color, auto_close_seconds=close_after(body))
