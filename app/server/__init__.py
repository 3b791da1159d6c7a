"""The server: the viser dashboard and its sessions.

- ``server``     ``mrtrack serve``
- ``dashboard``  Dashboard: the server, the shared workers and studies, a session per browser tab
"""
