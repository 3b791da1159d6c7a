"""Flight commands: ``simulate``, ``sweep``, ``figures``."""

from __future__ import annotations

import argparse
import math

from app.cli.common import (
    add_design_options,
    check_json,
    check_output_dir,
    check_output_file,
    check_run_output,
    sensors_of,
    slow_notice,
    weights_of,
    write_json,
)
from app.cli.vehicles import add_vehicle_option, vehicle_mission_and_suite, vehicle_weights
from core.errors import InputError
from core.rotorcraft.model_error import ModelError
from core.text import printable


def run_simulate(args: argparse.Namespace) -> int:
    """Fly a mission on the truth model under the Eq. 23 controller."""
    from core.flight.mission import check_ticks, load_mission
    from core.flight.simulate import SimSettings, simulate
    from core.report.payloads import run_summary
    from core.report.progress import terminal_progress
    from core.rotorcraft.design import design_for
    from core.rotorcraft.paper import PAPER_INPUT_NAMES

    loaded = None
    if args.controller:  # the export's design options, its mission by default (app.cli.controller); its vehicle
        from app.cli.controller import load_export

        loaded = load_export(args)
        exported = loaded[0]["design"].get("vehicle", "xcell60")
        if args.vehicle is not None and args.vehicle != exported:
            raise InputError(f"--vehicle {printable(args.vehicle, 40)}: the controller in {args.controller} flies the "
                             f"{exported}; drop --vehicle")
        args.vehicle = exported
    if (args.vehicle or "xcell60") != "xcell60":
        return _simulate_vehicle(args, loaded)
    if loaded is not None:
        from core.rotorcraft.design import design_family

        export, config, mission = loaded
        check_ticks(mission, config.base_period)
    else:
        if args.compare:
            raise InputError("--compare compares an exported C controller with the Python one: give --controller DIR")
        mission = load_mission(args.mission or "paper-ramp")
        suite = sensors_of(args)  # a suite file read and checked before any design
        check_ticks(mission, 0.02 if isinstance(suite, str) else suite.base_period)  # before the design, not after
    check_json(args)
    stem = check_run_output(args.out)
    weights = None if args.controller else weights_of(args, mission)
    error = ModelError.parse(args.model_error)
    sensors = "single" if args.single_rate else args.sensors
    if args.controller:
        design = design_family(config, progress=terminal_progress())
        weights_name = export["design"].get("weights_name") or "as exported"
    else:
        design = design_for(mission, suite, terminal_progress(), args.position_period, weights)
        weights_name = args.weights
    params = design.trims[0].params
    truth = error.apply(params) if error else None
    # the noise of the suite's sensors, per channel (without a suite: the paper's, which the built-in suites hold)
    settings = SimSettings(noise=args.noise, seed=args.seed, truth_params=truth, noise_std=design.config.sensor_noise)
    controller = None
    if args.controller:
        from core.codegen.build import CController

        with slow_notice(f"compiling {args.controller} (once per content: later runs load the library)"):
            controller = CController(args.controller)
    with slow_notice(f"flying {mission.name} (the first flight on this machine compiles the flight loop; "
                     "later runs load it from the cache)"):
        run = simulate(design, mission, settings, controller=controller)
    payload = run_summary(run, mission, params.u_max)
    payload.update(weights=weights_name, sensors=sensors, position_period_s=design.config.position_period,
                   model_error=str(error))
    if stem is not None:
        npz, js = run.save(stem)
        ticks, fixes = run.save_csv(stem)
        print(f"wrote {npz}, {js}, {ticks} and {fixes}")
    said = f"{sensors}-rate sensors" if sensors in ("multi", "single") else f"sensors {printable(sensors)}"
    print(f"{printable(mission.name)}, {said}{', noise' if args.noise else ''}, weights {weights_name}"
          f"{f', model error {error}' if error else ''}"
          f"{f', C controller {args.controller} (design hash {controller.design_hash[:16]})' if controller else ''}"
          f": status {payload['status']}")
    if controller is not None:
        payload["controller"] = _controller_report(args, design, mission, settings, controller, run)
    _print_run(payload, PAPER_INPUT_NAMES)
    write_json(args.json, payload)
    return 0 if run.status == "ok" else 1


