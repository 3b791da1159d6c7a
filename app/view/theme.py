"""The page's look, set alike on the server's default GUI, on the busy page and on every session's GUI.

viser's Share button is off: it asks viser's share service for a public tunnel, which this server never
opens to a visitor (a tunnel would bypass the bind address and the connection limits), so the button
would spin forever.
"""

from __future__ import annotations

from typing import Any


def configure_theme(gui: Any) -> None:
    """``gui.configure_theme`` with the dashboard's settings (a viser GuiApi of the server or of a client)."""
    gui.configure_theme(control_width="large", dark_mode=False, show_share_button=False)
