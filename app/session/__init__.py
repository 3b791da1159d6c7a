"""One browser tab's session: its state and its panels (no numerics: core computes, the panels show).

- ``state``         Settings (one validated, hashable request), Published (the last good result), AppState
- ``session``       Session: the tab's panels and what ties them together
- ``panel``         the interface between a Session and its panels
- ``*_panel``       the tabs and blocks of the GUI; ``compare``, ``gps_study``, ``robustness``: the
                    Compare tab and the two study tabs
- ``session_file``  the session's settings as TOML
"""
