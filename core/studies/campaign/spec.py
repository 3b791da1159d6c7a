"""A campaign spec (TOML) and its expansion into cases, each with a stable id.

Schema (every key but ``name`` and ``missions`` optional)::

    name = "ramp-noise"
    vehicle = "xcell60"                # the vehicle flown (core.fleet.registry; default the helicopter)
    missions = ["paper-ramp"]          # built-in names or TOML paths (relative to the spec's folder)
    metrics = ["peak_actuator_pct"]    # kept besides peak_p_E_m, rms_p_E_m, rms_psi_E_deg (always)
    [design]
    weights = "default"                # a preset name or file, or a list of them (left out: each mission's
                                       # preset, core.rotorcraft.presets.preset_for, as on the command line)
    position_period = [0.4, 1.0]       # one design per value [s]: the GPS period (Sensors, below)
    base_period = 0.02                 # the base tick [s]
    sensors = "multi"                  # "multi", "single", a built-in suite's name or a suite file, or a list
    sensor_period.magnetometer = [0.1, 0.2]   # one design per value [s]: that sensor's period (Sensors)
    [factors]
    seeds = 20                         # seeds 0..19 (or a list of seeds); noise on unless noise = false
    wind_mps = [0.0, 2.0]              # constant horizontal wind [m/s]; direction sampled per seed
    model_error = ["", "mass=+10%"]    # the --model-error syntax
    start_offset_m = [0.0, 1.0]        # horizontal start offset [m]; direction sampled per seed
    gps_outage_start_s = [10.0]        # GPS outage start [s] ...
    gps_outage_s = [0.0, 5.0]          # ... and length [s] (0: none)
    turbulence = [{model = "none"}, {model = "dryden", sigma_mps = 1.0, length_m = 50.0}]
    sensor_noise.gps = [0.1, 0.5]      # that sensor's noise [the unit of its channels] (Sensors)
    [sampling]
    method = "full"                    # full factorial, or "lhs": Latin hypercube
    samples = 50                       # lhs: points; a factor may then be a range {min = 0, max = 5}
    seed = 0                           # lhs: the permutation seed

Sensors: ``multi`` is the paper's suite with the GPS at each ``position_period`` (0.4 s when
left out), ``single`` samples every channel at the base tick (one design per weights, whatever the
periods). Any other value is a sensor suite (core.rotorcraft.sensors.load_suite: a built-in name,
or a suite file, relative to the spec's folder, of at most :data:`MAX_NAME_BYTES` bytes as a
path), whose base tick must be ``base_period``; its GPS (the sensor that measures x) is sampled at
each ``position_period`` when the key is given, else at the suite's own period.
``sensor_period.NAME = [...]`` varies the period [s] of the sensor called NAME: a whole number of
base ticks, one design per combination of the levels of every such key (at most
:data:`MAX_SENSOR_DESIGNS` designs per mission then). Every multi-rate suite of ``sensors`` must
have that sensor, which is no suite's GPS (``position_period`` is its period); a single-rate design
does not take it. ``sensor_noise.NAME = [...]`` (in ``[factors]``) varies that sensor's noise: one
standard deviation for each of its channels, in their unit (m, m/s, rad, rad/s; 0 to
:data:`MAX_SENSOR_NOISE`), a flight factor like ``wind_mps`` (an lhs range allowed). Every suite of
``sensors`` must have that sensor, single-rate ones too, its channels in one unit. Without it a
flight adds its suite's noise (the paper's for multi and single). At most
:data:`MAX_SENSOR_FACTORS` sensors per key, each name of at most :data:`MAX_SENSOR_NAME_BYTES`
bytes of printable text; the table gets one float column per factor, ``sensor_period.NAME`` and
``sensor_noise.NAME`` (:func:`sensor_column`; null where a single-rate case has no such period).

Another vehicle (``vehicle = "hummingbird"``): its own built-in missions (another vehicle's are refused by
name), its own weight presets (``design.weights`` left out: its ``default``), ``multi`` its default
suite and ``single`` that suite's single-rate twin, its base tick by default, its model-error names; its case
ids carry the vehicle's name, and the helicopter's keep the ids they had before vehicles.

Cases: missions x designs x factor points x seeds, where the factor points are the
full-factorial product of the levels, or ``samples`` Latin-hypercube points (each range
split into ``samples`` equal strata, one point per stratum, a random permutation per
factor; a list of levels is sampled by the same strata over its indices). Directions
(wind, start offset) come from the seed alone (``direction_deg``), so the same seed
meets the same wind direction in every case.

Case id: the first 16 hex digits of the SHA-256 of the case's parameters in canonical
JSON, line by line: the mission (name, design trim, segments), the weights' values, the
design (sensors: the name ``multi`` or ``single``, or any other suite's content; position and
base period; the sensor periods, only when the spec varies one), then the flight's factors (seed,
noise, wind and its direction, model error, start offset and its direction, outage start and
length), the turbulence and the sensor noise levels (only when the spec varies one). The same
case has the same id in any spec; an edited mission or suite file is a new case; a spec without
sensor factors has the ids it had before they existed.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import numbers
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from core.errors import InputError, did_you_mean, fmt
from core.fleet.registry import VEHICLES
from core.fleet.registry import vehicle as vehicle_named
from core.flight.mission import Mission, check_ticks, load_mission
from core.flight.turbulence import MODELS, Dryden
from core.limits import SAMPLING, check_sampling, period_ticks
from core.multirate.structure import H2Weights
from core.multirate.suite import SensorSuite
from core.rotorcraft.design import DesignConfig
from core.rotorcraft.model_error import ModelError
from core.rotorcraft.presets import load_weights, preset_for
from core.rotorcraft.sensors import UNITS, load_suite, paper_suite, position_sensor
from core.studies.suites import with_sensor_period
from core.text import printable
from core.toml_input import Field, check_table, parse_toml

__all__ = ["CampaignSpec", "Case", "Turbulence", "load_spec", "spec_from_toml", "direction_deg", "MAX_CASES",
           "METRICS", "REQUIRED_METRICS", "FACTORS", "MAX_SPEC_BYTES", "MAX_NAME_BYTES", "SENSOR_FACTORS",
           "MAX_SENSOR_FACTORS", "MAX_SENSOR_NAME_BYTES", "sensor_column", "parse_sensor_column"]

#: the largest campaign one spec may expand to (5 factors x 5 levels x 3 missions x 40 seeds, 375,000 cases, fits)
MAX_CASES = 400_000
MAX_SPEC_BYTES = 100_000
#: the longest weights name (a preset name or a file path, UTF-8 bytes): the table's weights column holds it
MAX_NAME_BYTES = 4096
MAX_LEVELS = 1000
MAX_SEEDS = 100_000
MAX_WIND_MPS = 20.0
MAX_OFFSET_M = 50.0
REQUIRED_METRICS = ("peak_p_E_m", "rms_p_E_m", "rms_psi_E_deg")
#: metrics a spec may keep besides the required ones
METRICS = REQUIRED_METRICS + ("peak_actuator_pct", "failure_t_s", "settle_s")
DESIGN_KEYS = ("weights", "position_period", "base_period", "sensors", "sensor_period")
#: the factors a spec may vary (the spec key, the case field) in the order of the table
FACTORS = ("seeds", "noise", "wind_mps", "turbulence", "model_error", "start_offset_m", "gps_outage_start_s",
           "gps_outage_s")
#: the keys of a spec that vary one sensor's period ([design]) and noise ([factors]): tables of sensor names,
#: each a column ``KEY.NAME`` of the results table (:func:`sensor_column`)
SENSOR_FACTORS = ("sensor_period", "sensor_noise")
#: the most sensors one of SENSOR_FACTORS may name, and the longest name (UTF-8 bytes): a column's name holds it
MAX_SENSOR_FACTORS = 8
MAX_SENSOR_NAME_BYTES = 64
#: the most designs per mission a spec with sensor periods may make (each design is a synthesis of seconds)
MAX_SENSOR_DESIGNS = 1000
#: the largest sensor noise level, in the unit of the sensor's channels (m, m/s, rad, rad/s)
MAX_SENSOR_NOISE = 100.0
#: the GPS period of ``multi`` when [design] position_period is left out [s]
DEFAULT_POSITION_PERIOD = 0.4
SAMPLING_KEYS = ("method", "samples", "seed")
#: the field tables of a spec (core.toml_input.check_table); the values' meaning is checked by the parser below
TOP_FIELDS = {"name": Field(), "missions": Field(), "metrics": Field(), "vehicle": Field("string"), "design": Field("table"),
              "factors": Field("table"), "sampling": Field("table")}
SECTION_FIELDS = {name: {k: Field() for k in keys}
                  for name, keys in (("design", DESIGN_KEYS), ("factors", FACTORS + ("sensor_noise",)),
                                     ("sampling", SAMPLING_KEYS))}
RANGE_FIELDS = {"min": Field(), "max": Field()}
TURBULENCE_FIELDS = {"model": Field(), "sigma_mps": Field(), "length_m": Field(), "speed_mps": Field()}
#: streams of the directions drawn per seed (apart from the noise's and the gusts')
_WIND_STREAM, _OFFSET_STREAM = 0x77, 0x6F


def sensor_column(key: str, sensor: str) -> str:
    """The results table's column of a sensor factor: ``sensor_period.gps``, ``sensor_noise.gps``."""
    return f"{key}.{sensor}"


