"""One browser tab's session: its panels (no numerics: core computes, the panels show).

- ``session``       Session: the tab's panels and what ties them together
- ``panel``         the interface between a Session and its panels
- ``*_panel``       the tabs and blocks of the GUI; ``compare``, ``gps_study``, ``robustness``: the
                    Compare tab and the two study tabs; ``study_panel``: what the study tabs share
"""
