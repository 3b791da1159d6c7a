"""The factors of a robustness Monte Carlo beside the sensor noise: model error and turbulence, drawn per seed.

A :class:`FactorRanges` gives, for each factor, the half-width of a uniform draw: the vehicle's ``mass``, its
three inertias (each drawn alone, within the same +-%), its drag (the helicopter's fuselage drag areas S_x, S_y,
S_z; the quadrotor's frame drag c_Dx, c_Dy, c_Dz; one draw for the three) in percent of the designed value,
and the Dryden turbulence intensity sigma [m/s] (the same on the three axes, carried at the mission's design
speed, core.flight.turbulence.Dryden), drawn in [0, sigma]. Each seed s draws its factors from its own
stream (numpy's default_rng((s, FACTOR_STREAM))), apart from the sensor noise and the gusts' draws: the same
seed meets the same factors in every run. The model error is written in the --model-error syntax of the
vehicle (core.vehicles.model_error) and applied to the design's parameters, so a flight's truth model is
exactly that text's.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from core.errors import InputError
from core.fleet.registry import vehicle_of
from core.flight.simulate import SimSettings
from core.flight.turbulence import MAX_SIGMA_MPS, Dryden
from core.vehicles.model_error import MAX_RELATIVE

__all__ = ["FactorRanges", "FACTOR_STREAM", "DRAG_FIELDS", "draw_factors", "factor_settings", "factors_text"]

#: the random stream of the factors' draws (the noise and the gusts have their own)
FACTOR_STREAM = 0x52
#: each vehicle's drag parameters in its model-error names
DRAG_FIELDS = {"xcell60": ("S_x", "S_y", "S_z"), "hummingbird": ("c_Dx", "c_Dy", "c_Dz")}
_LIMITS = {"mass_pct": 100 * MAX_RELATIVE, "inertia_pct": 100 * MAX_RELATIVE, "drag_pct": 100 * MAX_RELATIVE,
           "turbulence_mps": MAX_SIGMA_MPS}
_UNITS = {"mass_pct": "%", "inertia_pct": "%", "drag_pct": "%", "turbulence_mps": " m/s"}


@dataclass(frozen=True)
class FactorRanges:
    """The half-widths of the draws (module docstring): +-``mass_pct``, +-``inertia_pct``, +-``drag_pct`` [%] and
    gusts up to ``turbulence_mps`` [m/s]; all 0: the sensor noise alone. InputError naming a value past its
    limit (the model-error option's +-50 %, Dryden's largest sigma)."""

    mass_pct: float = 0.0
    inertia_pct: float = 0.0
    drag_pct: float = 0.0
    turbulence_mps: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            hi = _LIMITS[f.name]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 <= v <= hi:
                raise InputError(f"{f.name} = {v!r}: it must be a number in [0, {hi:g}]{_UNITS[f.name]}")
            object.__setattr__(self, f.name, float(v))

    def __bool__(self) -> bool:
        return any(getattr(self, f.name) for f in dataclasses.fields(self))


def draw_factors(ranges: FactorRanges, seed: int, vehicle: str) -> dict[str, float]:
    """Seed ``seed``'s factors: {model-error name: change [%], "turbulence_mps": sigma}, only those whose range
    is not 0, in a fixed order (each draw taken whether used or not, so one range never moves another's)."""
    rng = np.random.default_rng((int(seed), FACTOR_STREAM))
    u = rng.uniform(-1.0, 1.0, size=5)
    gust = float(rng.uniform(0.0, 1.0))
    out: dict[str, float] = {}
    if ranges.mass_pct:
        out["mass"] = ranges.mass_pct * float(u[0])
    if ranges.inertia_pct:
        out.update({name: ranges.inertia_pct * float(x) for name, x in zip(("Ixx", "Iyy", "Izz"), u[1:4])})
    if ranges.drag_pct:
        out.update({name: ranges.drag_pct * float(u[4]) for name in DRAG_FIELDS[vehicle]})
    if ranges.turbulence_mps:
        out["turbulence_mps"] = ranges.turbulence_mps * gust
    return out


def factors_text(factors: dict[str, float]) -> str:
    """The factors in words ("mass +8.1 %, Ixx -3.2 %, gusts 0.71 m/s"); "" for none."""
    parts = [f"{k} {v:+.3g} %" for k, v in factors.items() if k != "turbulence_mps"]
    if "turbulence_mps" in factors:
        parts.append(f"gusts {factors['turbulence_mps']:.3g} m/s")
    return ", ".join(parts)


def factor_settings(design, mission, base: SimSettings, ranges: FactorRanges, seed: int) -> tuple[SimSettings, dict]:
    """The flight settings of seed ``seed``: ``base`` with that seed, its model error (the vehicle's
    --model-error text of :func:`draw_factors`, applied to the design's parameters) and its Dryden gusts; and
    the factors drawn."""
    v = vehicle_of(design.config)
    factors = draw_factors(ranges, seed, v.name)
    text = ",".join(f"{k}={x:+.9g}%" for k, x in factors.items() if k != "turbulence_mps")
    truth = v.model_error(text).apply(design.trims[0].params) if text else base.truth_params
    sigma = factors.get("turbulence_mps", 0.0)
    turb = Dryden((sigma,) * 3, speed_mps=mission.design_speed) if sigma > 0 else base.turbulence
    return dataclasses.replace(base, seed=int(seed), truth_params=truth, turbulence=turb), factors