def parse_sensor_column(column: str) -> tuple[str, str] | None:
    """(key, sensor) of a sensor factor's column name (:func:`sensor_column`), or None when ``column`` is none:
    the key one of :data:`SENSOR_FACTORS`, the name printable and at most :data:`MAX_SENSOR_NAME_BYTES` bytes."""
    key, dot, name = column.partition(".")
    if not dot or key not in SENSOR_FACTORS or not _good_sensor_name(name):
        return None
    return key, name


def _good_sensor_name(name: object) -> bool:
    return (isinstance(name, str) and 0 < len(name.encode("utf-8", "replace")) <= MAX_SENSOR_NAME_BYTES
            and printable(name, MAX_SENSOR_NAME_BYTES) == name)


def direction_deg(seed: int, stream: int) -> float:
    """The direction [deg, 0..360) drawn for ``seed`` in ``stream`` (wind, start offset)."""
    return float(np.random.default_rng((int(seed), stream)).uniform(0.0, 360.0))


@dataclass(frozen=True)
class Turbulence:
    """A turbulence level: ``model`` "none" or "dryden" with its parameters (core.flight.turbulence.Dryden;
    the speed the field is carried at defaults to the mission's design speed)."""

    model: str = "none"
    sigma_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    length_m: tuple[float, float, float] = (50.0, 50.0, 25.0)
    speed_mps: float | None = None

    @property
    def label(self) -> str:
        if self.model == "none":
            return ""
        s = "/".join(f"{v:g}" for v in self.sigma_mps)
        L = "/".join(f"{v:g}" for v in self.length_m)
        return f"dryden(sigma={s},L={L}" + (f",V={self.speed_mps:g})" if self.speed_mps is not None else ")")

    def realize(self, mission_speed: float) -> Dryden | None:
        if self.model == "none":
            return None
        return Dryden(self.sigma_mps, self.length_m, self.speed_mps if self.speed_mps is not None else mission_speed)

    @classmethod
    def parse(cls, value, where: str) -> Turbulence:
        if isinstance(value, str) and value in ("", "none"):
            return cls()
        if not isinstance(value, dict):
            raise InputError(f"{where}: a turbulence level is a table like {{model = \"dryden\", sigma_mps = 1.0, "
                             f"length_m = 50.0}} or \"none\", got {fmt(value)}")
        model = value.get("model", "dryden")
        if model not in ("none",) + MODELS:
            raise InputError(f"{where}: turbulence model {fmt(model)} is unknown: "
                             f"{did_you_mean(str(model), ('none',) + MODELS, 'models')}")
        check_table(value, TURBULENCE_FIELDS, where, "turbulence ")
        if model == "none":
            return cls()
        d = Dryden(value.get("sigma_mps", 1.0), value.get("length_m", (50.0, 50.0, 25.0)),
                   value.get("speed_mps", 1.0))  # validates with the model's own messages
        speed = value.get("speed_mps")
        return cls("dryden", d.sigma_mps, d.length_m, None if speed is None else d.speed_mps)


