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
    """Run the viser design dashboard (app/); fails when the port is taken instead of moving."""
    from app.server import serve

    return serve(args.host, args.port, args.export_dir)


def _cmd_trim(args: argparse.Namespace) -> int:
    """Trim the X-Cell 60 on a trimming trajectory (paper Sec. V.B); angles in degrees."""
    import math

    from core.rotorcraft.trim import trim

    tr = trim(args.speed, math.radians(args.gamma_deg), math.radians(args.yaw_rate_deg),
              math.radians(args.psi_ct_deg))
    d = [math.degrees(float(v)) for v in tr.u_C]
    payload = {
        "speed_mps": tr.speed,
        "gamma_deg": args.gamma_deg,
        "yaw_rate_deg_s": args.yaw_rate_deg,
        "psi_ct_deg": args.psi_ct_deg,
        "phi_deg": math.degrees(tr.phi),
        "theta_deg": math.degrees(tr.theta),
        "collective_deg": d[0],
        "lon_cyclic_deg": d[1],
        "lat_cyclic_deg": d[2],
        "tail_collective_deg": d[3],
        "main_rotor_torque_Nm": tr.main_rotor_torque,
        "induced_velocity_mps": tr.induced_velocity,
        "residual": tr.residual,
        "margins": {k: (math.degrees(v) if k != "advance ratio" else v)
                    for k, v in tr.margins().items()},
    }
    print(f"trim V = {tr.speed:g} m/s, gamma = {args.gamma_deg:g} deg, "
          f"yaw rate = {args.yaw_rate_deg:g} deg/s, psi_CT = {args.psi_ct_deg:g} deg")
    print(f"  roll phi            {payload['phi_deg']:9.4f} deg")
    print(f"  pitch theta         {payload['theta_deg']:9.4f} deg")
    print(f"  collective          {d[0]:9.4f} deg")
    print(f"  longitudinal cyclic {d[1]:9.4f} deg")
    print(f"  lateral cyclic      {d[2]:9.4f} deg")
    print(f"  tail collective     {d[3]:9.4f} deg (command; blade pitch adds "
          f"{math.degrees(tr.params.dr_trim):.2f} deg)")
    print(f"  main-rotor torque   {tr.main_rotor_torque:9.4f} N m")
    print(f"  induced velocity    {tr.induced_velocity:9.4f} m/s")
    print(f"  residual            {tr.residual:9.2e}")
    print("  envelope margins:")
    for k, v in payload["margins"].items():
        unit = "" if k == "advance ratio" else " deg"
        print(f"    {k:36s} {v:9.4f}{unit}")
    write_json(args.json, payload)
    return 0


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

    p = sub.add_parser("trim", help="trim the X-Cell 60 on a helix or line (angles in degrees)")
    p.add_argument("--speed", type=float, required=True, help="path speed V_C [m/s]")
    p.add_argument("--gamma-deg", type=float, required=True, help="flight-path angle [deg]")
    p.add_argument("--yaw-rate-deg", type=float, required=True, help="yaw rate [deg/s]")
    p.add_argument("--psi-ct-deg", type=float, default=0.0, help="yaw relative to the path [deg]")
    p.add_argument("--json", default=None, help="write the trim to this JSON file")
    p.set_defaults(func=_cmd_trim)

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
