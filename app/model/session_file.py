"""Dashboard sessions as TOML: the full settings (mission, sensors, weights, alpha grid) to a file and back.

Schema (``format = "mrtrack-session-1"``)::

    format = "mrtrack-session-1"
    # vehicle = "hummingbird"      # another vehicle than the X-Cell 60 (core.fleet.registry); its file
    #                              # gives the suite and no [design.weights] (it designs with its own)
    single_rate = false
    [mission]                      # the mission file schema (core.flight.mission), as a sub-table
    name = "paper-ramp"
    design_speed = 1.0
    [[mission.segment]]
    kind = "line"
    duration = 20.0
    speed = 1.0                    # gamma_deg, yaw_rate_deg, psi_ct_deg as in a mission file
    [sensors]
    base_period_s = 0.02           # one of the Sensors tab's base ticks
    position_period_s = 0.4        # the GPS: 1 to 100 base ticks (the slider's range)
    velocity_period_s = 0.02       # every other sensor's period, the same range
    gyro_period_s = 0.02
    attitude_period_s = 0.02
    theta_0_update_period_s = 0.02 # each input's update period (theta_1s, theta_1c, theta_0t alike)
    noise = false
    seed = 0
    noise_v_m_s = 0.02             # the simulated sensor noise, in the Sensors tab's units
    noise_omega_deg_s = 0.3
    noise_p_m = 0.1
    noise_lambda_deg = 0.5
    # noise_channels = [...]       # instead of the four: one level per measured channel (u_B ... psi), in
    #                              # the same units, when a group's channels differ
    # suite = "base_period = ..."  # a loaded sensor suite (its file as one string) whose rows the keys above
    #                              # cannot say: then no *_period_s key but position_period_s
    [design]
    alpha_grid_deg = [-50.0, ..., 50.0]
    [design.weights]               # a weight preset (core.rotorcraft.presets), SI units
    state = [...]

A loaded file is untrusted: at most :data:`MAX_SESSION_BYTES`, UTF-8 TOML read by ``tomllib``
(never pickle); an unknown key is named with the closest valid one; the mission and the
weights go through core's own parsers (mission_from_toml, weights_from_toml) and every value
through the limits the GUI offers, so a session can hold nothing the controls could not have
set. Every failure is an InputError naming the file, the key and the limit.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path
from typing import Any

from app.model.noise_levels import check_levels, per_channel, shown_unit
from app.model.state import (
    DEFAULT_VEHICLE,
    LIMITS,
    NOISE_FIELDS,
    Settings,
    check_mission,
    check_range,
    config_following,
    segment_fields,
)
from app.model.suite_edit import BASE_TICKS, channel_period, gps_row, with_channel_period, with_loaded_suite
from core.errors import InputError, fmt
from core.fleet.registry import VEHICLES, vehicle_of
from core.flight.mission import MAX_FILE_BYTES, MAX_SEGMENTS, check_ticks, mission_from_toml
from core.limits import period_ticks
from core.multirate.suite import SensorSuite
from core.rotorcraft.presets import weights_from_toml, weights_to_toml
from core.rotorcraft.sensors import MEASURED, paper_suite, suite_toml
from core.toml_input import Field, check_table, parse_toml

FORMAT = "mrtrack-session-1"
MAX_SESSION_BYTES = MAX_FILE_BYTES  # the upload limit of the guard: a 50-segment session takes about 8 kB
MAX_POSITION_TICKS = LIMITS["position_ticks"][1]  # the position-period slider's range (one table)
NOISE_KEYS = ("noise_v_m_s", "noise_omega_deg_s", "noise_p_m", "noise_lambda_deg")  # in NOISE_FIELDS' order
#: the field tables of a session file (core.toml_input.check_table): the top level, [sensors], [design]
TOP_FIELDS = {"format": Field(), "single_rate": Field("bool"), "mission": Field(), "sensors": Field("table"),
              "design": Field("table"), "vehicle": Field("string")}
#: the Sensors tab's period rows besides the GPS (app.model.suite_edit.rows): (kind, name, key)
PERIOD_ROWS = tuple((kind, name, f"{name}_period_s" if kind == "sensor" else f"{name}_update_period_s")
                    for kind, name in (("sensor", "velocity"), ("sensor", "gyro"), ("sensor", "attitude"),
                                       ("actuator", "theta_0"), ("actuator", "theta_1s"), ("actuator", "theta_1c"),
                                       ("actuator", "theta_0t")))
SENSOR_FIELDS = {"base_period_s": Field("number"), "position_period_s": Field("number"), "noise": Field("bool"),
                 "seed": Field("integer")} | {key: Field("number") for key in NOISE_KEYS} | \
    {key: Field("number") for _kind, _name, key in PERIOD_ROWS} | {"noise_channels": Field("number list"),
                                                                   "suite": Field("string")}
DESIGN_FIELDS = {"alpha_grid_deg": Field("number list"), "weights": Field("table")}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        f = float(v)
        return repr(f) if math.isfinite(f) else ("nan" if f != f else ("inf" if f > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # JSON's escapes are TOML basic-string escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise InputError(f"{fmt(v)} cannot be written to TOML")


def mission_toml(mission: Any, prefix: str = "") -> str:
    """The mission file (core.flight.mission schema) of ``mission``; ``prefix`` "mission." nests it."""
    lines = [f"[{prefix[:-1]}]"] if prefix else []
    lines += [f"name = {_toml_value(mission.name)}", f"design_speed = {_toml_value(mission.design_speed)}"]
    for seg in mission.segments:
        f = segment_fields(seg)
        lines += ["", f"[[{prefix}segment]]"] + [f"{k} = {_toml_value(v)}" for k, v in f.items()
                                                 if k == "kind" or v != 0 or k in ("duration", "speed")]
    return "\n".join(lines) + "\n"


def _by_rows(config: Any, periods: dict[str, float]) -> Any:
    """``config`` with each PERIOD_ROWS row at ``periods[key]`` [s] (the base tick when left out), as the
    Sensors tab's sliders set them (InputError naming the key otherwise)."""
    for kind, name, key in PERIOD_ROWS:
        try:
            config = with_channel_period(config, kind, name, float(periods.get(key, config.base_period)))
        except InputError as exc:
            raise InputError(f"[sensors] {key}: {exc}") from None
    return config