@dataclass(frozen=True, slots=True)
class Case:
    """One flight of a campaign: the mission (index into the spec's list), the design and the factors.

    ``sensor_periods``: (sensor, period [s]) of each sensor_period factor of the design, sorted by name,
    empty for a single-rate design; ``sensor_noise``: (sensor, standard deviation [its channels' unit]) of
    each sensor_noise factor, sorted by name."""

    mission_index: int
    mission: str
    weights: str
    sensors: str
    position_period: float
    base_period: float
    seed: int
    noise: bool
    wind_mps: float
    wind_dir_deg: float
    turbulence: Turbulence
    model_error: str
    start_offset_m: float
    offset_dir_deg: float
    gps_outage_start_s: float
    gps_outage_s: float
    case_id: str = ""
    sensor_periods: tuple[tuple[str, float], ...] = ()
    sensor_noise: tuple[tuple[str, float], ...] = ()

    def params(self) -> dict:
        """The case's parameters as table columns (turbulence as its label; each sensor factor its own column,
        :func:`sensor_column`)."""
        d = {k: getattr(self, k) for k in ("mission", "weights", "sensors", "position_period", "base_period", "seed",
                                           "noise", "wind_mps", "wind_dir_deg", "model_error", "start_offset_m",
                                           "offset_dir_deg", "gps_outage_start_s", "gps_outage_s")}
        d["turbulence"] = self.turbulence.label
        for key, values in (("sensor_period", self.sensor_periods), ("sensor_noise", self.sensor_noise)):
            d.update((sensor_column(key, name), v) for name, v in values)
        return d

    @property
    def design_key(self) -> tuple:
        """What the case's design depends on besides the mission: (weights, sensors, GPS period, sensor periods)."""
        return self.weights, self.sensors, self.position_period, self.sensor_periods


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed campaign (module docstring); ``base_dir`` resolves relative mission and preset paths."""

    name: str
    missions: tuple[str, ...]
    weights: tuple[str, ...] = ()  # empty: each mission's preset (core.rotorcraft.presets.preset_for)
    position_periods: tuple[float, ...] = ()  # as given; left out: DEFAULT_POSITION_PERIOD for multi, a suite's own
    base_period: float = 0.02
    sensors: tuple[str, ...] = ("multi",)
    sensor_periods: dict = field(default_factory=dict)  # sensor -> tuple of periods [s] (sensor_period.NAME)
    noise_sensors: tuple[str, ...] = ()  # the sensors of sensor_noise.NAME, sorted; their levels are in levels
    metrics: tuple[str, ...] = REQUIRED_METRICS
    levels: dict = field(default_factory=dict)  # factor -> tuple of levels, or (lo, hi) for an lhs range
    ranges: frozenset = frozenset()  # the factors given as ranges (lhs only)
    seeds: tuple[int, ...] = (0,)
    noise: bool = True
    method: str = "full"
    samples: int = 0
    sampling_seed: int = 0
    base_dir: str = "."
    text: str = ""
    vehicle: str = "xcell60"  # the vehicle flown (core.fleet.registry): every design and flight of the campaign

    # -- loading -------------------------------------------------------------------------------
    @property
    def helicopter(self) -> bool:
        return self.vehicle == "xcell60"

    def mission_objects(self) -> tuple[Mission, ...]:
        return tuple(_mission_of(self.vehicle, m, self.base_dir) for m in self.missions)

    def weights_of(self, name: str) -> H2Weights:
        if not self.helicopter:  # its own presets and ranges (core.fleet.registry.Vehicle.load_weights)
            return vehicle_named(self.vehicle).load_weights(_resolve(name, self.base_dir))
        return load_weights(_resolve(name, self.base_dir))

    def suite_of(self, sensors: str) -> SensorSuite:
        """The suite of a ``sensors`` value as given (core.rotorcraft.sensors.load_suite): ``multi`` and
        ``single`` the built-in ones, any other a built-in name or a file relative to the spec's folder. Another
        vehicle's: ``multi`` its default suite, ``single`` that suite's single-rate twin, else its suite by name
        or file (core.fleet.registry.Vehicle.load_suite)."""
        return _suite_named(self.vehicle, sensors, self.base_dir)

    def design_config(self, mission: Mission, case: Case) -> DesignConfig:
        """The configuration of the case's design: ``multi`` and ``single`` as before suites existed (no suite in
        the configuration, so the same cache key), any other suite, or any sensor period, as a suite."""
        options = dict(speed=mission.design_speed, yaw_rate=mission.design_yaw_rate, psi_ct=mission.design_psi_ct,
                       weights=self.weights_of(case.weights))
        return _config_of(self, case.sensors, case.position_period, case.sensor_periods, case.base_period, options)

    def sensor_columns(self) -> tuple[str, ...]:
        """The table's columns of the sensor factors (:func:`sensor_column`): the periods, then the noise levels."""
        return (tuple(sensor_column("sensor_period", n) for n in sorted(self.sensor_periods))
                + tuple(sensor_column("sensor_noise", n) for n in self.noise_sensors))

    # -- expansion ---------------------------------------------------------------------------
    def point_factors(self) -> list[str]:
        """The keys of :attr:`levels` a factor point gives a value: the factors of FACTORS but seeds and noise,
        then each sensor_noise column (:func:`sensor_column`)."""
        return [f for f in FACTORS if f not in ("seeds", "noise")] + [sensor_column("sensor_noise", n)
                                                                      for n in self.noise_sensors]

    def factor_points(self) -> list[dict]:
        """The factor values of every point (without seeds): the full product, or the LHS points."""
        names = self.point_factors()
        if self.method == "full":
            return [dict(zip(names, combo)) for combo in itertools.product(*(self.levels[n] for n in names))]
        rng = np.random.default_rng(self.sampling_seed)
        n = self.samples
        cols = {}
        for name in names:
            u = (rng.permutation(n) + rng.uniform(size=n)) / n  # one point per stratum
            if name in self.ranges:
                lo, hi = self.levels[name]
                cols[name] = [float(lo + (hi - lo) * v) for v in u]
            else:
                lv = self.levels[name]
                cols[name] = [lv[min(int(v * len(lv)), len(lv) - 1)] for v in u]
        return [{k: cols[k][i] for k in names} for i in range(n)]

    def gps_periods(self, sensors: str) -> tuple[float, ...]:
        """The GPS periods [s] of the designs of a ``sensors`` value (module docstring): the base tick for
        ``single``; position_period's levels, or when it was left out 0.4 s for ``multi`` and a suite's own."""
        if sensors == "single":
            return (self.base_period,)
        if self.position_periods:
            return self.position_periods
        if sensors == "multi" and self.helicopter:
            return (DEFAULT_POSITION_PERIOD,)
        return (position_sensor(self.suite_of(sensors)).period,)

    def mission_weights(self, mission: Mission | None = None) -> tuple[str, ...]:
        """The weights ``mission`` is flown with: the spec's, or when it gives none the mission's preset (the
        one default of the library, the command line and the dashboard: core.rotorcraft.presets.preset_for;
        None: the preset of a mission without one of its own)."""
        if not self.helicopter:
            return self.weights or ("default",)  # the vehicle's own default preset (weights_of)
        return self.weights or (preset_for(mission),)

    def designs(self, mission: Mission | None = None) -> list[tuple[str, float, str, tuple[tuple[str, float], ...]]]:
        """(weights, position period, sensors, sensor periods) of every design of ``mission`` (the weights
        :meth:`mission_weights`; every mission makes as many designs); single-rate sensors sample every
        channel at the base tick, so they make one design per weights whatever the periods."""
        names = sorted(self.sensor_periods)
        combos = [tuple(zip(names, levels)) for levels in itertools.product(*(self.sensor_periods[n] for n in names))]
        gps = {s: self.gps_periods(s) for s in dict.fromkeys(self.sensors)}
        out: list[tuple[str, float, str, tuple[tuple[str, float], ...]]] = []
        for w in self.mission_weights(mission):
            for s in self.sensors:
                for T in gps[s]:
                    out.extend((w, T, s, c) for c in (combos if s != "single" else [()]))
        return out

    def count(self) -> int:
        points = math.prod(len(self.levels[n]) for n in self.point_factors()) if self.method == "full" \
            else self.samples
        return len(self.missions) * len(self.designs()) * points * len(self.seeds)

    def cases(self, missions: tuple[Mission, ...] | None = None) -> list[Case]:
        """Every case, with its id (module docstring). ``missions``: the loaded missions (loaded here if None).
        About 10 us a case: the 375,000 cases of benchmarks/bench_campaign.py's campaign expand in seconds."""
        missions = missions or self.mission_objects()
        weights: dict[str, H2Weights] = {}  # each preset or file read once
        points = self.factor_points()
        wind_dir = {s: direction_deg(s, _WIND_STREAM) for s in self.seeds}
        offset_dir = {s: direction_deg(s, _OFFSET_STREAM) for s in self.seeds}
        turb_json = {id(t): json.dumps(asdict(t), sort_keys=True) for t in self.levels["turbulence"]}
        suites = {s: _suite_key(self.suite_of(s)) for s in self.sensors if s not in ("multi", "single")}
        noise_cols = [(n, sensor_column("sensor_noise", n)) for n in self.noise_sensors]
        out = []
        for (mi, m), (w, T, sensors, periods) in ((im, d) for im in enumerate(missions) for d in self.designs(im[1])):
            check_ticks(m, self.base_period)
            if w not in weights:
                weights[w] = self.weights_of(w)
            mkey = {"name": m.name, "design_speed": m.design_speed, "design_yaw_rate": m.design_yaw_rate,
                    "design_psi_ct": m.design_psi_ct, "start_position": list(m.start_position),
                    "segments": [s.to_dict() for s in m.segments]}
            wkey = {k: list(np.atleast_1d(v).tolist()) for k, v in asdict(weights[w]).items()}
            design = {"sensors": suites.get(sensors, sensors), "position_period": float(T),
                      "base_period": float(self.base_period)}
            if not self.helicopter:  # only then: the helicopter's cases keep the ids they had before vehicles
                design["vehicle"] = self.vehicle
            if periods:  # only then: the designs of a spec without sensor periods keep their ids
                design["sensor_period"] = dict(periods)
            head = hashlib.sha256((json.dumps(mkey, sort_keys=True) + "\n" + json.dumps(wkey, sort_keys=True) + "\n"
                                   + json.dumps(design, sort_keys=True) + "\n").encode())
            for p in points:
                tj = turb_json[id(p["turbulence"])]
                noise = tuple((n, float(p[col])) for n, col in noise_cols)
                nj = json.dumps({"sensor_noise": dict(noise)}, sort_keys=True) if noise else ""
                for seed in self.seeds:
                    values = (int(seed), bool(self.noise), float(p["wind_mps"]), wind_dir[seed], p["model_error"],
                              float(p["start_offset_m"]), offset_dir[seed], float(p["gps_outage_start_s"]),
                              float(p["gps_outage_s"]))
                    h = head.copy()
                    h.update((json.dumps(values) + tj + nj).encode())
                    out.append(Case(mi, m.name, w, sensors, float(T), float(self.base_period), int(seed),
                                    bool(self.noise), values[2], values[3], p["turbulence"], values[4], values[5],
                                    values[6], values[7], values[8], h.hexdigest()[:16], periods, noise))
        return out


