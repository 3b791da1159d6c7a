"""``mrtrack serve``: the dashboard."""

from __future__ import annotations

import argparse


def run_serve(args: argparse.Namespace) -> int:
    """Run the viser design dashboard (app/); fails when the port is taken instead of moving."""
    from app.server import serve

    return serve(args.host, args.port, args.export_dir)


def register(sub) -> None:
    p = sub.add_parser("serve", help="run the design dashboard in the browser")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--export-dir", default="exports")
    p.set_defaults(func=run_serve)