def _said_by_rows(d: Any) -> bool:
    """Whether the period keys say ``d``'s suite: the paper's sensors with their rows' periods, no phase."""
    names = [(x.name, x.channels) for x in d.sensor_suite.sensors]
    if names != [(x.name, x.channels) for x in paper_suite().sensors]:
        return False
    try:
        return _by_rows(dataclasses.replace(d, suite=None), {key: channel_period(d, kind, name)
                                                             for kind, name, key in PERIOD_ROWS}) == d
    except InputError:
        return False


def session_toml(s: Settings) -> str:
    """The session file of ``s`` (module docstring); :func:`session_from_toml` reads it back to ``s``."""
    d = s.design
    helicopter = s.vehicle == DEFAULT_VEHICLE
    out = ["# mrtrack dashboard session: load it on the Compare tab", f"format = {_toml_value(FORMAT)}"]
    out += [] if helicopter else [f"vehicle = {_toml_value(s.vehicle)}"]  # a helicopter's file as before vehicles
    out += [f"single_rate = {_toml_value(s.single_rate)}", "", mission_toml(s.mission, "mission."), "[sensors]",
           f"base_period_s = {_toml_value(d.base_period)}", f"position_period_s = {_toml_value(d.position_period)}",
           f"noise = {_toml_value(s.noise)}", f"seed = {int(s.seed)}"]
    if len(s.noise_std) == len(NOISE_KEYS):
        out += [f"{k} = {_toml_value(level / to_si)}" for k, (_, to_si), level in zip(NOISE_KEYS, NOISE_FIELDS, s.noise_std)]
    else:
        out.append(f"noise_channels = {_toml_value([v / shown_unit(c)[1] for c, v in zip(MEASURED, per_channel(s.noise_std))])}")
    if helicopter and _said_by_rows(d):
        out += [f"{key} = {_toml_value(channel_period(d, kind, name))}" for kind, name, key in PERIOD_ROWS]
    else:
        out.append(f"suite = {_toml_value(suite_toml(d.sensor_suite))}")
    out += ["", "[design]", f"alpha_grid_deg = {_toml_value(list(d.alpha_grid_deg))}"]
    if helicopter:  # another vehicle designs with its own weights (the Design tab's controls are the helicopter's)
        out += ["", "[design.weights]", weights_to_toml(d.weights)]
    return "\n".join(out)


