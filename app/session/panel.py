"""The interface between a browser tab's :class:`app.session.Session` and its panels (one per tab of the
GUI, and the playback and status blocks above the tabs).

A panel builds its controls in the GUI container it is created in, and:

- every callback of its controls goes through ``host.edit(event, fn)`` (the session runs a browser's
  edits one at a time, in the order their values arrived): ``fn`` validates the browser's value, builds new
  settings and records them (``host.state.request`` / ``update``); an InputError becomes a notification
  to the browser and every panel is written back from the settings in force;
- ``sync(settings)`` writes its controls from ``settings`` (the server writing: the host ignores the
  callbacks meanwhile);
- it holds no numerics: core computes, the panel shows.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, ContextManager, Protocol

from app.model.state import AppState

if TYPE_CHECKING:
    import viser

    from app.guard.client_guard import ClientGuard
    from app.runtime.export_runner import ExportRunner
    from app.view.scene import SceneView


class DashboardHost(Protocol):
    """What a panel may use of the dashboard (app.server.dashboard.Dashboard) its session belongs to."""

    exports: ExportRunner  # one export process at a time across the sessions
    guard: ClientGuard  # the checks of every browser message (a render reply is taken at the size asked)
    export_dir: Path


class PanelHost(Protocol):
    """What a panel may use of its session."""

    state: AppState  # the tab's newest request and its last good result
    client: viser.ClientHandle  # the browser's
    closed: bool
    host: DashboardHost
    scene: SceneView  # the browser's 3-D view

    def view_roles(self) -> tuple[str, ...]:
        """The legend entries of what the 3-D view shows now."""

    def show_legend(self) -> None:
        """The 3-D view's legend redrawn from what the view shows now."""

    def edit(self, event: Any, fn: Callable[[], Any]) -> None:
        """Run a GUI callback's ``fn`` (ignored while the server writes the controls)."""

    def sync_gui(self) -> None:
        """Write every panel from the settings requested now."""

    def writing(self) -> ContextManager[None]:
        """The server writes controls inside: their callbacks are ignored."""
