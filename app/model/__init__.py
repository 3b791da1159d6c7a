"""The dashboard's model, without the GUI (no viser): what a session asks for and what it got.

- ``state``          Settings (one validated, hashable request), Published (the last good result), AppState,
                     the controls' limits (LIMITS) and the segment editor's fields
- ``weight_sliders`` the weight sliders' arithmetic: channels, log tracks, units
- ``neighbours``     the settings one step of a control away, which the workers design ahead
- ``session_file``   a session's settings as TOML, and a run's files
"""
