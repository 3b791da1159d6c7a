"""The deployable controller: ``export-controller`` (the Eq. 23 controller as portable C99, core.codegen),
and what ``simulate --controller DIR`` needs to fly an export (:func:`load_export`)."""

from __future__ import annotations

import argparse
import math

from app.cli.common import add_design_options, check_json, check_output_dir, slow_notice, weights_of, write_json
from core.errors import InputError


def run_export_controller(args: argparse.Namespace) -> int:
    """Design the family (or take it from the cache) and write the C controller into --out."""
    from core.codegen import check_exportable, export_controller
    from core.codegen.build import STRICT_FLAGS, check_compiles, find_compiler
    from core.flight.mission import check_ticks, load_mission
    from core.report.progress import terminal_progress
    from core.rotorcraft.design import design_config_for, design_family

    mission = load_mission(args.mission)
    check_ticks(mission, args.base_period)
    weights = weights_of(args)
    config = design_config_for(mission, "multi", args.position_period, weights, args.base_period)
    check_exportable(config)  # before the design: a schedule the export cannot represent
    check_json(args)
    if not args.no_compile:
        find_compiler()  # before the design: the export is compiled as a check
    out = check_output_dir("--out", args.out)
    design = design_family(config, progress=terminal_progress())
    tables, paths = export_controller(design, mission, out, args.weights, args.mission)
    for p in paths:
        print(f"wrote {p}")
    nK, nym, ne, nu, h = tables.sizes
    payload = {"out": str(out), "files": [str(p) for p in paths], "design_hash": tables.design_hash,
               "mission": mission.name, "weights": args.weights, "position_period_s": config.position_period,
               "base_period_s": config.base_period,
               "sizes": {"nK": nK, "n_measured": nym, "n_regulated": ne, "n_inputs": nu, "h": h},
               "table_bytes": tables.table_bytes, "object_bytes": None}
    print(f"{mission.name}, weights {args.weights}: n_K = {nK}, h = {h} ticks of {config.base_period:g} s (GPS every "
          f"{config.position_period:g} s); tables {tables.table_bytes / 1024:.0f} KiB; design hash "
          f"{tables.design_hash[:16]}")
    if not args.no_compile:
        with slow_notice("compiling the export"):
            size = check_compiles(out)
        payload["object_bytes"] = size
        print(f"compiles cleanly with cc {' '.join(STRICT_FLAGS)} (object {size / 1024:.0f} KiB)")
    write_json(args.json, payload)
    return 0


def load_export(args: argparse.Namespace):
    """For ``simulate --controller DIR``: (the export's record, its DesignConfig, the mission to fly).

    The design options are the export's: --weights, --position-period and single-rate sensors that
    differ from it are refused (InputError); --mission defaults to the export's mission."""
    from core.codegen import design_config_from_record, read_export
    from core.codegen.build import find_compiler
    from core.flight.mission import BUILTIN_MISSIONS, load_mission
    from core.rotorcraft.presets import START_PRESET

    rec = read_export(args.controller)
    find_compiler()  # before any design: the export is compiled to fly
    config = design_config_from_record(rec.get("design", {}))
    design = rec["design"]
    named = design.get("weights_name") or ""
    if args.weights != START_PRESET and args.weights != named:
        raise InputError(f"--weights {args.weights}: the controller in {args.controller} was designed with weights "
                         f"{named or '(recorded in its coefficients.json)'}; drop --weights")
    if args.position_period != 0.4 and not math.isclose(args.position_period, config.position_period, rel_tol=1e-12):
        raise InputError(f"--position-period {args.position_period:g}: the controller in {args.controller} samples the "
                         f"position every {config.position_period:g} s; drop --position-period")
    if args.single_rate or args.sensors != "multi":
        raise InputError(f"--sensors single: the controller in {args.controller} has its own schedule (GPS every "
                         f"{config.position_period:g} s); drop it")
    source = args.mission
    if source is None:
        source = design.get("mission_source") or rec.get("mission", {}).get("name")
        if source not in BUILTIN_MISSIONS:
            from pathlib import Path

            if not source or not Path(source).is_file():
                raise InputError(f"the controller in {args.controller} was exported with mission {source!r}, which is "
                                 "not at hand: give --mission")
    return rec, config, load_mission(source)


def register(sub) -> None:
    p = sub.add_parser("export-controller",
                       help="write the Eq. 23 controller as portable C99 (header, source, coefficients.json, README)")
    p.add_argument("--mission", default="paper-ramp",
                   help="a built-in mission name or a mission TOML file: the design's phi_0 and the reference "
                        "tables exported with it (default paper-ramp)")
    add_design_options(p)
    p.add_argument("--base-period", type=float, default=0.02, metavar="SECONDS",
                   help="the base tick t_s [s] of the controller (default 0.02)")
    p.add_argument("--out", required=True, metavar="DIR", help="the folder written (created when missing)")
    p.add_argument("--no-compile", action="store_true",
                   help="skip compiling the export with the system C compiler (cc, or $CC) as a check")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_export_controller)