def _flat_toml(source: str, name: str, data: dict) -> str:
    """A flat table (numbers, arrays of numbers) as TOML text again, for core's own parser."""
    lines = []
    for k, v in data.items():
        items = v if isinstance(v, list) else [v]
        if isinstance(v, dict) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in items):
            raise InputError(f"session file {source}: [{name}] {k} = {fmt(v)} must be a number or an array of numbers")
        lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def _mission_text(source: str, m: Any) -> str:
    """The [mission] table as a mission file again (types checked; core.flight.mission validates the rest)."""
    if not isinstance(m, dict):
        raise InputError(f"session file {source}: mission = {fmt(m)} must be a table [mission]")
    lines = []
    for k, v in m.items():
        if k == "segment":
            continue
        if isinstance(v, (dict, list)):
            raise InputError(f"session file {source}: [mission] {k} = {fmt(v)} must be a number or a string")
        lines.append(f"{json.dumps(str(k))} = {_toml_value(v)}")
    segs = m.get("segment", [])
    if not isinstance(segs, list):
        raise InputError(f"session file {source}: [mission] segment = {fmt(segs)} must be [[mission.segment]] tables")
    if len(segs) > MAX_SEGMENTS:
        raise InputError(f"session file {source}: [mission] {len(segs)} segments: the limit is {MAX_SEGMENTS}")
    for seg in segs:
        if not isinstance(seg, dict):
            raise InputError(f"session file {source}: [mission] segment = {fmt(seg)} must be a table")
        lines.append("[[segment]]")
        for k, v in seg.items():
            if isinstance(v, (dict, list)):
                raise InputError(f"session file {source}: [[mission.segment]] {k} = {fmt(v)} must be a number or a string")
            lines.append(f"{json.dumps(str(k))} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def session_from_toml(text: str | bytes, base: Settings, source: str = "<session>") -> Settings:
    """Parse a session file (module docstring) into Settings; ``base`` gives what the file leaves out."""
    what = f"session file {source}"
    data = parse_toml(text, what, MAX_SESSION_BYTES)
    if data.get("format") != FORMAT:  # first: a mission or weights file loaded here by mistake says so
        raise InputError(f"{what}: format = {fmt(data.get('format'))} is not {FORMAT!r} "
                         "(is it a mission or a weights file?)")
    check_table(data, TOP_FIELDS, what)
    name = data.get("vehicle", DEFAULT_VEHICLE)
    if name not in VEHICLES:
        raise InputError(f"{what}: vehicle = {fmt(name)} is not one of {', '.join(VEHICLES)}")
    if name != base.vehicle:  # what the file leaves out: that vehicle's first view
        base = dataclasses.replace(Settings.initial(vehicle=name), noise=base.noise, seed=base.seed)
    single = data.get("single_rate", base.single_rate)
    mission = base.mission
    if "mission" in data:
        try:
            mission = mission_from_toml(_mission_text(source, data["mission"]), source=source)
        except InputError as exc:
            raise InputError(str(exc).replace("mission file", "session file", 1) + " (in [mission])") from None
        try:
            check_mission(mission)  # the segment editor's limits
        except InputError as exc:
            raise InputError(f"session file {source}: [mission] {exc}") from None
    sensors = check_table(data.get("sensors", {}), SENSOR_FIELDS, what, "[sensors] ")
    design = check_table(data.get("design", {}), DESIGN_FIELDS, what, "[design] ")
    d = base.design
    tick = float(sensors.get("base_period_s", d.base_period))
    if not any(abs(tick - b) < 1e-12 for b in BASE_TICKS):
        raise InputError(f"session file {source}: [sensors] base_period_s = {fmt(tick)} s is not one of "
                         f"{', '.join(f'{b:g}' for b in BASE_TICKS)} s")
    period = float(sensors.get("position_period_s", d.position_period))
    # the command line's words (core.limits.period_ticks); 1e308 s (inf ticks, NaN) refused, not an OverflowError
    k = period_ticks(period, tick, (1, MAX_POSITION_TICKS), f"session file {source}: [sensors] position_period_s")
    noise = sensors.get("noise", base.noise)
    seed = sensors.get("seed", base.seed)
    lo, hi = LIMITS["seed"]
    if not lo <= seed <= hi:
        raise InputError(f"session file {source}: [sensors] seed = {seed} is outside [{lo}, {hi}]")
    levels = _noise_levels(sensors, base.noise_std, f"session file {source}: [sensors]")
    weights = d.weights
    if "weights" in design:
        weights = weights_from_toml(_flat_toml(source, "design.weights", design["weights"]),
                                    source=f"{source} [design.weights]")
    grid = design.get("alpha_grid_deg", list(d.alpha_grid_deg))
    if (not isinstance(grid, list) or not 3 <= len(grid) <= 40
            or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and abs(a) < 80 for a in grid)):
        raise InputError(f"session file {source}: [design] alpha_grid_deg = {fmt(grid)} must be 3 to 40 angles "
                         "within (-80, 80) deg")
    try:
        check_ticks(mission, tick)
    except InputError as exc:
        raise InputError(f"session file {source}: {exc}") from None
    if name != DEFAULT_VEHICLE:
        config = _other_vehicle(source, mission, d, sensors, design, tick, round(k * tick, 12), grid)
        return dataclasses.replace(base, mission=mission, design=config, noise=noise, seed=int(seed),
                                   noise_std=levels, single_rate=single)
    config = config_following(mission, d, base_period=tick, position_period=round(k * tick, 12), weights=weights,
                               alpha_grid_deg=tuple(sorted({float(a) for a in grid})), suite=None)
    if "suite" in sensors:  # a loaded suite, as the Sensors tab loads it; its GPS at position_period_s
        given = [key for _kind, _name, key in PERIOD_ROWS if key in sensors]
        if given:
            raise InputError(f"session file {source}: [sensors] {given[0]} and suite: give one or the other")
        text = sensors["suite"]
        if not isinstance(text, str):
            raise InputError(f"session file {source}: [sensors] suite = {fmt(text)} must be a suite file as a string")
        suite = SensorSuite.from_toml(text, source=f"{source} [sensors] suite")
        if suite.base_period != tick:
            raise InputError(f"session file {source}: [sensors] suite: its base_period = {suite.base_period:g} s "
                             f"is not base_period_s = {tick:g} s")
        config = with_loaded_suite(config, suite, f"{source} [sensors] suite")
        try:
            config = with_channel_period(config, *gps_row(config), round(k * tick, 12))
        except InputError as exc:
            raise InputError(f"session file {source}: [sensors] position_period_s: {exc}") from None
    else:  # every other row's period, as its slider sets it (base tick if left out)
        try:
            config = _by_rows(config, sensors)
        except InputError as exc:
            raise InputError(f"session file {source}: {exc}") from None
    return dataclasses.replace(base, mission=mission, design=config, noise=noise, seed=int(seed), noise_std=levels,
                               single_rate=single)


