"""The server: the viser dashboard, what it accepts from a browser, its memory.

- ``server``     ``mrtrack serve``
- ``dashboard``  Dashboard: the server, the shared workers and studies, a session per browser tab
- ``guard``      ClientGuard: a browser may send only values its own controls offer
- ``memory``     what one session may hold; giving freed memory back
"""
