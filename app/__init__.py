"""The viser design dashboard (no numerics here: everything is computed in core).

Packages, by role:

- ``server``   the dashboard server (``mrtrack serve``), what it accepts from a browser, its memory
- ``runtime``  the background processes: design lanes, studies and exports (one process-pool helper)
- ``session``  one browser tab's state and its panels
- ``view``     the 3-D view, the plots' data, the exports and the helicopter mesh
- ``cli``      the ``mrtrack`` command line
"""
