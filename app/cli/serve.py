"""``mrtrack serve``: the dashboard."""

from __future__ import annotations

import argparse


def run_serve(args: argparse.Namespace) -> int:
    """Run the viser design dashboard (app/); fails when the port is taken instead of moving."""
    from app.cli.common import check_range
    from app.server.limits import SESSION_LIMITS
    from app.server.server import serve

    lo, hi = SESSION_LIMITS["max_sessions"]
    check_range("--max-sessions", args.max_sessions, lo, hi, "sessions")
    lo, hi = SESSION_LIMITS["idle_timeout_s"]
    check_range("--idle-minutes", args.idle_minutes, lo / 60, hi / 60, "min")
    lo, hi = SESSION_LIMITS["workers"]
    check_range("--workers", args.workers, lo, hi, "processes")
    from core.fleet.registry import vehicle

    v = vehicle(args.vehicle or "xcell60")  # an unknown name: one line naming the vehicles, exit 2
    return serve(args.host, args.port, args.export_dir, max_sessions=args.max_sessions,
                 idle_timeout_s=60.0 * args.idle_minutes, workers=args.workers,
                 memory_budget_mb=args.memory_budget, vehicle=v.name)


def run_warm(args: argparse.Namespace) -> int:
    """Compile the hot path into $MRTRACK_CACHE now (app.runtime.warm), what the first dashboard start or
    flight of these sources would otherwise do; printing each step as it starts."""
    from app.runtime.warm import first_run, warm_up
    from core.jit import cache_folder

    first = first_run()

    def say(report) -> None:
        text = report.text()
        if text:
            print(f"mrtrack warm: {text}", flush=True)

    seconds = warm_up(say)
    if first:
        print(f"mrtrack warm: compiled in {seconds:.1f} s into {cache_folder()}; later starts load it from there")
    else:
        print(f"mrtrack warm: compiled before: loaded from {cache_folder()} in {seconds:.1f} s")
    return 0


def register(sub) -> None:
    from app.server.limits import IDLE_TIMEOUT_S, MAX_SESSIONS

    p = sub.add_parser("serve", help="run the design dashboard in the browser")
    p.add_argument("--host", default="127.0.0.1",
                   help="the address to listen on (default 127.0.0.1: this machine only; 0.0.0.0 for every interface, "
                        "inside a container or behind a proxy)")
    p.add_argument("--port", type=int, default=8080, help="the TCP port (default 8080); a port in use is an error")
    p.add_argument("--export-dir", default="exports",
                   help="the folder the dashboard's exports are written to (default ./exports)")
    p.add_argument("--max-sessions", type=int, default=MAX_SESSIONS,
                   help=f"browser tabs served at once, each its own session (default {MAX_SESSIONS}); "
                        "later ones get a busy page until a session frees")
    p.add_argument("--idle-minutes", type=float, default=IDLE_TIMEOUT_S / 60,
                   help=f"free a session after this long without use (default {IDLE_TIMEOUT_S / 60:g})")
    p.add_argument("--workers", type=int, default=1,
                   help="worker processes for the designs and flights, shared by the sessions (default 1)")
    p.add_argument("--memory-budget", type=float, default=None, metavar="MB",
                   help="the memory the server may use, in MB, from which the sessions' share, the longest "
                        "flight, the connections and the design cache in memory are derived (default: the "
                        "container's cgroup limit, else the machine's memory)")
    from core.fleet.registry import VEHICLES

    p.add_argument("--vehicle", default=None, metavar="NAME",
                   help=f"the vehicle every session starts with: {', '.join(VEHICLES)} (default xcell60); the "
                        "dashboard's vehicle control changes it per session")
    p.set_defaults(func=run_serve)

    p = sub.add_parser("warm", help="compile the flight loop and the model into $MRTRACK_CACHE now (the first "
                                    "dashboard start or flight of these sources does it otherwise, once)")
    p.set_defaults(func=run_warm)
