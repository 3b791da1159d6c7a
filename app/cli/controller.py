"""The deployable controller: ``export-controller`` (the Eq. 23 controller as portable C99, core.codegen),
and what ``simulate --controller DIR`` needs to fly an export (:func:`load_export`)."""

from __future__ import annotations

import argparse
import math

from app.cli.common import (
    add_design_options,
    check_json,
    check_output_dir,
    sensors_of,
    slow_notice,
    weights_of,
    write_json,
)
from app.cli.vehicles import add_vehicle_option, not_yet, vehicle_mission_and_suite, vehicle_weights
from core.errors import InputError
from core.text import printable


def run_export_controller(args: argparse.Namespace) -> int:
    """Design the family (or take it from the cache) and write the C controller into --out."""
    from core.codegen import check_export_folder, check_exportable, export_controller
    from core.codegen.build import STRICT_FLAGS, check_compiles, find_compiler
    from core.fleet.registry import vehicle
    from core.flight.mission import check_ticks, load_mission
    from core.report.progress import terminal_progress
    from core.rotorcraft.design import DesignConfig

    v = vehicle(args.vehicle or "xcell60")
    if v.name != "xcell60":  # its mission, its suite, its default weights (app.cli.vehicles)
        not_yet(args, v, ("--base-period", args.base_period))
        weights = vehicle_weights(args, v)
        mission, suite = vehicle_mission_and_suite(args, v)
        config = v.config_for(mission, suite.single_rate() if args.sensors == "single" else suite, weights)
        if args.position_period is not None:
            config = config.with_position_period(args.position_period)
        args.mission = args.mission or mission.name
    else:
        args.mission = args.mission or "paper-ramp"
        mission = load_mission(args.mission)
        sensors = sensors_of(args)
        weights = weights_of(args, mission)  # left out: the mission's preset (paper-helix for paper-helix)
        config = DesignConfig.for_mission(mission, sensors, args.position_period, weights, args.base_period)
    check_ticks(mission, config.base_period)
    check_exportable(config)  # before the design: a schedule the export cannot represent
    check_json(args)
    if not args.no_compile:
        find_compiler()  # before the design: the export is compiled as a check
    out = check_output_dir("--out", args.out)
    check_export_folder(out, args.force)  # before the design: files of ours only, unless --force
    design = v.family(config, terminal_progress())
    tables, paths = export_controller(design, mission, out, args.weights, args.mission, args.force)
    for p in paths:
        print(f"wrote {p}")
    nK, nym, ne, nu, h = tables.sizes
    payload = {"out": str(out), "files": [str(p) for p in paths], "design_hash": tables.design_hash,
               "mission": mission.name, "weights": args.weights, "sensors": args.sensors,
               "position_period_s": config.position_period,
               "base_period_s": config.base_period,
               "sizes": {"nK": nK, "n_measured": nym, "n_regulated": ne, "n_inputs": nu, "h": h},
               "table_bytes": tables.table_bytes, "object_bytes": None}
    print(f"{printable(mission.name)}, weights {args.weights}: n_K = {nK}, h = {h} ticks of {config.base_period:g} s (GPS every "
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

    The folder is read as core.codegen.folder checks it (limits, regular files, directives, the design
    hash recomputed from the C tables); a source edited outside its tables is flown with a note. The
    design options are the export's: --weights, --position-period and single-rate sensors that
    differ from it are refused (InputError); --mission defaults to the export's mission, a mission
    file only from inside the folder (:func:`_folder_mission`)."""
    from core.codegen import design_config_from_record
    from core.codegen.build import find_compiler
    from core.codegen.export import read_export_sources
    from core.fleet.registry import VEHICLES, vehicle
    from core.flight.mission import load_mission
    rec, sources = read_export_sources(args.controller)  # the limits, the directives, the hash recomputed
    find_compiler()  # before any design: the export is compiled to fly
    if not sources.verbatim:
        print(f"note: {args.controller}/mrtrack_controller.c differs from what export-controller writes outside its "
              "tables (edited code): it is flown as it is, and its design hash covers the tables only")
    config = design_config_from_record(rec.get("design", {}))
    design = rec["design"]
    v = vehicle(design.get("vehicle", "xcell60"))  # its missions by name
    named = design.get("weights_name") or ""
    if args.weights is not None and args.weights != named:
        raise InputError(f"--weights {args.weights}: the controller in {args.controller} was designed with weights "
                         f"{named or '(recorded in its coefficients.json)'}; drop --weights")
    if args.position_period is not None and not math.isclose(args.position_period, config.position_period, rel_tol=1e-12):
        raise InputError(f"--position-period {args.position_period:g}: the controller in {args.controller} samples the "
                         f"position every {config.position_period:g} s; drop --position-period")
    if args.single_rate or args.sensors != "multi":
        given = "single" if args.single_rate else printable(args.sensors, 200)
        raise InputError(f"--sensors {given}: the controller in {args.controller} has its own schedule (GPS every "
                         f"{config.position_period:g} s); drop it")
    source = args.mission
    if source is None:
        recorded = rec.get("mission")
        source = design.get("mission_source") or (recorded.get("name") if isinstance(recorded, dict) else None)
        if not isinstance(source, str) or source not in v.missions:
            return rec, config, _folder_mission(args.controller, source)
    other = next((o.name for o in VEHICLES.values() if o is not v and source in o.missions), None)
    if other is not None:
        raise InputError(f"--mission {source!r} is the {other}'s; the controller in {args.controller} flies the {v.name} "
                         f"({', '.join(v.missions)}, or a mission TOML file)")
    return rec, config, v.mission(source) if source in v.missions else load_mission(source)


def _folder_mission(folder: str, source: object):
    """The mission file an export names (coefficients.json's mission_source), read only from inside
    the export folder: a relative path without '..', a regular file within the size limit."""
    from pathlib import Path, PurePosixPath

    from core.codegen.folder import MAX_MISSION_BYTES, read_file
    from core.flight.mission import mission_from_toml

    rule = ("a mission file of an export must lie inside its folder (a relative path without '..'); give --mission")
    if not isinstance(source, str) or not source:
        raise InputError(f"the controller in {folder} was exported with mission {source!r}, which is not at hand: "
                         "give --mission")
    rel = PurePosixPath(source)
    if rel.is_absolute() or ".." in rel.parts or "\\" in source or ":" in source:
        raise InputError(f"the controller in {folder} names the mission file {source!r} (coefficients.json's "
                         f"mission_source): {rule}")
    path = Path(folder) / rel
    if not path.resolve().is_relative_to(Path(folder).resolve()):
        raise InputError(f"the controller in {folder} names the mission file {source!r} (coefficients.json's "
                         f"mission_source), which resolves outside the folder through a link: {rule}")
    if not path.is_file() or path.is_symlink():
        raise InputError(f"the controller in {folder} was exported with mission {source!r}, which is not a file "
                         f"inside the folder: give --mission")
    data = read_file(path.parent, path.name, MAX_MISSION_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"mission file {path}: not UTF-8 text (a binary file?)") from None
    return mission_from_toml(text, source=str(path))


def register(sub) -> None:
    p = sub.add_parser("export-controller",
                       help="write the Eq. 23 controller as portable C99 (header, source, coefficients.json, README)")
    add_vehicle_option(p)
    p.add_argument("--mission", default=None,
                   help="a built-in mission name or a mission TOML file: the design's phi_0 and the reference "
                        "tables exported with it (default paper-ramp; another vehicle's helix)")
    add_design_options(p)
    p.add_argument("--base-period", type=float, default=None, metavar="SECONDS",
                   help="the base tick t_s [s] of the controller (default: the suite's, 0.02 for the built-in ones)")
    p.add_argument("--out", required=True, metavar="DIR", help="the folder written (created when missing)")
    p.add_argument("--force", action="store_true",
                   help="replace files of the export's names in --out that an earlier export did not write "
                        "(a README.md of a project, a link, a FIFO): by default they are refused")
    p.add_argument("--no-compile", action="store_true",
                   help="skip compiling the export with the system C compiler (cc, or $CC) as a check")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_export_controller)
