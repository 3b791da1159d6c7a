"""The ``margins`` command: gain, phase, delay and disk margins of the frozen loops of a design family,
multi-rate beside single-rate (core.rotorcraft.margins; the definitions in core.periodic.margins)."""

from __future__ import annotations

import argparse
import math

from app.cli.common import add_design_options, check_json, sensors_of, slow_notice, weights_of, write_json
from app.cli.vehicles import add_vehicle_option
from core.text import printable


def _fmt(x: float | None, spec: str = ".3g") -> str:
    return "inf" if x is None or not math.isfinite(x) else format(x, spec)


def run_margins(args: argparse.Namespace) -> int:
    """The margins at every grid point of the mission's design and of its single-rate twin; --json writes
    {"multi": {"points": [...]}, "single": {"points": [...]}} (core.rotorcraft.margins)."""
    from core.fleet.registry import vehicle
    from core.flight.mission import load_mission
    from core.multirate.grid_margins import margins_payload
    from core.rotorcraft.design import design_for

    v = vehicle(args.vehicle or "xcell60")
    if v.name != "xcell60":  # its mission, its suite, its default weights (app.cli.vehicles)
        from app.cli.vehicles import vehicle_mission_and_suite, vehicle_weights

        weights = vehicle_weights(args, v)
        mission, suite = vehicle_mission_and_suite(args, v)
        check_json(args)
        if args.sensors == "single":
            suite = suite.single_rate()
    else:
        mission = load_mission(args.mission or "paper-ramp")
        suite = sensors_of(args)
        weights = weights_of(args, mission)
        check_json(args)
    with slow_notice("designing the multi-rate and single-rate families"):
        if v.name == "xcell60":
            multi = design_for(mission, suite, position_period=args.position_period, weights=weights)
        else:
            multi = v.design_for(mission, suite, args.position_period, weights=weights)
        single = v.family(multi.config.single_rate())  # the twin: every sensor and actuator at the base tick
    with slow_notice("computing the margins on the multipliers"):
        fm, fs = v.margins(multi), v.margins(single)
    payload = margins_payload(fm, fs)
    payload.update(vehicle=v.name, mission=mission.name, weights_preset=args.weights,
                   sensors=args.sensors, position_period_s=multi.config.position_period)
    print(f"{printable(mission.name)}, weights {printable(args.weights)}, sensors {printable(args.sensors)}: "
          "margins of the frozen loops, multi-rate / single-rate (inf: none up to the bound)")
    print("each channel: gain margin [lower, upper], delay margin [ticks], phase [deg], disk alpha")
    for a, lm, ls in zip(fm.alphas, fm.loops, fs.loops):
        print(f"gamma = {math.degrees(a):6.1f} deg  input disk margin {_fmt(lm.input_disk)} / {_fmt(ls.input_disk)}")
        for side in ("inputs", "sensors"):
            for cm, cs in zip(getattr(lm, side), getattr(ls, side)):
                print(f"  {side[:-1]:6s} {printable(cm.name, 12):9s} gain [{_fmt(cm.gain[0])}, {_fmt(cm.gain[1])}] / "
                      f"[{_fmt(cs.gain[0])}, {_fmt(cs.gain[1])}]  delay {_fmt(cm.delay_ticks, 'g')} / "
                      f"{_fmt(cs.delay_ticks, 'g')}  phase {_fmt(math.degrees(cm.phase), '.1f')} / "
                      f"{_fmt(math.degrees(cs.phase), '.1f')}  disk {_fmt(cm.disk)} / {_fmt(cs.disk)}")
    write_json(args.json, payload)
    return 0


def register(sub) -> None:
    p = sub.add_parser("margins", help="gain, phase, delay and disk margins of the frozen loops, multi-rate beside "
                                       "single-rate, at every grid point")
    p.add_argument("--mission", default=None, help="a built-in mission name or a mission TOML file (default: "
                   "paper-ramp, or with --vehicle its helix)")
    add_vehicle_option(p)
    add_design_options(p)
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_margins)
