"""Missions: trimming-trajectory segments concatenated into one reference (paper Sec. V.E).

A mission is a list of segments, each a line or a z-aligned helix with
constant speed V, flight-path angle gamma, yaw rate and yaw relative to the
path psi_CT (Sec. V.B). Segments are joined so that the reference position
and the path heading are continuous; each segment is a trimming trajectory
of its own (core.rotorcraft.trajectory), so the reference attitude jumps to
the new trim's roll and pitch at a junction, as in the paper's Figs. 6-8.

Missions load from TOML (shared/DESIGN.md; the issue gives the schema)::

    name = "..."
    design_speed = 5.0          # m/s, the phi_0 the family is designed for
    [[segment]]
    kind = "helix"              # or "line"
    duration = 20.0             # s
    speed = 5.0                 # m/s
    gamma_deg = 16.6
    yaw_rate_deg = 14.9         # helix only, deg/s
    psi_ct_deg = 0.0            # optional
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import InputError, check_finite

__all__ = ["Segment", "Mission", "BUILTIN_MISSIONS", "load_mission", "mission_from_toml"]

KINDS = ("line", "helix")


@dataclass(frozen=True)
class Segment:
    """One trimming trajectory: kind, duration [s], speed [m/s], gamma [rad], yaw_rate [rad/s], psi_ct [rad]."""

    kind: str
    duration: float
    speed: float
    gamma: float = 0.0
    yaw_rate: float = 0.0
    psi_ct: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"segment kind {self.kind!r} is unknown: use one of {', '.join(KINDS)}")
        for name in ("duration", "speed", "gamma", "yaw_rate", "psi_ct"):
            check_finite(f"segment {name}", getattr(self, name))
        if self.duration <= 0:
            raise InputError(f"segment duration = {self.duration} s must be positive")
        if self.speed < 0:
            raise InputError(f"segment speed = {self.speed} m/s must be non-negative")
        if abs(self.gamma) >= math.pi / 2:
            raise InputError(f"segment flight-path angle = {math.degrees(self.gamma):.3g} deg must be within (-90, 90) deg")
        if self.kind == "line" and self.yaw_rate != 0.0:
            raise InputError(f"a line segment has yaw_rate 0, got {math.degrees(self.yaw_rate):.3g} deg/s (use kind = 'helix')")
        if self.kind == "helix" and self.yaw_rate == 0.0:
            raise InputError("a helix segment needs a nonzero yaw_rate")

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "duration": self.duration, "speed": self.speed, "gamma_deg": math.degrees(self.gamma)}
        if self.kind == "helix":
            d["yaw_rate_deg"] = math.degrees(self.yaw_rate)
        if self.psi_ct:
            d["psi_ct_deg"] = math.degrees(self.psi_ct)
        return d


@dataclass(frozen=True)
class Mission:
    """A named list of segments and the speed phi_0 its controller family is designed for."""

    name: str
    segments: tuple[Segment, ...]
    design_speed: float
    design_yaw_rate: float = 0.0
    design_psi_ct: float = 0.0
    start_position: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        if not self.segments:
            raise InputError(f"mission {self.name!r} has no segments: add at least one line or helix")
        for i, s in enumerate(self.segments):
            if not isinstance(s, Segment):
                raise InputError(f"mission {self.name!r}: segment {i} is a {type(s).__name__}, not a Segment")
        if not math.isfinite(self.design_speed) or self.design_speed < 0:
            raise InputError(f"mission design_speed = {self.design_speed} m/s must be finite and non-negative")

    @property
    def duration(self) -> float:
        return float(sum(s.duration for s in self.segments))

    @property
    def start_times(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])[:-1]])

    def segment_index(self, t: float) -> int:
        """Index of the segment active at time t (the last one after the end)."""
        return int(min(np.searchsorted(self.start_times, t, side="right") - 1, len(self.segments) - 1))

    def check_alpha_range(self, lo: float, hi: float) -> None:
        """Refuse a segment whose flight-path angle lies outside the designed alpha range [lo, hi] rad."""
        for i, s in enumerate(self.segments):
            if not lo - 1e-12 <= s.gamma <= hi + 1e-12:
                raise InputError(
                    f"mission {self.name!r}: segment {i} has flight-path angle {math.degrees(s.gamma):.4g} deg, "
                    f"outside the designed range [{math.degrees(lo):.4g}, {math.degrees(hi):.4g}] deg"
                )

    def to_toml(self) -> str:
        lines = [f'name = "{self.name}"', f"design_speed = {self.design_speed!r}", ""]
        for s in self.segments:
            lines.append("[[segment]]")
            for k, v in s.to_dict().items():
                lines.append(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {float(v)!r}")
            lines.append("")
        return "\n".join(lines)


def _paper_ramp() -> Mission:
    # Sec. V.E, Fig. 6: V = 1 m/s, level, a climbing ramp at gamma = pi/6, level.
    return Mission(
        "paper-ramp",
        (Segment("line", 20.0, 1.0), Segment("line", 20.0, 1.0, gamma=math.pi / 6), Segment("line", 20.0, 1.0)),
        design_speed=1.0,
    )


def _paper_helix() -> Mission:
    # Sec. V.E, Fig. 7: V = 5 m/s, level, a climbing helix gamma = 0.29 rad at 0.26 rad/s, level;
    # the family is designed at V = 5 m/s, yaw rate 0.
    return Mission(
        "paper-helix",
        (
            Segment("line", 20.0, 5.0),
            Segment("helix", 30.0, 5.0, gamma=0.29, yaw_rate=0.26),
            Segment("line", 20.0, 5.0),
        ),
        design_speed=5.0,
    )


BUILTIN_MISSIONS = {"paper-ramp": _paper_ramp, "paper-helix": _paper_helix}


def mission_from_toml(text: str, source: str = "<string>") -> Mission:
    """Parse a mission from TOML text (schema in the module docstring)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"mission file {source}: not valid TOML: {exc}") from exc
    segs = data.get("segment", [])
    if not isinstance(segs, list) or not segs:
        raise InputError(f"mission file {source}: no [[segment]] tables: a mission needs at least one segment")
    known = {"kind", "duration", "speed", "gamma_deg", "yaw_rate_deg", "psi_ct_deg"}
    out = []
    for i, s in enumerate(segs):
        extra = set(s) - known
        if extra:
            raise InputError(f"mission file {source}: segment {i} has unknown keys {sorted(extra)}")
        for key in ("kind", "duration", "speed"):
            if key not in s:
                raise InputError(f"mission file {source}: segment {i} lacks {key!r}")
        try:
            out.append(
                Segment(
                    kind=str(s["kind"]),
                    duration=float(s["duration"]),
                    speed=float(s["speed"]),
                    gamma=math.radians(float(s.get("gamma_deg", 0.0))),
                    yaw_rate=math.radians(float(s.get("yaw_rate_deg", 0.0))),
                    psi_ct=math.radians(float(s.get("psi_ct_deg", 0.0))),
                )
            )
        except InputError as exc:
            raise InputError(f"mission file {source}: segment {i}: {exc}") from exc
        except (TypeError, ValueError) as exc:
            raise InputError(f"mission file {source}: segment {i}: {exc}") from exc
    speed = data.get("design_speed", out[0].speed)
    return Mission(str(data.get("name", Path(source).stem)), tuple(out), design_speed=float(speed))


def load_mission(name_or_path: str) -> Mission:
    """A built-in mission by name, or a mission TOML file by path."""
    if name_or_path in BUILTIN_MISSIONS:
        return BUILTIN_MISSIONS[name_or_path]()
    path = Path(name_or_path)
    if not path.is_file():
        raise InputError(
            f"mission {name_or_path!r} is neither a built-in ({', '.join(BUILTIN_MISSIONS)}) nor a readable file"
        )
    return mission_from_toml(path.read_text(), source=str(path))
