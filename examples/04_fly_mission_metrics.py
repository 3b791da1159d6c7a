"""Flying a mission: what a slow GPS costs

Flies the paper's ramp mission (level, 30 deg climb, level; 60 s at 1 m/s) on
the truth model with noisy sensors, once with the multi-rate design (GPS every
0.4 s) and once with the single-rate design (GPS every 0.02 s tick), and
compares the tracking metrics of core.flight.metrics.flight_metrics.
"""

from core.flight.metrics import flight_metrics
from core.flight.mission import load_mission
from core.flight.simulate import SimSettings, simulate
from core.rotorcraft.design import design_for

mission = load_mission("paper-ramp")
print(f"mission {mission.name}: {len(mission.segments)} segments, {mission.duration:.0f} s")

metrics = {}
for sensors in ("multi", "single"):
    design = design_for(mission, sensors)  # the design family for the mission's phi_0, cached on disk
    run = simulate(design, mission, SimSettings(noise=True, seed=0))
    m = flight_metrics(run, design.trims[0].params.u_max, mission.duration)
    metrics[sensors] = m
    T = design.config.position_period
    print(f"{sensors}-rate (GPS every {T:g} s): status {m.status}, RMS |p_E| {m.rms_p_E_m:.3f} m, "
          f"peak |p_E| {m.peak_p_E_m:.3f} m, RMS |psi_E| {m.rms_psi_E_deg:.2f} deg, "
          f"peak actuator {max(m.peak_actuator_pct):.1f} %, flown in {run.simulate_s:.2f} s")
    print("  per segment: RMS |p_E| " + ", ".join(f"{s.rms_p_E_m:.3f}" for s in m.segments) + " m")

multi, single = metrics["multi"], metrics["single"]
print(f"RMS |p_E| ratio multi/single: {multi.rms_p_E_m / single.rms_p_E_m:.2f}")
print(f"peak |p_E| ratio multi/single: {multi.peak_p_E_m / single.peak_p_E_m:.2f}")
