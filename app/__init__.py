"""The viser design dashboard (no numerics here: everything is computed in core).

Modules:

- ``state``     Settings (one validated, hashable request), Published (the last good result), AppState
- ``worker``    Dispatcher: one spawn-context process pool with one worker, newest request only,
                stale results dropped, progress relayed, idle-time analyses
- ``jobs``      what runs in the worker process: design (cached by DesignConfig) + simulate; analyses
- ``dashboard`` Dashboard: the GUI tabs built from small tables, short validating callbacks, publish()
- ``scene``     the 3-D view (NED shown as (x, -y, -z): x north, y west, z up) and the helicopter
- ``export``    sanitized file names, PNG of the view, Fig. 6-8 analogs (matplotlib), run files
- ``server``    ``mrtrack serve``
- ``make_mesh`` writes static/helicopter.glb (trimesh)
"""