def _suite_key(suite: SensorSuite) -> dict:
    """A suite's content as plain data, for a case id: its tick, and each sensor's and actuator's fields."""
    return asdict(suite)


def _config_of(spec: CampaignSpec, sensors: str, position_period: float, sensor_periods: tuple[tuple[str, float], ...],
            base_period: float, options: dict) -> DesignConfig:
    """The configuration of a design (CampaignSpec.design_config): ``multi`` and ``single`` without sensor periods
    configured without a suite (as before suites existed), otherwise the suite (``multi``: the paper's with its
    GPS at ``position_period``) with each sensor period set. Another vehicle's: its suite of ``sensors``
    (CampaignSpec.suite_of) with its GPS at ``position_period`` and each sensor period set, in its own
    configuration class (core.fleet.registry)."""
    if not spec.helicopter:
        suite = spec.suite_of(sensors)
        if sensors != "single":
            suite = with_sensor_period(suite, position_sensor(suite).name, position_period)
        for name, T in sensor_periods:
            suite = with_sensor_period(suite, name, T)
        return vehicle_named(spec.vehicle).config_type()(suite=suite, **options)
    if sensors in ("multi", "single") and not sensor_periods:
        cfg = DesignConfig(position_period=position_period, base_period=base_period, **options)
        return cfg.single_rate() if sensors == "single" else cfg
    suite = paper_suite(position_period, base_period) if sensors == "multi" else spec.suite_of(sensors)
    for name, T in sensor_periods:
        suite = with_sensor_period(suite, name, T)
    return DesignConfig(position_period=position_period, base_period=base_period, suite=suite, **options)


