"""The vehicles by name: what the flight and the layers above read of a vehicle, without importing its module.

A :class:`Vehicle` says what a flight needs of it: its number in the compiled switch (core.fleet.truth), its
inputs with their unit and limits, its trim along a trimming trajectory (speed, gamma, yaw rate, psi_CT), the
size of its truth state; and what a user picks for it:
its missions, its sensor suites and its design family for a mission. A design family's configuration
names its vehicle (``config.vehicle``: "xcell60" for core.rotorcraft.family.DesignConfig, "hummingbird" for
core.quadrotor.family.QuadDesignConfig); :func:`vehicle_of` finds it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from core.errors import InputError, did_you_mean
from core.fleet.truth import HELICOPTER, QUADROTOR
from core.flight.mission import BUILTIN_MISSIONS, builtin_mission
from core.quadrotor import missions as quad_missions
from core.quadrotor import model as quad_model
from core.quadrotor import params as quad_params
from core.quadrotor import sensors as quad_sensors
from core.quadrotor.trim import trim as quad_trim
from core.rotorcraft import model as heli_model
from core.rotorcraft import params as heli_params
from core.rotorcraft import sensors as heli_sensors
from core.rotorcraft.design import NOISE_STD
from core.rotorcraft.trim import trim as heli_trim
from core.vehicles.channels import MEASURED

__all__ = ["Vehicle", "VEHICLES", "vehicle", "vehicle_of", "input_max"]


@dataclass(frozen=True)
class Vehicle:
    """One vehicle (module docstring). ``trim(speed, gamma, yaw_rate, psi_ct, model, params)`` returns its trim
    (``model``: "design" or "truth"; the quadrotor's are one); ``input_limits(params)`` the (lower, upper)
    bounds of its inputs; ``config_for(mission, suite, weights, **options)`` its design configuration for a mission
    (the cache key of a family), ``family(config, progress)`` the family designed; ``default_noise_std`` the
    flight's sensor noise without a suite of the user's; ``input_meanings`` each input in words;
    ``config_type()`` the class of its design configuration (a frozen dataclass: the C export's record); the
    analyses of a designed family (:attr:`dense_check`, :attr:`table1`)."""

    name: str
    title: str
    number: int
    inputs: tuple[str, ...]
    input_unit: str
    n_truth: int
    default_params: Any
    trim: Callable[..., Any]
    input_limits: Callable[[Any], tuple[np.ndarray, np.ndarray]]
    missions: tuple[str, ...]
    mission: Callable[[str], Any]
    suite_names: tuple[str, ...]
    load_suite: Callable[[str], Any]
    config_for: Callable[..., Any]
    family: Callable[..., Any]
    default_noise_std: tuple[float, ...]
    input_meanings: tuple[str, ...]
    config_type: Callable[[], type]
    #: the mission a first view of the vehicle flies (the dashboard's vehicle choice)
    start_mission: str
    #: the 3-D view's mesh of the vehicle (a name the dashboard knows) and its size [m] (the view scales to it)
    mesh: str
    size_m: float
    #: ``dense_check(family, n, progress)``: Sec. V.D's multiplier check of the family's frozen loops
    dense_check: Callable[..., Any]
    #: ``table1(config, periods)``: the closed-loop H2 norm against the GPS period (Table 1)
    table1: Callable[..., Any]
    #: ``linearize(config, alpha, trim_point)``: (A_d, B_d, C_dm, C_dr, trim) of its design model at ``alpha``
    linearize: Callable[..., Any]
    #: ``model_error(text)``: its truth-model parameter errors (core.vehicles.model_error.ParameterErrors)
    model_error: Callable[[str], Any]
    #: ``margins(family)``: the margins of its frozen loops at every grid point (core.multirate.grid_margins)
    margins: Callable[..., Any]
    #: ``load_weights(name_or_path)``: one of its shipped weight presets, or a preset file, checked against its
    #: ranges; ``preset_names()`` its shipped presets (core.multirate.weight_book)
    load_weights: Callable[[str], Any]
    preset_names: Callable[[], tuple[str, ...]]

    def design_for(self, mission: Any, suite: Any = None, position_period: float | None = None,
                   progress=None, weights: Any = None) -> Any:
        """The design family ``mission`` is flown with: :attr:`config_for` (the vehicle's default weights and
        suite, or ``suite`` and ``weights``), the GPS every ``position_period`` [s] when given, designed by
        :attr:`family`."""
        config = self.config_for(mission, suite, weights)
        if position_period is not None:
            config = config.with_position_period(position_period)
        return self.family(config, progress)

    def describe(self) -> dict:
        """The vehicle as plain data (``mrtrack vehicles``): its inputs with unit and limits, its missions, its
        sensor suites and its default suite's sensors with their periods."""
        lo, hi = self.input_limits(self.default_params)
        suite = self.load_suite(self.suite_names[0])
        return {"name": self.name, "title": self.title,
                "inputs": [{"name": u, "unit": self.input_unit, "min": float(a), "max": float(b)}
                           for u, a, b in zip(self.inputs, lo, hi)],
                "missions": list(self.missions), "suites": list(self.suite_names),
                "base_period_s": suite.base_period,
                "sensors": [{"name": s.name, "channels": list(s.channels), "period_s": s.period} for s in suite.sensors]}


def _heli_limits(params: Any) -> tuple[np.ndarray, np.ndarray]:
    u_max = np.asarray(params.u_max, dtype=np.float64)
    return -u_max, u_max


def _quad_limits(params: Any) -> tuple[np.ndarray, np.ndarray]:
    n = quad_model.N_INPUTS
    return np.full(n, float(params.rotor_speed_min)), np.full(n, float(params.rotor_speed_max))


def _heli_config(mission: Any, suite: Any = None, weights: Any = None, **options: Any) -> Any:
    """The helicopter's configuration of ``mission``: its design point, the mission's weight preset (or
    ``weights``), the paper's suite (or ``suite``), ``options`` (base_period, alpha_grid_deg) as given."""
    from core.rotorcraft.family import DesignConfig
    from core.rotorcraft.presets import weights_for

    return DesignConfig(speed=mission.design_speed, yaw_rate=mission.design_yaw_rate, psi_ct=mission.design_psi_ct,
                        suite=suite, weights=weights_for(mission) if weights is None else weights, **options)


def _heli_family(config: Any, progress=None) -> Any:
    from core.rotorcraft.design import design_family

    return design_family(config, progress=progress)


def _quad_suite(name_or_path: str) -> Any:
    from pathlib import Path

    from core.multirate.suite import read_suite
    from core.vehicles.channels import MEASURED

    if name_or_path == quad_sensors.SUITE_NAME:
        return quad_sensors.default_suite()
    path = Path(name_or_path)
    if path.suffix != ".toml" or not path.is_file():
        raise InputError(f"sensors {name_or_path!r} is neither the Hummingbird's suite ({quad_sensors.SUITE_NAME}) "
                         "nor a readable .toml file")
    try:
        return read_suite(path).check(MEASURED, quad_sensors.INPUTS)
    except InputError as exc:
        raise InputError(f"sensor suite {path}: {exc}") from None


def _quad_config(mission: Any, suite: Any = None, weights: Any = None, base_period: float | None = None,
                 alpha_grid_deg: Any = None) -> Any:
    """The quadrotor's configuration of ``mission``: its design point, its default weights and suite (or
    ``weights``, ``suite``, ``alpha_grid_deg``); the base tick is the suite's (InputError for another)."""
    from core.quadrotor.family import QuadDesignConfig

    given = {k: v for k, v in (("suite", suite), ("weights", weights), ("alpha_grid_deg", alpha_grid_deg))
             if v is not None}
    config = QuadDesignConfig(speed=mission.design_speed, yaw_rate=mission.design_yaw_rate,
                              psi_ct=mission.design_psi_ct, **given)
    if base_period is not None and base_period != config.base_period:
        raise InputError(f"base_period = {base_period:g} s: the Hummingbird's suite ticks every "
                         f"{config.base_period:g} s (give a suite with another tick)")
    return config


def _quad_family(config: Any, progress=None) -> Any:
    from core.quadrotor.family import design_family

    return design_family(config, progress)


def _heli_dense(family: Any, n: int = 201, progress=None) -> Any:
    from core.rotorcraft.design import dense_check

    return dense_check(family, n, progress=progress)


def _heli_table1(config: Any, periods: Any) -> Any:
    from core.rotorcraft.design import table1

    return table1(config, periods)


def _heli_linearize(config: Any, alpha: float, trim_point: Any = None) -> Any:
    from core.rotorcraft.design import linearize

    return linearize(config, alpha, trim_point)


def _quad_linearize(config: Any, alpha: float, trim_point: Any = None) -> Any:
    from core.quadrotor.family import linearize

    return linearize(config, alpha, trim_point)


def _heli_model_error(text: str) -> Any:
    from core.rotorcraft.model_error import ModelError

    return ModelError.parse(text)


def _quad_model_error(text: str) -> Any:
    from core.quadrotor.model_error import QuadModelError

    return QuadModelError.parse(text)


def _heli_margins(family: Any, **options: Any) -> Any:
    from core.rotorcraft.margins import family_margins

    return family_margins(family, **options)


def _quad_margins(family: Any, **options: Any) -> Any:
    from core.quadrotor.margins import family_margins

    return family_margins(family, **options)


def _heli_weights(name_or_path: str) -> Any:
    from core.rotorcraft.presets import load_weights

    return load_weights(name_or_path)


def _heli_presets() -> tuple[str, ...]:
    from core.rotorcraft.presets import preset_names

    return preset_names()


def _quad_weights(name_or_path: str) -> Any:
    from core.quadrotor.presets import load_weights

    return load_weights(name_or_path)


def _quad_presets() -> tuple[str, ...]:
    from core.quadrotor.presets import preset_names

    return preset_names()


def _quad_dense(family: Any, n: int = 201, progress=None) -> Any:
    from core.quadrotor.family import dense_check

    return dense_check(family, n, progress)


def _quad_table1(config: Any, periods: Any) -> Any:
    from core.quadrotor.family import table1

    return table1(config, periods)


def _class(module: str, name: str) -> type:
    import importlib

    return getattr(importlib.import_module(module), name)


VEHICLES: dict[str, Vehicle] = {
    "xcell60": Vehicle(
        "xcell60", "X-Cell 60 helicopter", HELICOPTER, tuple(heli_sensors.INPUTS), "rad", heli_model.N_TRUTH,
        heli_params.DEFAULT_PARAMS,
        lambda speed, gamma, yaw_rate, psi_ct, model, params: heli_trim(speed, gamma, yaw_rate, psi_ct,
                                                                        model=model, params=params),
        _heli_limits, tuple(BUILTIN_MISSIONS), builtin_mission, ("multi",) + tuple(n for n in heli_sensors.suite_names()
                                                                                  if n != "multi"),
        lambda name: heli_sensors.paper_suite() if name == "multi" else heli_sensors.load_suite(name),
        _heli_config, _heli_family, NOISE_STD,
        ("main-rotor collective", "longitudinal cyclic", "lateral cyclic", "tail-rotor collective (command)"),
        lambda: _class("core.rotorcraft.family", "DesignConfig"), "paper-ramp", "helicopter", 1.8, _heli_dense,
        _heli_table1, _heli_linearize, _heli_model_error, _heli_margins, _heli_weights, _heli_presets),
    "hummingbird": Vehicle(
        "hummingbird", "AscTec Hummingbird quadrotor", QUADROTOR, quad_sensors.INPUTS, "rad/s", quad_model.N_TRUTH,
        quad_params.DEFAULT_PARAMS,
        lambda speed, gamma, yaw_rate, psi_ct, model, params: quad_trim(speed, gamma, yaw_rate, psi_ct, params=params),
        _quad_limits, tuple(quad_missions.MISSIONS), quad_missions.mission, (quad_sensors.SUITE_NAME,), _quad_suite,
        _quad_config, _quad_family, quad_sensors.default_suite().noise_std(MEASURED),
        tuple(f"{where} rotor speed command" for where in ("front-left", "front-right", "rear-right", "rear-left")),
        lambda: _class("core.quadrotor.family", "QuadDesignConfig"), "quad-helix", "quadrotor", 0.5, _quad_dense,
        _quad_table1, _quad_linearize, _quad_model_error, _quad_margins, _quad_weights, _quad_presets),
}


def vehicle(name: str) -> Vehicle:
    """The vehicle called ``name`` (InputError naming the vehicles otherwise)."""
    if name not in VEHICLES:
        raise InputError(f"vehicle {name!r} is unknown; {did_you_mean(name, tuple(VEHICLES), 'vehicles')}")
    return VEHICLES[name]


def input_max(family: Any) -> np.ndarray:
    """The upper input limits of a designed family's vehicle, with the family's own parameters: the scale of
    the flight metrics' actuator use (core.flight.metrics.flight_metrics)."""
    return vehicle_of(family.config).input_limits(family.trims[0].params)[1]


def vehicle_of(config: Any) -> Vehicle:
    """The vehicle a design family's configuration is for (its ``vehicle`` name; the helicopter's DesignConfig
    says "xcell60")."""
    return vehicle(getattr(config, "vehicle", "xcell60"))