def _print_run(payload: dict, inputs) -> None:
    """The lines of a flight's summary (core.report.payloads.run_summary) after its title: each segment's steady
    errors, the peaks of |p_E| and of each input's use, the times."""
    for i, seg in enumerate(payload["segments"]):
        if seg["p_e_m"] is not None:
            print(f"  segment {i + 1} ({seg['kind']}): |p_e| {seg['p_e_m']:.4g} m, |psi_e| {seg['psi_e_deg']:.4g} deg "
                  "(last 2 s)")
    if any(seg["p_e_m"] == 0.0 or seg["psi_e_deg"] == 0.0 for seg in payload["segments"]):
        print(f"  (0: at most {payload['round_off']:g}, the computation's round-off: a noise-free flight starts "
              "on its reference)")
    print(f"  peak |p_E| {payload['peak_p_E_m']:.4g} m; peak actuator use (of the range) "
          + ", ".join(f"{name} {v:.0%}" for name, v in zip(inputs, payload["peak_actuator_fraction"])))
    print(f"  design {payload['design_s']:.2f} s, simulation {payload['simulate_s']:.2f} s")


def _simulate_vehicle(args: argparse.Namespace, loaded=None) -> int:
    """``simulate --vehicle NAME`` for a vehicle besides the helicopter (core.fleet.registry): its mission (a name
    of its own or a file), its sensor suite, its design family for the mission, then the same flight; with
    ``loaded`` (app.cli.controller.load_export of --controller) the export's design and mission, flown by its C
    controller."""
    from core.fleet.registry import vehicle
    from core.flight.mission import check_ticks
    from core.flight.simulate import SimSettings, simulate
    from core.report.payloads import run_summary
    from core.report.progress import terminal_progress

    v = vehicle(args.vehicle)
    weights = None if loaded is not None else vehicle_weights(args, v)  # an export flies its own tables
    error = v.model_error(args.model_error)  # its own parameter names (mrtrack vehicles lists the vehicles)
    if loaded is None:
        if args.compare:
            raise InputError("--compare compares an exported C controller with the Python one: give --controller DIR")
        mission, suite = vehicle_mission_and_suite(args, v)
        if args.single_rate or args.sensors == "single":
            suite = suite.single_rate()
        check_ticks(mission, suite.base_period)
    else:
        _rec, config, mission = loaded
        check_ticks(mission, config.base_period)
    check_json(args)
    stem = check_run_output(args.out)
    if loaded is None:
        design = v.design_for(mission, suite, args.position_period, terminal_progress(), weights)
    else:
        design = v.family(config, terminal_progress())
    truth = error.apply(design.trims[0].params) if error else None
    settings = SimSettings(noise=args.noise, seed=args.seed, truth_params=truth, noise_std=design.config.sensor_noise)
    controller = None
    if loaded is not None:
        from core.codegen.build import CController

        with slow_notice(f"compiling {args.controller} (once per content: later runs load the library)"):
            controller = CController(args.controller)
    with slow_notice(f"flying {mission.name} (the first flight on this machine compiles the flight loop; "
                     "later runs load it from the cache)"):
        run = simulate(design, mission, settings, controller=controller)
    _lo, hi = v.input_limits(design.trims[0].params)
    payload = run_summary(run, mission, hi)
    payload.update(vehicle=v.name, sensors=args.sensors, position_period_s=design.config.position_period)
    if controller is not None:
        payload["controller"] = _controller_report(args, design, mission, settings, controller, run)
    if stem is not None:
        npz, js = run.save(stem)
        ticks, fixes = run.save_csv(stem)
        print(f"wrote {npz}, {js}, {ticks} and {fixes}")
    print(f"{printable(mission.name)} on the {v.title}, GPS every {design.config.position_period:g} s"
          f"{', noise' if args.noise else ''}"
          f"{f', C controller {args.controller} (design hash {controller.design_hash[:16]})' if controller else ''}"
          f": status {payload['status']}")
    _print_run(payload, v.inputs)
    write_json(args.json, payload)
    return 0 if run.status == "ok" else 1


def _controller_report(args, design, mission, settings, controller, run) -> dict:
    """With --controller: whether the export is this library's design of its options (the hash of the
    tables), and with --compare the Python flight's difference from the C one."""
    import numpy as np

    from core.codegen import controller_tables
    from core.flight.simulate import simulate

    ours = controller_tables(design, mission).design_hash
    out = {"folder": args.controller, "design_hash": controller.design_hash, "library": str(controller.library),
           "same_as_python_design": ours == controller.design_hash}
    if ours != controller.design_hash:
        print(f"  note: the export's tables differ from this library's design of the same options (design hash "
              f"{ours[:16]}): the export is flown as it is")
    if args.compare:
        ref = simulate(design, mission, settings)
        n = min(len(ref.t), len(run.t))
        dx = float(np.max(np.abs(ref.x[:n, 6:9] - run.x[:n, 6:9]))) if n else math.nan
        du = float(np.max(np.abs(ref.u[:n] - run.u[:n]))) if n else math.nan
        out.update(python_status=ref.status, python_ticks=len(ref.t), c_ticks=len(run.t), max_position_difference_m=dx,
                   max_command_difference_rad=du)
        unit = run.meta["units"]["u"]
        print(f"  against the Python controller ({ref.status}, {len(ref.t)} ticks): largest position difference "
              f"{dx:.3g} m, largest command difference {du:.3g} {unit} over {n} ticks")
    return out