# -- parsing ----------------------------------------------------------------------------------------

def _mission_of(vehicle: str, name: str, base_dir: str) -> Mission:
    """Mission ``name`` of a campaign flying ``vehicle``: one of its built-ins, or a mission file; another
    vehicle's built-in is refused by name."""
    v = vehicle_named(vehicle)
    if name in v.missions:
        return v.mission(name)
    other = next((o for o in VEHICLES.values() if o is not v and name in o.missions), None)
    if other is not None:
        raise InputError(f"campaign spec: mission {name!r} is the {other.name}'s; vehicle = {v.name!r} flies "
                         f"{', '.join(v.missions)} (or a mission TOML file)")
    return load_mission(_resolve(name, base_dir))


def _suite_named(vehicle: str, sensors: str, base_dir: str) -> SensorSuite:
    """A ``sensors`` value's suite (CampaignSpec.suite_of)."""
    if vehicle == "xcell60":
        return load_suite(_resolve(sensors, base_dir))
    v = vehicle_named(vehicle)
    if sensors in ("multi", "single"):
        suite = v.load_suite(v.suite_names[0])
        return suite.single_rate() if sensors == "single" else suite
    return v.load_suite(_resolve(sensors, base_dir))


def _resolve(name: str, base_dir: str) -> str:
    """A built-in or preset name as given; a path (it has a .toml suffix) relative to the spec's folder."""
    if name.endswith(".toml") and not Path(name).is_absolute():
        return str(Path(base_dir) / name)
    return name


def _list(value, where: str) -> list:
    v = value if isinstance(value, list) else [value]
    if not v:
        raise InputError(f"campaign spec: {where} is an empty list: give at least one level")
    if len(v) > MAX_LEVELS:
        raise InputError(f"campaign spec: {where} has {len(v)} levels; the limit is {MAX_LEVELS}")
    return v


def _number(v, where: str, lo: float, hi: float, unit: str) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or not lo <= float(v) <= hi:
        raise InputError(f"campaign spec: {where} = {fmt(v)} must be a number in [{lo:g}, {hi:g}] {unit}")
    return float(v)