def _other_vehicle(source: str, mission: Any, d: Any, sensors: dict, design: dict, tick: float, period: float,
                   grid: list) -> Any:
    """The design of a session file for a vehicle other than the helicopter: ``d`` (that vehicle's design)
    following ``mission``, with the file's alpha grid, its suite (as the Sensors tab loads one) and its GPS
    period. Its weights are the vehicle's own: a [design.weights] table, or a helicopter's period row, is
    refused by name."""
    what = f"session file {source}"
    if "weights" in design:
        raise InputError(f"{what}: [design.weights]: the {vehicle_of(d).title} designs with its own weights")
    given = [key for _kind, _name, key in PERIOD_ROWS if key in sensors]
    if given:
        raise InputError(f"{what}: [sensors] {given[0]} is a row of the X-Cell 60's; give the suite instead")
    if tick != d.base_period:
        raise InputError(f"{what}: [sensors] base_period_s = {tick:g} s: the {vehicle_of(d).title} flies at a "
                         f"{d.base_period:g} s base tick")
    config = dataclasses.replace(config_following(mission, d), alpha_grid_deg=tuple(sorted({float(a) for a in grid})))
    if "suite" in sensors:
        text = sensors["suite"]
        if not isinstance(text, str):
            raise InputError(f"{what}: [sensors] suite = {fmt(text)} must be a suite file as a string")
        config = with_loaded_suite(config, SensorSuite.from_toml(text, source=f"{source} [sensors] suite"),
                                   f"{source} [sensors] suite")
    try:
        return with_channel_period(config, *gps_row(config), period)
    except InputError as exc:
        raise InputError(f"{what}: [sensors] position_period_s: {exc}") from None


