"""Design commands: ``trim``, ``table1``, ``check``, ``calibrate``."""

from __future__ import annotations

import argparse
import datetime
import math
from pathlib import Path

import numpy as np

from app.cli.common import (
    add_design_options,
    check_json,
    check_output_file,
    check_range,
    sensors_of,
    weights_of,
    write_json,
)
from app.cli.vehicles import add_vehicle_option
from core.angles import GAMMA_LABEL
from core.errors import InputError
from core.text import printable


def run_trim(args: argparse.Namespace) -> int:
    """Trim the X-Cell 60 on a trimming trajectory (paper Sec. V.B); angles in degrees."""
    from core.rotorcraft.trim import trim

    check_range("--speed", args.speed, 0.0, 100.0, "m/s")
    check_range("--gamma-deg", args.gamma_deg, -89.0, 89.0, "deg")
    check_range("--yaw-rate-deg", args.yaw_rate_deg, -360.0, 360.0, "deg/s")
    check_range("--psi-ct-deg", args.psi_ct_deg, -360.0, 360.0, "deg")
    check_json(args)
    if (args.vehicle or "xcell60") != "xcell60":
        return _trim_vehicle(args)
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


def _trim_vehicle(args: argparse.Namespace) -> int:
    """``trim --vehicle NAME``: the vehicle's trim (core.fleet.registry), its attitude and inputs, the residual of
    its equations of motion; an input past its range is an InputError naming it."""
    from core.fleet.registry import vehicle

    v = vehicle(args.vehicle)
    tr = v.trim(args.speed, math.radians(args.gamma_deg), math.radians(args.yaw_rate_deg),
                math.radians(args.psi_ct_deg), "truth", v.default_params)
    payload = {"vehicle": v.name, "speed_mps": tr.speed, "gamma_deg": args.gamma_deg,
               "yaw_rate_deg_s": args.yaw_rate_deg, "psi_ct_deg": args.psi_ct_deg,
               "phi_deg": math.degrees(tr.phi), "theta_deg": math.degrees(tr.theta),
               "inputs": {u: float(x) for u, x in zip(v.inputs, tr.u_C)}, "input_unit": v.input_unit,
               "residual": tr.residual}
    print(f"{v.title}: trim V = {tr.speed:g} m/s, gamma = {args.gamma_deg:g} deg, "
          f"yaw rate = {args.yaw_rate_deg:g} deg/s, psi_CT = {args.psi_ct_deg:g} deg")
    print(f"  roll phi            {payload['phi_deg']:9.4f} deg")
    print(f"  pitch theta         {payload['theta_deg']:9.4f} deg")
    for u, x in payload["inputs"].items():
        print(f"  {u:19s} {x:9.4f} {v.input_unit}")
    print(f"  residual            {tr.residual:9.2e}")
    write_json(args.json, payload)
    return 0


