"""The viser design dashboard (no numerics here: everything is computed in core).

Modules:

- ``state``     Settings (one validated, hashable request), Published (the last good result), AppState
- ``worker``    Dispatcher: a bounded pool of worker processes (lanes) shared by the sessions, the
                newest request per session, stale results dropped, progress relayed, idle-time analyses
- ``jobs``      what runs in a worker process: design (cached by DesignConfig) + simulate; analyses
- ``dashboard`` Dashboard: the server, the shared workers and studies, a session per browser tab (cap,
                busy page, idle sessions freed)
- ``session``   Session: one tab's GUI tabs built from small tables, short validating callbacks, publish()
- ``studies``   the background studies (one at a time across the sessions); ``gps_study``, ``robustness``,
                ``compare``, ``weights_panel``, ``session_file``: the panels and files of a session
- ``guard``     ClientGuard: a browser may send only values its own controls offer
- ``scene``     the 3-D view (NED shown as (x, -y, -z): x north, y west, z up) and the helicopter
- ``export``    sanitized file names, PNG of the view, Fig. 6-8 analogs (matplotlib), run files
- ``server``    ``mrtrack serve``
- ``make_mesh`` writes static/helicopter.glb (trimesh)
"""
