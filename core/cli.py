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


def _cmd_table1(args: argparse.Namespace) -> int:
    """Table 1: closed-loop H2 norm against the position sampling period (V = 1 m/s, level)."""
    from core.report import table1_payload

    payload = table1_payload()
    print("t_sp [s]   H2 norm   (paper)")
    for T, v, ref in zip(payload["t_sp"], payload["h2"], payload["paper_h2"]):
        print(f"{T:7.2f}  {v:9.5f}   ({ref:.2f})")
    print(f"t_sp = 0.02 s as a standard LTI H2 problem (scipy DARE + python-control): {payload['lti_h2']:.6f}")
    print(f"ratio h2(0.4)/h2(0.02) = {payload['ratio_last_first']:.4f} (paper: {payload['paper_ratio_last_first']:.4f})")
    write_json(args.json, payload)
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    """Fly a mission on the truth model under the Eq. 23 controller."""
    from core.mission import load_mission
    from core.report import design_for, run_summary, terminal_progress
    from core.simulate import SimSettings, simulate

    mission = load_mission(args.mission)
    design = design_for(mission, args.sensors, terminal_progress())
    run = simulate(design, mission, SimSettings(noise=args.noise, seed=args.seed))
    payload = run_summary(run, mission, design.trims[0].params.u_max)
    if args.out:
        out = Path(args.out)
        run.save(out.with_suffix(""))
        print(f"wrote {out.with_suffix('.npz')} and {out.with_suffix('.json')}")
    print(f"{mission.name}, {args.sensors}-rate sensors{', noise' if args.noise else ''}: status {payload['status']}")
    for i, seg in enumerate(payload["segments"]):
        if seg["p_e_m"] is not None:
            print(f"  segment {i} ({seg['kind']}): |p_e| {seg['p_e_m']:.4g} m, |psi_e| {seg['psi_e_deg']:.4g} deg (last 2 s)")
    print(f"  peak |p_E| {payload['peak_p_E_m']:.4g} m; peak actuator use "
          + ", ".join(f"{v:.0%}" for v in payload["peak_actuator_fraction"]))
    print(f"  design {payload['design_s']:.2f} s, simulation {payload['simulate_s']:.2f} s")
    write_json(args.json, payload)
    return 0 if run.status == "ok" else 1


def _cmd_check(args: argparse.Namespace) -> int:
    """Theorem III.3 per grid point, dense-grid stability, the linearization property."""
    from core.mission import load_mission
    from core.report import check_payload, design_for, terminal_progress

    design = design_for(load_mission(args.mission), "multi", terminal_progress())
    payload = check_payload(design, certify=args.certify or args.per_tick, per_tick=args.per_tick)
    for row in payload["theorem_iii3"]:
        ok = all(row["conditions"].values())
        print(f"  gamma {row['alpha_deg']:6.1f} deg: Theorem III.3 {'holds' if ok else 'FAILS'}")
    res = payload["riccati_residuals"]
    print(f"largest Riccati residual over the grid: control {max((r['control_max'] for r in res), default=float('nan')):.1e}, "
          f"filter {max((r['filter_max'] for r in res), default=float('nan')):.1e}" + "".join(f"; WARNING {w}" for r in res for w in r["warnings"]))
    print(f"largest closed-loop multiplier on 201 frozen alphas: {payload['dense_grid_max_multiplier']:.6f}")
    print(f"linearization mismatch, Eq. 23 controller: {payload['linearization_mismatch']:.3e}")
    print(f"linearization mismatch, naive trim-feedforward controller: {payload['naive_linearization_mismatch']:.3e}")
    if "certificate" in payload:
        cert = payload["certificate"]
        print(f"certificate search over {cert['systems']} frozen loops ({cert['route']}): {cert['message']}")
    write_json(args.json, payload)
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    """Figs. 6-8 analogs and Table 1 as PNG/PDF (and CSV) in --out."""
    from core.report import figures, terminal_progress

    for p in figures(args.out, terminal_progress()):
        print(f"wrote {p}")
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

    p = sub.add_parser("table1", help="reproduce Table 1: H2 norm against the position sampling period")
    p.add_argument("--json", default=None)
    p.set_defaults(func=_cmd_table1)

    p = sub.add_parser("simulate", help="fly a mission on the truth model")
    p.add_argument("--mission", default="paper-ramp", help="a built-in mission name or a mission TOML file")
    p.add_argument("--sensors", choices=("multi", "single"), default="multi")
    p.add_argument("--noise", action="store_true", help="add the paper's sensor noise")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="save the run as OUT.npz + OUT.json")
    p.add_argument("--json", default=None)
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("check", help="Theorem III.3, dense-grid stability and the linearization property")
    p.add_argument("--mission", default="paper-ramp", help="the mission whose design family is checked")
    p.add_argument("--certify", action="store_true", help="also search a common Lyapunov certificate for the frozen loops (grid and midpoints)")
    p.add_argument("--per-tick", action="store_true",
                   help="with --certify: one Lyapunov matrix per tick instead of per period (not bisected; minutes)")
    p.add_argument("--json", default=None)
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("figures", help="Figs. 6-8 analogs and Table 1 as PNG/PDF")
    p.add_argument("--out", default="figures")
    p.set_defaults(func=_cmd_figures)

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
