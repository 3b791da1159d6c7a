"""The reproduction document's quadrotor section: the paper's method on the second vehicle (core.fleet.registry's
``hummingbird``), beside the helicopter's numbers of the sections before it.

Its numbers (:func:`quadrotor_numbers`), every one computed here and recomputed by the document's test:

- the closed-loop H2 norm against the GPS period at level flight (core.quadrotor.family.table1), normalized by
  its value with the GPS at the base tick;
- multi-rate (the default suite, GPS every 0.2 s) against single-rate flights on quad-ramp and quad-helix,
  noise-free and with the sensor noise (seed 0, as the helicopter's flights);
- noise rejection (core.studies.noise_rejection: the noisy flight minus the noise-free one, the worst over the
  seeds), multi-rate and single-rate;
- the design checks: Theorem III.3 at every grid point, the Riccati residuals, the largest multiplier of the
  frozen loops on 201 angles, and the linearization property (Eq. 23 against the naive trim feedforward,
  core.studies.checks.linearization_mismatch).
"""

from __future__ import annotations

from typing import Callable

__all__ = ["quadrotor_numbers", "render_quadrotor", "QUAD_MISSIONS"]

QUAD_MISSIONS = ("quad-ramp", "quad-helix")
#: the GPS periods of the quadrotor's H2-norm table [s]: 1 to 40 ticks of 0.01 s
QUAD_TABLE1_PERIODS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.4)


def quadrotor_numbers(seeds: tuple[int, ...], say: Callable[[str], None] = lambda _s: None) -> dict:
    """The section's numbers (module docstring); ``seeds`` those of the noise rejection."""
    import numpy as np

    from core.fleet.registry import input_max, vehicle
    from core.flight.metrics import flight_metrics
    from core.flight.simulate import SimSettings, simulate
    from core.quadrotor.family import table1
    from core.report.payloads import check_payload
    from core.studies.noise_rejection import noise_rejection

    v = vehicle("hummingbird")
    say("quadrotor: designs and H2 norms")
    config = v.config_for(v.mission(QUAD_MISSIONS[-1]))
    fams = {"multi": v.family(config), "single": v.family(config.single_rate())}
    sweep = table1(config, QUAD_TABLE1_PERIODS)
    h2 = [float(x) for x in sweep.norms]
    out: dict = {"gps_period_s": config.position_period, "base_period_s": config.base_period,
                 "speed_m_s": config.speed, "table1": {"t_sp": list(sweep.periods), "h2": h2,
                                                       "h2_normalized": [x / h2[0] for x in h2]}}
    say("quadrotor: flights and noise rejection")
    flights: dict = {}
    for mname in QUAD_MISSIONS:
        mission = v.mission(mname)
        for sensors, fam in fams.items():
            row = {}
            for label, settings in (("noise_free", SimSettings(noise_std=config.sensor_noise)),
                                    ("noise", SimSettings(noise=True, seed=0, noise_std=config.sensor_noise))):
                m = flight_metrics(simulate(fam, mission, settings), input_max(fam), mission.duration)
                row[label] = {"ok": m.status == "ok", "rms_p_E_m": m.rms_p_E_m, "peak_p_E_m": m.peak_p_E_m,
                              "peak_actuator_pct": max(m.peak_actuator_pct)}
            r = noise_rejection(fam, mission, seeds)
            row["noise_rejection"] = {"rate_dev_deg_s": np.max(r.rate_dev_deg_s, axis=0).tolist(),
                                      "attitude_dev_deg": np.max(r.attitude_dev_deg, axis=0).tolist(),
                                      "rms_p_E_m": float(np.mean(r.rms_p_E_m)), "ok": bool(r.worst()["ok"])}
            flights[f"{mname} {sensors}"] = row
    out["flights"] = flights
    say("quadrotor: design checks")
    p = check_payload(fams["multi"])  # as `mrtrack check --vehicle hummingbird` computes them
    out["checks"] = {"grid_points": len(p["theorem_iii3"]),
                     "theorem_holds": sum(all(r["conditions"].values()) for r in p["theorem_iii3"]),
                     "riccati_residual": max(max(r["control_max"], r["filter_max"]) for r in p["riccati_residuals"]),
                     **{k: p[k] for k in ("dense_grid_max_multiplier", "linearization_mismatch",
                                          "naive_linearization_mismatch")}}
    return out