def _numeric_factor(raw, name: str, lo: float, hi: float, unit: str, lhs: bool):
    """Levels (a tuple) or, in lhs mode, a range {min, max} (returned as (lo, hi), is_range True)."""
    if isinstance(raw, dict):
        if not lhs:
            raise InputError(f"campaign spec: factors.{name} is a range; ranges need [sampling] method = \"lhs\" "
                             "(full factorial takes a list of levels)")
        check_table(raw, RANGE_FIELDS, "campaign spec", f"[factors] {name}: ")
        if "min" not in raw or "max" not in raw:
            raise InputError(f"campaign spec: factors.{name} range needs both min and max")
        a, b = _number(raw["min"], f"factors.{name}.min", lo, hi, unit), _number(raw["max"], f"factors.{name}.max", lo, hi, unit)
        if a > b:
            raise InputError(f"campaign spec: factors.{name} range min = {fmt(a)} exceeds max = {fmt(b)}")
        return (a, b), True
    return tuple(_number(v, f"factors.{name}", lo, hi, unit) for v in _list(raw, f"factors.{name}")), False


def _section(data: dict, name: str) -> dict:
    """The table ``[name]`` of the spec (empty when absent; the top level checked it is a table), its keys checked."""
    return check_table(data.get(name, {}), SECTION_FIELDS[name], "campaign spec", f"[{name}] ")


def _top(data: dict) -> tuple[str, tuple[str, ...], tuple[str, ...]]:
    """name, missions and the recorded metrics (the required ones first)."""
    check_table(data, TOP_FIELDS, "campaign spec")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip() or len(name) > 120:
        raise InputError(f"campaign spec: name = {fmt(name)} must be a non-empty string of at most 120 characters")
    missions = data.get("missions")
    if missions is None:
        raise InputError("campaign spec: missions is missing: give built-in names or TOML paths, "
                         "e.g. missions = [\"paper-ramp\"]")
    missions = _list(missions, "missions")
    if not all(isinstance(m, str) and m for m in missions):
        raise InputError(f"campaign spec: missions = {fmt(missions)} must be names or paths (strings)")
    metrics = data.get("metrics", [])
    for m in _list(metrics, "metrics") if metrics != [] else []:
        if m not in METRICS:
            raise InputError(f"campaign spec: metric {fmt(m)} is unknown: {did_you_mean(str(m), METRICS, 'metrics')}")
    metrics = REQUIRED_METRICS + tuple(m for m in METRICS[len(REQUIRED_METRICS):] if m in (metrics or []))
    return name, tuple(missions), metrics


def _design(data: dict, base_dir: str, vehicle: str = "xcell60") -> tuple[
        tuple[str, ...], float, tuple[float, ...], tuple[str, ...], dict[str, SensorSuite], dict[str, tuple[float, ...]]]:
    """[design]: weights, base period, GPS periods as given (each a whole number of ticks within the limits;
    empty when left out), sensors, their suites (each read and checked against the base tick) and the
    sensor periods (each sensor named by every multi-rate suite, none its GPS)."""
    design = _section(data, "design")
    weights = tuple(_list(design["weights"], "design.weights")) if "weights" in design else ()
    if "weights" in design and not weights or not all(isinstance(w, str) and w for w in weights):
        raise InputError(f"campaign spec: design.weights = {fmt(list(weights))} must be preset names or files")
    for w in weights:
        if len(w.encode("utf-8", "replace")) > MAX_NAME_BYTES:
            raise InputError(f"campaign spec: design.weights {fmt(w)} is {len(w.encode('utf-8', 'replace'))} bytes "
                             f"long; the limit is {MAX_NAME_BYTES}")
    tick = 0.02 if vehicle == "xcell60" else _suite_named(vehicle, "multi", base_dir).base_period
    base = _number(design.get("base_period", tick), "design.base_period", *SAMPLING["base_period"], "s")
    periods = tuple(_number(v, "design.position_period", base, base * SAMPLING["position_ticks"][1], "s")
                    for v in _list(design["position_period"], "design.position_period")) \
        if "position_period" in design else ()
    for T in periods:  # a whole number of ticks, within the ticks-per-period limit, before any design
        check_sampling(T, base, "campaign spec: design.")
    sensors = tuple(_list(design.get("sensors", "multi"), "design.sensors"))
    suites = {}
    for s in sensors:
        if not isinstance(s, str) or not s:
            raise InputError(f"campaign spec: design.sensors = {fmt(s)} must be \"multi\", \"single\", a built-in "
                             "suite's name or a suite file")
        size = len(s.encode("utf-8", "replace"))
        if size > MAX_NAME_BYTES:
            raise InputError(f"campaign spec: design.sensors {fmt(s)} is {size} bytes long; the limit is "
                             f"{MAX_NAME_BYTES}")
        try:
            suites[s] = suite = _suite_named(vehicle, s, base_dir)
        except InputError as exc:
            raise InputError(f"campaign spec: design.sensors: {exc}") from None
        if suite.base_period != base:
            raise InputError(f"campaign spec: design.sensors {fmt(s)} has a base tick of {suite.base_period:g} s, "
                             f"but design.base_period is {base:g} s; they must agree")
    return weights, base, periods, sensors, suites, _sensor_periods(design.get("sensor_period", {}), base, suites)


def _sensor_names(raw, key: str) -> dict:
    """The table of a sensor factor (``key`` as the spec names it: "design.sensor_period"), its names checked:
    at most MAX_SENSOR_FACTORS, each printable and at most MAX_SENSOR_NAME_BYTES bytes."""
    if not isinstance(raw, dict):
        raise InputError(f"campaign spec: {key} = {fmt(raw)} must be a table of sensor names, e.g. "
                         f"{key}.gps = [...]")
    if len(raw) > MAX_SENSOR_FACTORS:
        raise InputError(f"campaign spec: {key} names {len(raw)} sensors; the limit is {MAX_SENSOR_FACTORS}")
    for name in raw:
        if not _good_sensor_name(name):
            raise InputError(f"campaign spec: {key}.{printable(name, MAX_SENSOR_NAME_BYTES)}: a sensor's name here must "
                             f"be printable text of 1 to {MAX_SENSOR_NAME_BYTES} bytes")
    return raw


