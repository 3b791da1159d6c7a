"""What the server takes from a browser and how much memory it may use.

- ``client_guard``     ClientGuard: a browser may send only values its own controls offer
- ``budget``           MemoryBudget: the one memory budget every bound is derived from
- ``websocket_limits`` viser's websocket server held to the budget (message size, connections)
- ``memory``           what a session holds; giving freed memory back to the system
"""
