"""The ``mrtrack`` command line: an application on top of ``core``, like the dashboard.

Commands by group, each module registering its own (``register(sub)``):
``app.cli.design`` (trim, table1, check, calibrate), ``app.cli.flight``
(simulate, sweep, figures), ``app.cli.controller`` (export-controller), ``app.cli.campaign`` (campaign, campaign-report,
campaign-fly) and ``app.cli.serve`` (the dashboard). Each command
is a function ``run_<name>(args) -> int``. Library errors
(:class:`core.errors.MRTrackError`) are printed as one line and give exit
status 2; computing commands take ``--json PATH`` and write their result there,
and every output path is checked before anything is computed.
"""

from __future__ import annotations

from core.threads import limit_blas_threads

limit_blas_threads()  # first, before numpy loads (core.threads says why)

import argparse  # noqa: E402
import sys  # noqa: E402
from typing import Sequence  # noqa: E402

from core.errors import MRTrackError  # noqa: E402

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    from app.cli import campaign, controller, design, flight, serve
    from core import __version__

    parser = argparse.ArgumentParser(
        prog="mrtrack",
        description="Multi-rate gain-scheduled tracking controllers for rotorcraft (Antunes, Silvestre, Cunha).",
    )
    parser.add_argument("--version", action="version", version=f"mrtrack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in (serve, design, flight, controller, campaign):
        group.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except MRTrackError as exc:
        print(f"mrtrack {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file that went away or filled the disk after the checks
        print(f"mrtrack {args.command}: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