def _distinct(levels: tuple, where: str) -> tuple:
    """``levels`` when no level repeats (a repeated level would be the same cases twice)."""
    if len(set(levels)) != len(levels):
        twice = next(v for v in levels if levels.count(v) > 1)
        raise InputError(f"campaign spec: {where} gives the level {fmt(twice)} twice")
    return levels


def _sensor_owner(name: str, suites: dict[str, SensorSuite], key: str):
    """The sensor ``name`` of each suite, InputError naming the suite and its sensors where one lacks it."""
    out = []
    for label, suite in suites.items():
        if name not in [s.name for s in suite.sensors]:
            raise InputError(f"campaign spec: {key}.{name}: the suite {fmt(label)} of design.sensors has no sensor "
                             f"{name!r}; its sensors are {', '.join(s.name for s in suite.sensors)}")
        out.append((label, suite, suite.sensor(name)))
    return out


def _sensor_periods(raw, base: float, suites: dict[str, SensorSuite]) -> dict[str, tuple[float, ...]]:
    """[design] sensor_period.NAME: each a list of periods [s], whole numbers of base ticks within the limits,
    of a sensor that every multi-rate suite has and that is none's GPS."""
    table = _sensor_names(raw, "design.sensor_period")
    multi = {k: v for k, v in suites.items() if k != "single"}
    if table and not multi:
        raise InputError("campaign spec: design.sensor_period needs a multi-rate suite in design.sensors (single "
                         "samples every sensor at the base tick)")
    out = {}
    for name, values in table.items():
        where = f"design.sensor_period.{name}"
        levels = tuple(_number(v, where, base, base * SAMPLING["position_ticks"][1], "s") for v in _list(values, where))
        for T in levels:
            period_ticks(T, base, SAMPLING["position_ticks"], f"campaign spec: {where}")
        for label, suite, sensor in _sensor_owner(name, multi, "design.sensor_period"):
            if sensor == position_sensor(suite):
                raise InputError(f"campaign spec: {where}: {name} is the GPS of {fmt(label)} (it measures the "
                                 "position): its period is design.position_period; give the levels there")
        out[name] = _distinct(levels, where)
    return out


def _sensor_noise(raw, lhs: bool) -> tuple[dict, set]:
    """[factors] sensor_noise.NAME: each sensor's levels (or range, in lhs mode) keyed by its column
    (:func:`sensor_column`), and which are ranges. Which suites have the sensor is checked with them."""
    levels, ranges = {}, set()
    for name, values in _sensor_names(raw, "factors.sensor_noise").items():
        key = sensor_column("sensor_noise", name)
        lv, is_range = _numeric_factor(values, key, 0.0, MAX_SENSOR_NOISE, "(the unit of its channels)", lhs)
        levels[key] = lv if is_range else _distinct(lv, f"factors.{key}")
        if is_range:
            ranges.add(key)
    return levels, ranges


def _check_noise_sensors(names: tuple[str, ...], suites: dict[str, SensorSuite]) -> None:
    """Every suite has each noise factor's sensor, whose channels share one unit in every suite."""
    for name in names:
        units = {UNITS[c] for _label, _suite, sensor in _sensor_owner(name, suites, "factors.sensor_noise")
                 for c in sensor.channels}
        if len(units) > 1:
            raise InputError(f"campaign spec: factors.sensor_noise.{name}: the sensor's channels are in "
                             f"{' and '.join(sorted(units))}; one noise level sets each of its channels, so they "
                             "need one unit (give each unit its own sensor in the suite)")


def _sampling(data: dict) -> tuple[str, int, int]:
    """[sampling]: method, the Latin-hypercube sample count (0 for full factorial) and its seed."""
    sampling = _section(data, "sampling")
    method = sampling.get("method", "full")
    if method not in ("full", "lhs"):
        raise InputError(f"campaign spec: sampling.method = {fmt(method)} must be \"full\" or \"lhs\"")
    samples = sampling.get("samples", 0)
    if method == "lhs":
        if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_CASES:
            raise InputError(f"campaign spec: sampling.samples = {fmt(samples)} must be an integer in [1, {MAX_CASES}]")
    elif "samples" in sampling:
        raise InputError("campaign spec: sampling.samples needs method = \"lhs\"")
    sseed = sampling.get("seed", 0)
    if isinstance(sseed, bool) or not isinstance(sseed, int) or sseed < 0:
        raise InputError(f"campaign spec: sampling.seed = {fmt(sseed)} must be a non-negative integer")
    return method, int(samples) if method == "lhs" else 0, sseed


def _seeds(raw) -> tuple[int, ...]:
    """factors.seeds: a count N (seeds 0..N-1) or a list of distinct non-negative integers."""
    if isinstance(raw, int) and not isinstance(raw, bool):
        if not 1 <= raw <= MAX_SEEDS:
            raise InputError(f"campaign spec: factors.seeds = {raw} must be in [1, {MAX_SEEDS}] (seeds 0..N-1)")
        return tuple(range(raw))
    if isinstance(raw, list) and raw and all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**32
                                             for s in raw):
        if len(set(raw)) != len(raw) or len(raw) > MAX_SEEDS:
            raise InputError(f"campaign spec: factors.seeds: {len(raw)} seeds, repeated or over {MAX_SEEDS}")
        return tuple(raw)
    raise InputError(f"campaign spec: factors.seeds = {fmt(raw)} must be a count N (seeds 0..N-1) or a "
                     "list of non-negative integers")