def _noise_levels(sensors: dict, now: tuple[float, ...], what: str) -> tuple[float, ...]:
    """The flight's noise levels [SI] of a [sensors] table: the four group keys (each left out keeps ``now``'s,
    when it has four) or ``noise_channels``, one per measured channel, each within its box's range."""
    if "noise_channels" in sensors:
        given = [key for key in NOISE_KEYS if key in sensors]
        if given:
            raise InputError(f"{what} {given[0]} and noise_channels: give one or the other")
        shown = sensors["noise_channels"]
        if len(shown) != len(MEASURED):
            raise InputError(f"{what} noise_channels has {len(shown)} values; give one per measured channel "
                             f"({', '.join(MEASURED)})")
        return check_levels([float(v) * shown_unit(c)[1] for c, v in zip(MEASURED, shown)], f"{what} noise_channels")
    now = now if len(now) == len(NOISE_KEYS) else tuple(per_channel(now)[3 * k] for k in range(len(NOISE_KEYS)))
    levels = []
    for key, (label, to_si), level in zip(NOISE_KEYS, NOISE_FIELDS, now):
        v = float(sensors[key]) if key in sensors else level / to_si
        try:
            levels.append(check_range(label, v) * to_si)
        except InputError as exc:
            raise InputError(f"{what} {key}: {exc}") from None
    return tuple(levels)


def settings_dict(s: Settings) -> dict:
    """The session of ``s`` as plain data (the TOML schema above, parsed): what a run export records."""
    return tomllib.loads(session_toml(s))


def save_run(export_dir: Path, stem: str, settings: Settings, run: Any, single_run: Any | None = None) -> list[Path]:
    """``stem``.npz + .json of ``run`` (core.flight.simulate.SimResult.save), the JSON holding the design
    settings (``settings``: the session schema), its CSV (``stem``.csv one row per tick and ``stem``.gps.csv
    one per fix: SimResult.save_csv) and, when there is one, the single-rate run's files (``stem``-single.npz,
    .json, .csv, .gps.csv, named under ``single_rate_run`` and ``single_rate_csv``). Returns the files written."""
    export_dir.mkdir(parents=True, exist_ok=True)
    out = list(run.save(str(export_dir / stem)))
    csv = list(run.save_csv(str(export_dir / stem)))  # one row per tick, one per fix: to the bit
    extra: dict[str, Any] = {"settings": settings_dict(settings), "csv": [p.name for p in csv]}
    if single_run is not None:
        single = list(single_run.save(str(export_dir / f"{stem}-single")))
        single_csv = list(single_run.save_csv(str(export_dir / f"{stem}-single")))
        extra["single_rate_run"] = [p.name for p in single]
        extra["single_rate_csv"] = [p.name for p in single_csv]
        out += single + single_csv
    js = out[1]
    info = json.loads(js.read_text())
    info.update(extra)
    js.write_text(json.dumps(info, indent=2, default=str))
    return out[:2] + csv + out[2:]