def run_sweep(args: argparse.Namespace) -> int:
    """Flight metrics against one sensor's period (--sensor, default the GPS), multi-rate and single-rate
    (core.studies.sweep)."""
    from core.flight.mission import load_mission
    from core.report.progress import terminal_progress
    from core.studies.sweep import position_period_sweep

    try:
        periods = tuple(float(v) for v in args.position_periods.split(",") if v.strip())
    except ValueError:
        raise InputError(f"--periods {args.position_periods[:80]!r} must be comma-separated seconds") from None
    if (args.vehicle or "xcell60") != "xcell60":
        from core.fleet.registry import vehicle

        v = vehicle(args.vehicle)
        weights = vehicle_weights(args, v)
        if args.sensors == "single":
            raise InputError("--sensors single: the sweep flies the single-rate twin of the suite as its reference; "
                             "give a multi-rate suite")
        mission, suite = vehicle_mission_and_suite(args, v)
    else:
        mission = load_mission(args.mission or "paper-ramp")
        suite = _multi_rate(args, "sweep flies the single-rate twin of the suite as its reference")
        weights = weights_of(args, mission)
    check_json(args)
    if args.figure:
        check_output_file("--figure", args.figure)
    payload = position_period_sweep(mission, periods, weights, noise=args.noise, seeds=args.seeds,
                                    progress=terminal_progress("sweep"), suite=suite, sensor=args.sensor,
                                    vehicle=args.vehicle or "xcell60")
    payload["weights_preset"] = args.weights
    payload["sensors"] = args.sensors
    sensor = printable(payload["sensor"], 60)
    gps = _swept_gps(payload)
    noise = f"sensor noise, {args.seeds} seed(s): mean (std)" if args.noise else "noise-free"
    print(f"{printable(mission.name)}, weights {args.weights}, sensors {printable(args.sensors)}, {noise}")
    print(f"swept: the period of sensor {sensor} ({' '.join(printable(c, 30) for c in payload['sensor_channels'])}), "
          "every other sensor as the suite has it; single-rate: the suite's twin")
    print(f"{'t_sp [s]' if gps else 'T [s]':>8} | H2 norm | peak |p_E| m multi / single | "
          "RMS |p_E| m multi / single | RMS |psi_E| deg multi / single")

    def cell(d: dict, key: str) -> str:
        return f"{d[key]['mean']:.4f} ({d[key]['std']:.4f})" if args.noise else f"{d[key]['mean']:.4f}"

    for r in payload["rows"]:
        m, sg = r["multi"], r["single"]
        bad = sorted({s for s in m["status"] + sg["status"] if s != "ok"})
        print(f"{r['period_s']:8.2f} | {m['h2_norm']:.4f} | {cell(m, 'peak_p_E_m')} / {cell(sg, 'peak_p_E_m')} | "
              f"{cell(m, 'rms_p_E_m')} / {cell(sg, 'rms_p_E_m')} | {cell(m, 'rms_psi_E_deg')} / {cell(sg, 'rms_psi_E_deg')}"
              + (f" | status {', '.join(bad)}" if bad else ""))
    print(f"{payload['seconds']:.1f} s")
    if args.figure:
        _sweep_figure(payload).savefig(args.figure, dpi=120)
        print(f"wrote {args.figure}")
    write_json(args.json, payload)
    return 0


def _swept_gps(payload: dict) -> bool:
    """Whether a sweep's payload swept the GPS: the sensor that measures the position x
    (core.rotorcraft.sensors.POSITION_CHANNEL)."""
    from core.rotorcraft.sensors import POSITION_CHANNEL

    return POSITION_CHANNEL in payload["sensor_channels"]


def _sweep_figure(payload: dict):
    """core.report.figures.sweep_figure of the sweep, drawn against the swept sensor's period: for the GPS as
    it is, for any other sensor with its name on the axis and in the title."""
    from core.report.figures import sweep_figure

    if _swept_gps(payload):
        return sweep_figure(payload)
    fig = sweep_figure({**payload, "rows": [{**r, "position_period_s": r["period_s"]} for r in payload["rows"]]})
    name = printable(payload["sensor"], 40)
    fig.axes[-1].set_xlabel(f"sampling period of sensor {name} [s]")
    fig.suptitle(fig.get_suptitle().replace("GPS-period sweep", f"{name}-period sweep"), fontsize=11)
    return fig


