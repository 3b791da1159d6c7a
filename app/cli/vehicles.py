"""``mrtrack vehicles``: the vehicles the library flies (core.fleet.registry), with their inputs, missions and
sensor suites."""

from __future__ import annotations

import argparse

from app.cli.common import check_json, write_json
from core.errors import InputError


def run_vehicles(args: argparse.Namespace) -> int:
    """Each vehicle: its name (what ``--vehicle`` takes), its inputs with unit and range, its missions, its sensor
    suites and the default suite's sensors."""
    from core.fleet.registry import VEHICLES

    check_json(args)
    out = [v.describe() for v in VEHICLES.values()]
    for d in out:
        unit = d["inputs"][0]["unit"]
        inputs = ", ".join(f"{u['name']} [{u['min']:g}, {u['max']:g}]" for u in d["inputs"])
        sensors = "; ".join(f"{s['name']} ({' '.join(s['channels'])}) every {s['period_s']:g} s" for s in d["sensors"])
        print(f"{d['name']}: {d['title']}\n  inputs [{unit}]: {inputs}\n  missions: {', '.join(d['missions'])}\n"
              f"  sensor suites: {', '.join(d['suites'])}; the default ({d['suites'][0]}): t_s = {d['base_period_s']:g} s, "
              f"{sensors}")
    write_json(args.json, {"vehicles": out})
    return 0


def add_vehicle_option(p: argparse.ArgumentParser) -> None:
    """--vehicle NAME (default the helicopter: every command line means what it meant)."""
    from core.fleet.registry import VEHICLES

    p.add_argument("--vehicle", default=None, metavar="NAME",
                   help=f"the vehicle: {', '.join(VEHICLES)} (default xcell60, the paper's helicopter, or with "
                        "--controller the export's; mrtrack vehicles lists them)")


def not_yet(args: argparse.Namespace, v, *given: tuple[str, object]) -> None:
    """Refuse the helicopter-only options ``given`` (flag, value) for vehicle ``v``, by name."""
    for flag, value in given:
        if value:
            raise InputError(f"{flag}: not yet for --vehicle {v.name} (the {v.title} flies its own design and "
                             "default weights)")


def vehicle_weights(args: argparse.Namespace, v):
    """--weights for vehicle ``v``: one of its presets by name or a preset file, checked against its ranges
    (core.fleet.registry.Vehicle.load_weights); None when left out (its default weights), ``args.weights`` then
    "default" (the name the outputs record)."""
    if args.weights is None:
        args.weights = "default"
        return None
    return v.load_weights(args.weights)


def vehicle_mission_and_suite(args: argparse.Namespace, v):
    """--mission and --sensors for vehicle ``v`` (core.fleet.registry): its own mission by name (default its
    last, the helix) or a mission file, another vehicle's refused by name; its suite by name or a suite file
    checked against its channels ("multi" and "single": its default suite)."""
    from core.fleet.registry import VEHICLES
    from core.flight.mission import load_mission

    name = args.mission or v.missions[-1]
    other = next((o.name for o in VEHICLES.values() if o is not v and name in o.missions), None)
    if other is not None:
        raise InputError(f"--mission {name!r} is the {other}'s; the {v.name}'s are {', '.join(v.missions)} (or a "
                         "mission TOML file)")
    mission = v.mission(name) if name in v.missions else load_mission(name)
    if getattr(args, "single_rate", False) and args.sensors not in ("multi", "single"):
        raise InputError(f"--single-rate and --sensors {args.sensors}: give one of them")
    return mission, v.load_suite(v.suite_names[0] if args.sensors in ("multi", "single") else args.sensors)


def register(sub) -> None:
    p = sub.add_parser("vehicles", help="the vehicles: their inputs, missions and sensor suites")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_vehicles)
