"""The viser design dashboard and the command line (no numerics here: everything is computed in core).

Floors, lowest first; each imports only the floors below it (tests/project/test_layout.py checks it):

- ``model``    the session's settings and results without the GUI (no viser): state, weight sliders,
               neighbours, session files
- ``guard``    what the server takes from a browser (ClientGuard) and the memory budget
- ``view``     the 3-D view, the plots' data, the exports, the helicopter mesh, Markdown-safe text
- ``runtime``  the background processes: design lanes, studies and exports (one process-pool helper)
- ``session``  one browser tab: its panels
- ``server``   the dashboard server (``mrtrack serve``)
- ``cli``      the ``mrtrack`` command line
"""
