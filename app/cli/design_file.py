"""The ``export-design`` command: a design family's plants and controllers as a MATLAB ``.mat`` or numpy
``.npz`` file (core.rotorcraft.design_objects; the fields in docs/design-export.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.cli.common import add_design_options, check_json, check_output_file, sensors_of, slow_notice, weights_of, write_json
from app.cli.vehicles import add_vehicle_option
from core.errors import InputError
from core.text import printable


def run_export_design(args: argparse.Namespace) -> int:
    """Design the family (or take it from the cache) and write its systems to --out."""
    from core.fleet.registry import vehicle
    from core.flight.mission import load_mission
    from core.multirate.design_objects import DESIGN_SUFFIXES, write_design
    from core.rotorcraft.design import design_for

    out = Path(args.out)
    if out.suffix not in DESIGN_SUFFIXES:
        raise InputError(f"--out {printable(args.out)}: the name must end in {' or '.join(DESIGN_SUFFIXES)}")
    v = vehicle(args.vehicle or "xcell60")
    if v.name != "xcell60":  # its mission, its suite, its weights (app.cli.vehicles)
        from app.cli.vehicles import vehicle_mission_and_suite, vehicle_weights

        weights = vehicle_weights(args, v)
        mission, suite = vehicle_mission_and_suite(args, v)
        if args.sensors == "single":
            suite = suite.single_rate()
    else:
        mission = load_mission(args.mission or "paper-ramp")
        suite = sensors_of(args)
        weights = weights_of(args, mission)
    check_output_file("--out", out)
    check_json(args)
    with slow_notice("designing the family"):
        if v.name == "xcell60":
            family = design_for(mission, suite, position_period=args.position_period, weights=weights)
        else:
            family = v.design_for(mission, suite, args.position_period, weights=weights)
    write_design(family, out, v.linearize)
    cfg, sch = family.config, family.schedule
    print(f"wrote {out}: {len(family.alphas)} grid points of {printable(mission.name)}, weights "
          f"{printable(args.weights)}, h = {sch.h} ticks of {cfg.base_period:g} s")
    write_json(args.json, {"out": str(out), "vehicle": v.name, "mission": mission.name, "weights": args.weights,
                           "sensors": args.sensors, "position_period_s": cfg.position_period, "base_period_s": cfg.base_period,
                           "grid_points": len(family.alphas), "h": sch.h})
    return 0


def register(sub) -> None:
    p = sub.add_parser("export-design",
                       help="write the design family's plants and controllers as a MATLAB .mat or numpy .npz file")
    p.add_argument("--mission", default=None,
                   help="a built-in mission name or a mission TOML file: the design's phi_0 (default paper-ramp, or "
                        "with --vehicle its helix)")
    add_vehicle_option(p)
    add_design_options(p)
    p.add_argument("--out", required=True, metavar="FILE.mat|FILE.npz",
                   help="the file written: its fields in docs/design-export.md")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_export_design)