def run_table1(args: argparse.Namespace) -> int:
    """Table 1: closed-loop H2 norm against the position sampling period (V = 1 m/s, level);
    --position-period is marked (and added when it is not one of the paper's periods)."""
    from core.fleet.registry import vehicle
    from core.report.payloads import ratio_text, table1_payload
    from core.rotorcraft.design import DesignConfig
    from core.rotorcraft.paper import PAPER_TABLE1, TABLE1_PERIODS

    v = vehicle(args.vehicle or "xcell60")
    if v.name != "xcell60":
        return _vehicle_table1(args, v)
    suite = sensors_of(args)
    if suite == "single":
        raise InputError("--sensors single: Table 1 varies the GPS period; give a multi-rate suite")
    check_json(args)
    config = DesignConfig(speed=1.0, position_period=args.position_period, weights=weights_of(args),
                          suite=None if suite == "multi" else suite)
    payload = table1_payload(config, tuple(sorted(set(TABLE1_PERIODS) | {config.position_period})))
    payload["weights"] = args.weights
    payload["sensors"] = args.sensors
    print(f"weights {args.weights}" + ("" if args.sensors == "multi" else f", sensors {printable(args.sensors)} (the GPS "
                                       "period varied, the other sensors kept)"))
    print("t_sp [s]   H2 norm   normalized   (paper, normalized)")
    paper = dict(zip(TABLE1_PERIODS, PAPER_TABLE1))
    for T, v, vn in zip(payload["t_sp"], payload["h2"], payload["h2_normalized"]):
        ref = f"({paper[T]:.2f}, {paper[T] / PAPER_TABLE1[0]:.4f})" if T in paper else "(not in the paper)"
        mark = "  <- --position-period" if abs(T - config.position_period) < 1e-12 else ""
        print(f"{T:7.2f}  {v:9.5f}   {vn:9.4f}    {ref}{mark}")
    twin = "t_sp = 0.02 s" if config.suite is None else "the suite's single-rate twin (every channel at t_s)"
    print(f"{twin} as a standard LTI H2 problem (scipy DARE + python-control): {payload['lti_h2']:.6f}")
    print(ratio_text(payload, digits=4))
    if "trend_max_relative_error" in payload:
        print(f"normalized trend against the paper's: largest relative difference "
              f"{payload['trend_max_relative_error']:.2%}")
    write_json(args.json, payload)
    return 0


#: the GPS periods of another vehicle's Table 1, in base ticks
VEHICLE_TABLE1_TICKS = (1, 2, 5, 10, 20, 40)


def _vehicle_table1(args: argparse.Namespace, v) -> int:
    """Table 1 on vehicle ``v`` (not the helicopter): the closed-loop H2 norm at level flight and its start
    mission's design speed against the GPS period, its default suite and weights (or --sensors), each
    normalized by the single-rate value (the GPS at the base tick)."""
    from app.cli.vehicles import vehicle_mission_and_suite, vehicle_weights

    weights = vehicle_weights(args, v)
    check_json(args)
    args.mission = None
    mission, suite = vehicle_mission_and_suite(args, v)
    if args.sensors == "single":
        raise InputError("--sensors single: Table 1 varies the GPS period; give a multi-rate suite")
    config = v.config_for(mission, suite, weights)
    if args.position_period is not None:
        config = config.with_position_period(args.position_period)
    tick = config.base_period
    periods = tuple(sorted({round(k * tick, 12) for k in VEHICLE_TABLE1_TICKS} | {config.position_period}))
    sweep = v.table1(config, periods)
    h2 = [float(x) for x in sweep.norms]
    payload = {"vehicle": v.name, "speed_m_s": config.speed, "base_period_s": tick, "t_sp": list(sweep.periods),
               "h2": h2, "h2_normalized": [x / h2[0] for x in h2], "errors": list(sweep.errors),
               "sensors": args.sensors}
    shown = f"its default suite ({v.suite_names[0]})" if args.sensors == "multi" else f"suite {printable(args.sensors)}"
    print(f"{v.title}: level flight at {config.speed:g} m/s, weights {printable(args.weights)}, {shown}")
    print("t_sp [s]   H2 norm   normalized (by t_sp = the base tick)")
    for T, x, xn in zip(payload["t_sp"], h2, payload["h2_normalized"]):
        mark = "  <- the design's GPS period" if abs(T - config.position_period) < 1e-12 else ""
        print(f"{T:7.2f}  {x:9.5f}   {xn:9.4f}{mark}")
    write_json(args.json, payload)
    return 0