def run_figures(args: argparse.Namespace) -> int:
    """Figs. 6-8 analogs and Table 1 as PNG/PDF (and CSV) in --out."""
    from core.report.paper_figures import figures
    from core.report.progress import terminal_progress
    from core.rotorcraft.presets import weights_for

    suite = _multi_rate(args, "figures compare the suite with its single-rate twin")
    check_output_dir("--out", args.out)
    # --weights left out: each mission its own preset (core.rotorcraft.presets.preset_for), as the library designs it
    helix = None if args.weights is not None else weights_for("paper-helix")
    for p in figures(args.out, terminal_progress(), weights_of(args, "paper-ramp"), args.position_period, helix,
                     suite=suite):
        print(f"wrote {p}")
    return 0


def _multi_rate(args: argparse.Namespace, why: str):
    """The suite of --sensors for a command that compares it with its single-rate twin: None for "multi" (the
    paper's), a SensorSuite otherwise; "single" refused, saying ``why``."""
    suite = sensors_of(args)
    if suite == "single":
        raise InputError(f"--sensors single: the {why}; give a multi-rate suite")
    return None if suite == "multi" else suite


def run_reproduce(args: argparse.Namespace) -> int:
    """The reproduction document: every table and figure of the paper's results, into --out."""
    from core.report.progress import terminal_progress
    from core.report.reproduction import write_reproduction

    check_output_dir("--out", args.out)
    for p in write_reproduction(args.out, terminal_progress("reproduce")):
        print(f"wrote {p}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("simulate", help="fly a mission on the truth model")
    add_vehicle_option(p)
    p.add_argument("--mission", default=None,
                   help="a built-in mission name or a mission TOML file (default paper-ramp; with --controller, "
                        "the export's mission)")
    p.add_argument("--single-rate", action="store_true", help="the same as --sensors single")
    add_design_options(p)
    p.add_argument("--noise", action="store_true", help="add the sensor noise (the suite's: the paper's for the "
                                                          "built-in suites)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--model-error", default="", metavar="SPEC",
                   help="fly a truth model that differs from the design's, e.g. mass=+10%%,Ixx=-15%%,S_x=+0.02,cg_z=+0.01 "
                        "(the helicopter's names); --vehicle hummingbird: mass, Ixx, Iyy, Izz, k_eta, k_m, k_d, k_z, "
                        "c_Dx, c_Dy, c_Dz, tau_m")
    p.add_argument("--controller", default=None, metavar="DIR",
                   help="fly the C controller exported into DIR (mrtrack export-controller) in place of the Python "
                        "one: compiled with the system C compiler (cc, or $CC), cached under $MRTRACK_CACHE; the "
                        "design options are the export's")
    p.add_argument("--compare", action="store_true",
                   help="with --controller: fly the Python controller too and print the largest differences")
    p.add_argument("--out", default=None, help="save the run as OUT.npz + OUT.json, and as OUT.csv (one row per tick) "
                   "+ OUT.gps.csv (one row per position fix)")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_simulate)

    p = sub.add_parser("sweep", help="flight metrics against one sensor's period (the GPS's by default), multi-rate "
                                     "(the suite's other sensors kept) and single-rate")
    add_vehicle_option(p)
    p.add_argument("--mission", default=None, help="a built-in mission name or a mission TOML file (default paper-ramp; "
                                                   "another vehicle's helix)")
    p.add_argument("--sensor", default=None, metavar="NAME",
                   help="the sensor of the suite whose period is swept (default: its GPS, the sensor that measures x; "
                        "mrtrack sensors show NAME lists a suite's sensors)")
    p.add_argument("--periods", "--position-periods", dest="position_periods", default="0.02,0.04,0.1,0.2,0.4,1,2",
                   metavar="T1,T2,...", help="the swept sensor's periods [s], each a multiple of the suite's base tick "
                                             "(0.02 s for the built-in suites)")
    p.add_argument("--noise", action="store_true", help="add the sensor noise (the suite's)")
    p.add_argument("--seeds", type=int, default=1, help="noise seeds 0..N-1 per period (with --noise)")
    add_design_options(p, period=False)
    p.add_argument("--figure", default=None, help="save the sweep figure (PNG or PDF by the suffix)")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_sweep)

    p = sub.add_parser("figures", help="Figs. 6-8 analogs and Table 1 as PNG/PDF")
    add_design_options(p)
    p.add_argument("--out", default="figures")
    p.set_defaults(func=run_figures)

    p = sub.add_parser("reproduce", help="the reproduction document: Table 1, the sweep, noise rejection, "
                                         "model error, flights and checks as Markdown, with the figures")
    p.add_argument("--out", default="docs/reproduction", help="the folder written (default docs/reproduction)")
    p.set_defaults(func=run_reproduce)
