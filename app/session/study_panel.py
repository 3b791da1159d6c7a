"""What the study panels (app.session.gps_study, app.session.robustness) share: which study a panel shows,
submitting with a "queued" status, and showing the progress and the end of the panel's own study."""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from app.runtime.study_runner import StudyEvent
from app.view.text import md_text

if TYPE_CHECKING:
    import viser
    from viser._gui_handles import GuiProgressBarHandle

    from app.runtime.study_runner import StudyOwner, StudyRunner

__all__ = ["PanelStudy", "StudyPanel"]


class PanelStudy:
    """Which study a panel shows. Its id is known once ``submit`` returns, but the runner's thread may
    report on it first (a "waiting" report): such a report is kept and handed back by
    :meth:`submitted`, so the panel shows it after its own "queued" text, not before."""

    def __init__(self) -> None:
        self.study_id = 0
        self._early: StudyEvent | None = None
        self._lock = threading.Lock()  # a leaf lock: nothing is called while it is held

    def submitted(self, study_id: int) -> StudyEvent | None:
        """``study_id`` is the panel's study now; returns its report that came before, if any."""
        with self._lock:
            self.study_id = study_id
            early, self._early = self._early, None
        return early if early is not None and early.study_id == study_id else None

    def mine(self, ev: StudyEvent) -> bool:
        """True when ``ev`` is of the panel's study; a newer study's report is kept for :meth:`submitted`."""
        with self._lock:
            if ev.study_id == self.study_id:
                return True
            if ev.study_id > self.study_id:
                self._early = ev
            return False


class StudyPanel:
    """What the study panels (app.session.gps_study, app.session.robustness) share: submitting with a "queued" status
    and showing progress and the end of their own study. A panel has ``runner``, ``progress``,
    ``status_md``, ``cancel``, ``study_id``, ``state`` and ``_shown`` (a PanelStudy)."""

    runner: StudyRunner | StudyOwner
    progress: GuiProgressBarHandle
    status_md: viser.GuiMarkdownHandle
    cancel: viser.GuiButtonHandle
    study_id: int
    state: str  # idle, running, done, cancelled, error
    _shown: PanelStudy

    def on_event(self, ev: StudyEvent) -> None:
        """The panel's handling of its runner's events (each panel has its own)."""
        raise NotImplementedError

    def _submit(self, queued: str, name: str, fn: Callable[..., Any], **kwargs: Any) -> int:
        self.state = "running"
        self.cancel.disabled = False
        # mypy takes viser's handle .value as read-only: its setter is defined apart from the getter
        self.progress.value, self.progress.visible = 0.0, True  # type: ignore[misc]  # viser's split property
        self.status_md.content = queued  # before the submit: the runner's reports come after it
        sid = self.runner.submit(name, fn, **kwargs)
        self.study_id = sid
        early = self._shown.submitted(sid)
        if early is not None:  # the runner reported before submit returned (e.g. "waiting ...")
            self.on_event(early)
        return sid

    def _ended(self, ev: StudyEvent) -> bool:
        """Show ``ev`` when it is a progress report of the panel's study; True when it ends that study
        (the controls are reset and ``state`` set: the panel then shows the end)."""
        if not self._shown.mine(ev):
            return False  # an older study's report or end (the newer one is on screen), or one not yet ours
        if ev.kind == "progress":
            self.progress.value = float(np.clip(100 * ev.fraction, 0, 100))  # type: ignore[misc]  # viser's split property
            self.status_md.content = f"*{md_text(ev.text)} ({100 * ev.fraction:.0f} %)*"
            return False
        self.progress.visible = False
        self.cancel.disabled = True
        self.state = ev.kind
        return True
