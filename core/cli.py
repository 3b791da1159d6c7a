"""The ``mrtrack`` command line.

Each subcommand lives in a function ``_cmd_<name>(args) -> int`` registered in
``_build_parser``. Library errors (:class:`core.errors.MRTrackError`) are
printed as one line and give exit status 2; computing subcommands take
``--json PATH`` and write their result there.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Sequence

from core.errors import MRTrackError


def write_json(path: str | None, payload: dict[str, Any]) -> None:
    """Write ``payload`` to ``path`` (if given) as indented JSON."""
    if path:
        Path(path).write_text(json.dumps(payload, indent=2) + "\n")


def _cmd_serve(args: argparse.Namespace) -> int:
    print("mrtrack serve: the dashboard is not built yet (see the dashboard issue).")
    return 1


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mrtrack",
        description="Multi-rate gain-scheduled tracking controllers for rotorcraft "
        "(Antunes, Silvestre, Cunha).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("serve", help="run the design dashboard in the browser")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--export-dir", default="exports")
    p.set_defaults(func=_cmd_serve)

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = _build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except MRTrackError as exc:
        print(f"mrtrack {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