def run_check(args: argparse.Namespace) -> int:
    """Theorem III.3 per grid point, dense-grid stability, the linearization property."""
    from core.fleet.registry import vehicle
    from core.flight.mission import load_mission
    from core.report.payloads import check_payload
    from core.report.progress import terminal_progress
    from core.rotorcraft.design import design_for

    v = vehicle(args.vehicle or "xcell60")
    if v.name != "xcell60":  # its mission, its suite, its default weights (app.cli.vehicles)
        from app.cli.vehicles import not_yet, vehicle_mission_and_suite, vehicle_weights

        not_yet(args, v, ("--per-tick", args.per_tick))
        weights = vehicle_weights(args, v)
        mission, suite = vehicle_mission_and_suite(args, v)
        check_json(args)
        design = v.design_for(mission, suite.single_rate() if args.sensors == "single" else suite,
                              args.position_period, terminal_progress(), weights)
    else:
        mission = load_mission(args.mission or "paper-ramp")
        sensors = sensors_of(args)
        check_json(args)
        weights = weights_of(args, mission)
        design = design_for(mission, sensors, terminal_progress(), args.position_period, weights)
    payload = check_payload(design, certify=args.certify or args.per_tick, per_tick=args.per_tick)
    payload["weights"] = args.weights
    payload["sensors"] = args.sensors
    payload["vehicle"] = v.name
    for row in payload["theorem_iii3"]:
        ok = all(row["conditions"].values())
        print(f"  gamma {row['alpha_deg']:6.1f} deg: Theorem III.3 {'holds' if ok else 'FAILS'}")
    res = payload["riccati_residuals"]
    print(f"largest Riccati residual over the grid: control "
          f"{max((r['control_max'] for r in res), default=math.nan):.1e}, "
          f"filter {max((r['filter_max'] for r in res), default=math.nan):.1e}"
          + "".join(f"; WARNING {w}" for r in res for w in r["warnings"]))
    print(f"largest closed-loop multiplier on 201 frozen alphas: {payload['dense_grid_max_multiplier']:.6f}")
    print(f"linearization mismatch, Eq. 23 controller: {payload['linearization_mismatch']:.3e}")
    print(f"linearization mismatch, naive trim-feedforward controller: {payload['naive_linearization_mismatch']:.3e}")
    vel = payload.get("velocity_implementation")  # the helicopter's only (core.report.payloads.check_payload)
    if vel is not None:
        worst, naive = vel["max_difference_m"], vel["naive_min_difference_m"]
        print(f"single-rate flights ({', '.join(vel['missions'])}): Eq. 23 and the velocity implementation (Fig. 4(b)) "
              + ("did not fly equally long" if worst is None else f"at most {worst:.1e} m apart")
              + ("" if naive is None else f"; the naive scheduler at least {naive:.3f} m away")
              + "".join(f"; the naive scheduler departed on {m}" for m in vel["naive_departed"]))
    if "certificate" in payload:
        cert = payload["certificate"]
        print(f"certificate search over {cert['systems']} frozen loops ({cert['route']}): {cert['message']}")
    write_json(args.json, payload)
    return 0