def render_quadrotor(n: dict, f: Callable[[float, int], str], e: Callable[[float], str],
                     seeds: tuple[int, ...]) -> str:
    """The section's Markdown from the document's numbers ``n`` (its ``quadrotor`` entry, and the helicopter's
    entries it is set beside); ``f``, ``e``: the document's number formats."""
    q = n["quadrotor"]
    t = q["table1"]
    gps = q["gps_period_s"]
    rows_t1 = "\n".join(f"| {T:g}{' (the design)' if abs(T - gps) < 1e-12 else ''} | {f(h, 5)} | {f(hn, 4)} |"
                        for T, h, hn in zip(t["t_sp"], t["h2"], t["h2_normalized"]))
    heli_ratio = n["table1"]["paper-calibrated"]["ratio_last_first"]
    fl = ["| mission | design | RMS \\|p_E\\| noise-free [m] | RMS \\|p_E\\| with noise [m] | peak actuator use "
          "[% of max] |", "|---|---|---|---|---|"]
    for mname in QUAD_MISSIONS:
        for sensors in ("multi", "single"):
            r = q["flights"][f"{mname} {sensors}"]
            fl.append(f"| {mname} | {sensors}-rate | {f(r['noise_free']['rms_p_E_m'], 4)} | {f(r['noise']['rms_p_E_m'], 4)} "
                      f"| {f(r['noise']['peak_actuator_pct'], 1)} |")
    helix = {s: q["flights"][f"quad-helix {s}"] for s in ("multi", "single")}
    heli = {s: n["flights"][f"paper-calibrated paper-helix {s}"] for s in ("multi", "single")}
    ratio = helix["multi"]["noise"]["rms_p_E_m"] / helix["single"]["noise"]["rms_p_E_m"]
    heli_ratio_fl = heli["multi"]["noise"]["rms_p_E_m"] / heli["single"]["noise"]["rms_p_E_m"]
    nr = ["| vehicle, mission | design | body-rate deviation p, q, r [deg/s] | attitude deviation roll, pitch, yaw "
          "[deg] | RMS \\|p_E\\| [m] | flights ok |", "|---|---|---|---|---|---|"]
    for mname in QUAD_MISSIONS:
        for sensors in ("multi", "single"):
            r = q["flights"][f"{mname} {sensors}"]["noise_rejection"]
            nr.append(f"| Hummingbird, {mname} | {sensors}-rate | {', '.join(f(x, 1) for x in r['rate_dev_deg_s'])} | "
                      f"{', '.join(f(x, 2) for x in r['attitude_dev_deg'])} | {f(r['rms_p_E_m'], 3)} | "
                      f"{'yes' if r['ok'] else 'NO'} |")
    h = n["noise_rejection"]["paper-helix paper-helix"]
    nr.append(f"| X-Cell 60, paper-helix (`paper-helix`) | multi-rate | {', '.join(f(x, 1) for x in h['rate_dev_deg_s'])} | "
              f"{', '.join(f(x, 2) for x in h['attitude_dev_deg'])} | {f(h['rms_p_E_m'], 3)} | "
              f"{'yes' if h['ok'] else 'NO'} |")
    c = q["checks"]
    return f"""
## The second vehicle: the Hummingbird quadrotor

The same method on the AscTec Hummingbird (`--vehicle hummingbird`, [its page](../quadrotor.md)): its
default suite samples every channel every {q['base_period_s']:g} s but the GPS, every {gps:g} s, and its
family is designed at {q['speed_m_s']:g} m/s with its own weights.

**H2 norm against the GPS period** (level flight at {q['speed_m_s']:g} m/s, normalized by the GPS at the
base tick; `mrtrack table1 --vehicle hummingbird`):

| t_sp [s] | H2 norm | normalized |
|---|---|---|
{rows_t1}

The helicopter's Table 1 above (`paper-calibrated`) grows by {f(heli_ratio, 4)}x from 0.02 s to 0.4 s; the
quadrotor's by {f(t["h2"][-1] / t["h2"][1], 4)}x over the same periods.

**Multi-rate against single-rate flights** (the noisy flights with seed 0, as the helicopter's):

{chr(10).join(fl)}

On quad-helix with noise the GPS every {gps:g} s gives {f(ratio, 3)}x the single-rate RMS |p_E|; the
helicopter's paper-helix with `paper-calibrated` (the flights section above) gives {f(heli_ratio_fl, 3)}x.

**Sensor-noise rejection** (the noisy flight minus the noise-free one, the worst over seeds
{seeds[0]}-{seeds[-1]}; the RMS |p_E| the mean over them), beside the helicopter's helix preset:

{chr(10).join(nr)}

**Design checks** of the multi-rate family: Theorem III.3 holds at {c['theorem_holds']} of
{c['grid_points']} grid points; the largest Riccati residual is {e(c['riccati_residual'])}; the largest
closed-loop multiplier on 201 frozen angles is {f(c['dense_grid_max_multiplier'], 4)}; the linearization
property's mismatch is {e(c['linearization_mismatch'])} for the Eq. 23 controller against
{f(c['naive_linearization_mismatch'], 3)} for the naive trim feedforward.
"""
