"""The background processes: design lanes, studies and exports, off the server's thread.

- ``process_pool``   the one helper for the single-process pools (list, kill, restart)
- ``worker``         Dispatcher: a bounded pool of worker processes (lanes) shared by the sessions
- ``jobs``           what runs in a worker process: design (cached) + simulate; analyses
- ``study_runner``   the background studies, one at a time, cancellable, with progress
- ``export_runner``  exports, each in a process of its own
- ``warm``           warm_up: every numba kernel of the hot path compiled (or loaded) before the first job, in
                     steps whose progress a first run shows (WarmReport, WarmUps)
"""
