"""The sensor-period sweep (``mrtrack sweep``): flight metrics against one sensor's sampling period.

The flight-side companion of Table 1. By default the swept sensor is the GPS (the sensor that
measures the position x, core.rotorcraft.sensors.position_sensor), and its period is t_sp, the
design's ``position_period``; ``sensor`` names any other sensor of the suite. For each period T
the mission's family is designed with that sensor sampled every T seconds (every other output
and the inputs at the base tick t_s, or as the sensor suite samples them) and flown on the
truth model, with sensor noise (the paper's levels, or the suite's, unless
``noise_std`` gives others) over ``seeds`` seeds when ``noise`` is on. The single-rate
comparison is the paper's (Sec. VI): every output at t_s (the suite's single-rate twin: every
sensor and actuator at t_s), one design that does not depend on T, flown with the same seeds;
it is repeated on every row as the reference the multi-rate runs are compared with.

Per T and design: the mean and the standard deviation over the seeds of the
peak and RMS |p_E| [m] and of the RMS |psi_E| [deg] (:mod:`core.flight.metrics`), the
runs' statuses, and the closed-loop H2 norm (Eq. 33) of the level-flight grid
point (the one nearest gamma = 0).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any, Callable, Sequence

import numpy as np

from core.errors import InputError, did_you_mean
from core.fleet.registry import input_max
from core.fleet.registry import vehicle as vehicle_by_name
from core.flight.metrics import flight_metrics
from core.flight.mission import Mission
from core.flight.simulate import SimSettings, simulate
from core.multirate.structure import H2Weights
from core.multirate.suite import Sensor, SensorSuite
from core.rotorcraft.design import DesignConfig, DesignFamily
from core.rotorcraft.sensors import position_sensor
from core.studies.suites import with_sensor_period

__all__ = ["SWEEP_PERIODS", "MAX_SWEEP_FLIGHTS", "position_period_sweep"]

SWEEP_PERIODS = (0.02, 0.04, 0.1, 0.2, 0.4, 1.0, 2.0)
#: the most flights one sweep may ask for (periods x seeds x 2 designs)
MAX_SWEEP_FLIGHTS = 2000
METRICS = ("peak_p_E_m", "rms_p_E_m", "rms_psi_E_deg")


def _level_norm(design: DesignFamily) -> float:
    return float(design.norms[int(np.argmin(np.abs(design.alphas)))])


def _fly(design: DesignFamily, mission: Mission, noise: bool, seeds: Sequence[int],
         noise_std: tuple[float, ...]) -> dict:
    u_max = input_max(design)
    runs = [flight_metrics(simulate(design, mission, SimSettings(noise=noise, seed=s, noise_std=noise_std)), u_max,
                           mission.duration) for s in seeds]
    out = {"h2_norm": _level_norm(design), "status": [r.status for r in runs]}
    for name in METRICS:
        v = np.array([getattr(r, name) for r in runs])
        out[name] = {"mean": float(v.mean()), "std": float(v.std()), "values": v.tolist()}
    return out


def _configs(base: DesignConfig, periods: tuple[float, ...], sensor: str | None) -> tuple[Sensor, list[DesignConfig]]:
    """The swept sensor of ``base``'s suite (its GPS when ``sensor`` is None) and the configuration at each
    period: the GPS moved by ``position_period`` (as Table 1 moves it), any other sensor by its suite's
    period, its phase taken modulo the period (core.studies.suites.with_sensor_period). Every period is
    checked here, before any design."""
    suite = base.sensor_suite
    gps = position_sensor(suite)
    if sensor is None or sensor == gps.name:
        return gps, [base.with_position_period(T) for T in periods]
    names = [s.name for s in suite.sensors]
    if sensor not in names:
        close = did_you_mean(sensor, names, "sensors")
        hint = f"{close} " if close.startswith("did you mean") else ""
        raise InputError(f"sweep: the suite has no sensor {sensor!r}; {hint}its sensors are "
                         + ", ".join(f"{s.name} ({' '.join(s.channels)})" for s in suite.sensors))
    configs = []
    for T in periods:
        try:
            configs.append(replace(base, suite=with_sensor_period(suite, sensor, T)))
        except InputError as exc:
            raise InputError(f"sweep: {exc}") from None
    return suite.sensor(sensor), configs


def position_period_sweep(mission: Mission, periods: Sequence[float] = SWEEP_PERIODS,
                          weights: H2Weights | None = None, base_period: float | None = None, noise: bool = False,
                          seeds: int = 1, progress: Callable[[float, str], None] | None = None,
                          noise_std: tuple[float, ...] | None = None,
                          alpha_grid_deg: tuple[float, ...] | None = None, suite: SensorSuite | None = None,
                          sensor: str | None = None, vehicle: str = "xcell60") -> dict:
    """Fly ``mission`` once per period in ``periods`` [s] of the swept sensor and per seed (module docstring).

    ``weights``: the H2 weights (default: the mission's preset, core.rotorcraft.presets.preset_for);
    ``base_period``: the tick [s] (default: the suite's, else 0.02);
    ``noise_std``: the sensor noise levels (v [m/s], omega [rad/s], p [m], lambda [rad], or one per measured
    channel; default the suite's per channel, without a suite the paper's, core.flight.simulate.SimSettings);
    ``alpha_grid_deg``: the design grid (default DesignConfig's); ``suite``: the sensor suite
    (core.multirate.suite.SensorSuite) whose sensor is swept, the others kept (default: the paper's);
    its single-rate twin is the reference; ``sensor``: the name of the swept sensor of the suite
    (default: its GPS, whose period is the design's position_period). A name the suite lacks is an
    InputError listing the suite's sensors. ``vehicle``: the vehicle flown (core.fleet.registry), its
    design configuration and family, its default weights and suite when left out.

    Returns the JSON payload of ``mrtrack sweep``: ``sensor`` (the swept sensor's name) and
    ``sensor_channels`` (what it measures), ``rows`` (one per period: ``period_s``, the swept
    sensor's period [s], ``position_period_s``, the design's GPS period [s], the same when the GPS
    is swept, and the ``multi`` and ``single`` metric blocks), the settings, and the wall time.
    """
    periods = tuple(float(T) for T in periods)
    if not periods:
        raise InputError("sweep: no periods given")
    if int(seeds) != seeds or seeds < 1:
        raise InputError(f"sweep: seeds = {seeds} must be a positive integer")
    if not noise and seeds > 1:
        raise InputError(f"sweep: seeds = {seeds} without noise would fly {seeds} identical runs; use --noise")
    flights = (len(periods) + 1) * int(seeds)
    if flights > MAX_SWEEP_FLIGHTS:
        raise InputError(f"sweep: {len(periods)} periods x {seeds} seeds = {flights} flights; the limit is "
                         f"{MAX_SWEEP_FLIGHTS}")
    v = vehicle_by_name(vehicle)
    options: dict[str, Any] = {}
    if base_period is not None:
        options["base_period"] = base_period
    if alpha_grid_deg is not None:
        options["alpha_grid_deg"] = tuple(float(a) for a in alpha_grid_deg)
    base = v.config_for(mission, suite, weights, **options)
    # SimSettings checks the levels (the vehicle's default without a suite of the caller's)
    default = v.default_noise_std if suite is None else base.sensor_noise
    levels = SimSettings(noise_std=default if noise_std is None else tuple(noise_std)).noise_std
    swept, configs = _configs(base, periods, sensor)  # validates every period
    label = "t_sp" if swept == position_sensor(base.sensor_suite) else f"T {swept.name}"
    seed_list = list(range(int(seeds)))
    t0 = time.perf_counter()
    say = progress or (lambda f, s: None)
    say(0.0, "single-rate design")
    single = _fly(v.family(base.single_rate()), mission, noise, seed_list, levels)
    rows = []
    for i, (T, cfg) in enumerate(zip(periods, configs)):
        say((i + 1) / (len(periods) + 1), f"{label} = {T:g} s")
        rows.append({"position_period_s": cfg.position_period, "period_s": T,
                     "multi": _fly(v.family(cfg), mission, noise, seed_list, levels), "single": single})
    say(1.0, "done")
    return {
        "mission": mission.name,
        "vehicle": v.name,
        "sensor": swept.name,
        "sensor_channels": list(swept.channels),
        "noise": bool(noise),
        "seeds": int(seeds),
        "base_period_s": base.base_period,
        "noise_std": [float(v) for v in levels],
        "alpha_grid_deg": list(base.alpha_grid_deg),
        "weights": {k: list(v) for k, v in base.weights.__dict__.items()},
        "rows": rows,
        "seconds": time.perf_counter() - t0,
    }