def _factors(data: dict, lhs: bool, vehicle: str = "xcell60") -> tuple[tuple[int, ...], bool, dict, set]:
    """[factors]: seeds, noise, every factor's levels (or range, in lhs mode) and which are ranges."""
    factors = _section(data, "factors")
    seeds = _seeds(factors.get("seeds", 1))
    noise = factors.get("noise", True)
    if not isinstance(noise, bool):
        raise InputError(f"campaign spec: factors.noise = {fmt(noise)} must be true or false")
    levels, ranges = {}, set()
    for key, lo, hi, unit, default in (("wind_mps", 0.0, MAX_WIND_MPS, "m/s", 0.0),
                                        ("start_offset_m", 0.0, MAX_OFFSET_M, "m", 0.0),
                                        ("gps_outage_start_s", 0.0, 1800.0, "s", 0.0),
                                        ("gps_outage_s", 0.0, 1800.0, "s", 0.0)):
        levels[key], is_range = _numeric_factor(factors.get(key, [default]), key, lo, hi, unit, lhs)
        if is_range:
            ranges.add(key)
    me = _list(factors.get("model_error", [""]), "factors.model_error")
    parse = ModelError.parse if vehicle == "xcell60" else vehicle_named(vehicle).model_error  # its own names
    levels["model_error"] = tuple(str(parse(v)) for v in me)  # canonical text: one id per error
    turb = factors.get("turbulence", ["none"])
    turb = turb if isinstance(turb, list) else [turb]
    levels["turbulence"] = tuple(Turbulence.parse(t, "campaign spec: factors.turbulence")
                                 for t in _list(turb, "factors.turbulence"))
    noise_levels, noise_ranges = _sensor_noise(factors.get("sensor_noise", {}), lhs)
    if noise_levels and not noise:
        raise InputError("campaign spec: factors.sensor_noise varies the sensor noise, but noise = false turns it off")
    levels.update(noise_levels)
    ranges |= noise_ranges
    starts, lengths = levels["gps_outage_start_s"], levels["gps_outage_s"]
    max_len = lengths[1] if "gps_outage_s" in ranges else max(lengths)
    min_start = starts[0] if "gps_outage_start_s" in ranges else min(starts)
    if max_len > 0 and min_start <= 0:
        raise InputError("campaign spec: factors.gps_outage_start_s must be > 0 s where an outage has a length "
                         f"(the first fix arrives at t = 0), got {fmt(min_start)}")
    return seeds, noise, levels, ranges


def spec_from_toml(text: str, source: str = "<string>", base_dir: str = ".") -> CampaignSpec:
    """Parse and check a spec (module docstring); every error names the key and the limit."""
    data = parse_toml(text, f"campaign spec {source}", MAX_SPEC_BYTES)
    name, missions, metrics = _top(data)
    vehicle = data.get("vehicle", "xcell60")
    vehicle_named(vehicle)  # an unknown name: InputError naming the vehicles
    weights, base, periods, sensors, suites, sensor_periods = _design(data, base_dir, vehicle)
    method, samples, sseed = _sampling(data)
    seeds, noise, levels, ranges = _factors(data, method == "lhs", vehicle)
    noise_sensors = tuple(sorted(c[1] for c in map(parse_sensor_column, levels) if c))
    _check_noise_sensors(noise_sensors, suites)
    spec = CampaignSpec(name=name, missions=missions, weights=weights, position_periods=periods, base_period=base,
                        sensors=sensors, sensor_periods=sensor_periods, noise_sensors=noise_sensors, metrics=metrics,
                        levels=levels, ranges=frozenset(ranges), seeds=seeds, noise=noise, method=method,
                        samples=samples, sampling_seed=sseed, base_dir=base_dir, text=text, vehicle=vehicle)
    if not noise and len(seeds) > 1 and not any(lv.model != "none" for lv in levels["turbulence"]):
        raise InputError(f"campaign spec: {len(seeds)} seeds with noise = false and no turbulence would fly identical "
                         "flights: give seeds = 1 or noise = true")
    designs = spec.designs()
    if sensor_periods and len(designs) > MAX_SENSOR_DESIGNS:
        raise InputError(f"campaign spec: design.sensor_period: the designs' levels make {len(designs)} designs per "
                         f"mission; the limit is {MAX_SENSOR_DESIGNS}")
    n = spec.count()
    if n > MAX_CASES:
        raise InputError(f"campaign spec: {n} cases; the limit is {MAX_CASES}")
    for w in weights:  # presets, missions and periods checked now, not on a worker
        spec.weights_of(w)
    for T in periods or ((DEFAULT_POSITION_PERIOD,) if "multi" in sensors and spec.helicopter else ()):
        DesignConfig(position_period=T, base_period=base)
    for key in dict.fromkeys((s, T, c) for _w, T, s, c in designs
                             if c or s not in ("multi", "single") or not spec.helicopter):
        try:  # every suite at every GPS period and sensor period: each a whole number of ticks, h within the limit
            _config_of(spec, *key, base, {})
        except InputError as exc:
            raise InputError(f"campaign spec: design.sensors {fmt(key[0])}: {exc}") from None
    for m in spec.mission_objects():
        check_ticks(m, base)
    return spec


def load_spec(path: str | Path) -> CampaignSpec:
    """Read a spec file (relative mission and preset paths resolve against its folder)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"campaign spec {p}: not a readable file")
    if p.stat().st_size > MAX_SPEC_BYTES:
        raise InputError(f"campaign spec {p}: {p.stat().st_size} bytes; the limit is {MAX_SPEC_BYTES}")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"campaign spec {p}: cannot be read ({exc})") from None
    return spec_from_toml(text, source=str(p), base_dir=str(p.resolve().parent))