def run_calibrate(args: argparse.Namespace) -> int:
    """Fit H2 weights so that the normalized Table 1 matches a target (core.studies.calibration).
    Exit status 1 when the constraints do not hold at the best point found."""
    from core.rotorcraft.presets import load_weights, weights_to_toml
    from core.studies.calibration import FACTOR_NAMES, CalibrationTarget, calibrate

    target = CalibrationTarget.load(args.target)
    start = load_weights(args.start)
    check_json(args)
    if args.out:
        check_output_file("--out", args.out)

    def factors(ev) -> str:
        return ", ".join(f"{n} x{v:.4g}" for n, v in zip(FACTOR_NAMES, ev.factors))

    def show(k: int, ev, score: float) -> None:
        if ev.normalized is None:
            print(f"  eval {k:3d}: {factors(ev)} | {ev.status}", flush=True)
            return
        err = np.max(np.abs(np.asarray(ev.normalized) / target.normalized - 1.0))
        print(f"  eval {k:3d}: {factors(ev)} | trend error {err:.2%} | truth-model multiplier {ev.truth_radius:.3f} | "
              f"steady |p_e| {max(ev.steady_m) * 1e3:.3g} mm | {ev.status} | score {score:.3g}", flush=True)

    print(f"calibrating from preset {args.start!r} to the target {target.source} "
          f"(normalized {', '.join(f'{v:.4f}' for v in target.normalized)})", flush=True)
    res = calibrate(target, start, max_evaluations=args.max_evaluations, progress=show)
    rep = res.report()
    a, c = rep["achieved"], rep["constraints"]
    trend = ", ".join(f"{v:.4f}" for v in a["normalized_table1"])
    limits = (f"truth-model multiplier {a['truth_model_max_multiplier']:.3f} (< {c['truth_model_max_multiplier_limit']}), "
              f"steady |p_e| {max(a['steady_p_e_m']) * 1e3:.3g} mm (< {c['steady_p_e_limit_m'] * 1e3:g} mm)")
    print(f"{res.message}; {res.evaluations} evaluations in {res.seconds:.0f} s")
    print(f"achieved  {trend} (largest relative error {a['shape_max_relative_error']:.2%})")
    print(f"constraints: {limits}: {'both hold' if a['feasible'] else 'NOT MET'}")
    if args.out:
        comment = (
            f"Produced by `mrtrack calibrate --target {args.target} --start {args.start}` on "
            f"{datetime.date.today().isoformat()}\n"
            f"({res.evaluations} evaluations, {res.seconds:.0f} s; core.studies.calibration says how).\n"
            f"From the {args.start!r} preset: {factors(res.best)}.\n"
            f"Target ({target.source}), normalized Table 1: {', '.join(f'{v:.4f}' for v in target.normalized)}\n"
            f"Achieved: {trend} (largest relative error {a['shape_max_relative_error']:.2%}).\n"
            f"Constraints on {', '.join(res.missions)}: {limits}."
        )
        Path(args.out).write_text(weights_to_toml(res.weights, comment))
        print(f"wrote {args.out}")
    write_json(args.json, rep)
    return 0 if a["feasible"] else 1


def register(sub) -> None:
    p = sub.add_parser("trim", help="trim a vehicle (the X-Cell 60 by default) on a helix or line (angles in degrees)")
    add_vehicle_option(p)
    p.add_argument("--speed", type=float, required=True, help="path speed V_C [m/s]")
    p.add_argument("--gamma-deg", type=float, required=True,
                   help=f"{GAMMA_LABEL}: the design's scheduling variable alpha")
    p.add_argument("--yaw-rate-deg", type=float, required=True, help="yaw rate [deg/s]")
    p.add_argument("--psi-ct-deg", type=float, default=0.0, help="yaw relative to the path [deg]")
    p.add_argument("--json", default=None, help="write the trim to this JSON file")
    p.set_defaults(func=run_trim)

    p = sub.add_parser("table1", help="reproduce Table 1: H2 norm against the position sampling period")
    add_vehicle_option(p)
    add_design_options(p)
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_table1)

    p = sub.add_parser("check", help="Theorem III.3, dense-grid stability, the linearization property and the "
                       "velocity implementation (Sec. IV.B)")
    p.add_argument("--mission", default=None, help="the mission whose design family is checked (default: paper-ramp, "
                   "or with --vehicle its helix)")
    add_vehicle_option(p)
    add_design_options(p)
    p.add_argument("--certify", action="store_true",
                   help="also search a common Lyapunov certificate for the frozen loops (grid and midpoints)")
    p.add_argument("--per-tick", action="store_true",
                   help="with --certify: one Lyapunov matrix per tick instead of per period (not bisected; minutes)")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_check)

    p = sub.add_parser("calibrate", help="fit H2 weights to a normalized Table 1 (default: the paper's)")
    p.add_argument("--target", default="paper", help="'paper' or a TOML file with periods = [...] and h2 = [...]")
    p.add_argument("--start", default="default", help="the preset (name or file) whose factors are fitted")
    p.add_argument("--max-evaluations", type=int, default=150)
    p.add_argument("--out", default=None, help="write the fitted weights as a preset TOML file")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_calibrate)
