"""The dashboard's state, in one place.

:class:`Settings` is one complete, validated request (a mission, a design
configuration and the simulation options); it is frozen and hashable, so two
requests compare by value and a design is cached by its configuration.
:class:`AppState` holds the newest request, the last published result and the
bookkeeping the background dispatcher needs; GUI callbacks only call
:meth:`AppState.request`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

from app.model.limits import LIMITS as LIMITS
from app.model.limits import NOISE_FIELDS as NOISE_FIELDS
from core.angles import GAMMA_LABEL as _GAMMA_LABEL
from core.angles import degrees_exact
from core.errors import InputError
from core.flight.mission import MAX_NAME_CHARS, MAX_TICKS, Mission, Segment, check_ticks
from core.rotorcraft.design import NOISE_STD

if TYPE_CHECKING:
    from core.flight.simulate import SimSettings
    from core.rotorcraft.family import DesignConfig

DEFAULT_MISSION = "paper-ramp"
#: the vehicle a session starts with (core.fleet.registry)
DEFAULT_VEHICLE = "xcell60"

#: ticks between the drawn points of the Monte Carlo's flights (0.2 s at the 0.02 s tick)
STRIDE = 10

#: what a user reads for a LIMITS key (its GUI label, without the unit); keys not listed are shown as they are
SHOWN_NAMES = {
    "duration": "segment duration",
    "speed": "speed",
    "gamma_deg": "flight-path angle gamma",
    "yaw_rate_deg": "yaw rate",
    "psi_ct_deg": "psi_CT",
    "base_period": "base tick",
    "position_ticks": "GPS period",
    "png_px": "PNG size",
}

def box_number(x: float) -> float:
    """``x`` as a box in a unit shows it: 6 significant digits (both tabs, so that one quantity reads as
    one number; the box's text: app.model.typed_number.number_text)."""
    return float(f"{float(x):.6g}")


def check_range(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float within LIMITS[name]; InputError naming the value and the limit otherwise."""
    lo, hi = LIMITS[name]
    shown = SHOWN_NAMES.get(name, name)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{shown} = {value!r} is not a number") from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise InputError(f"{shown} = {value!r}{unit} is outside the allowed range [{lo:g}, {hi:g}]{unit}")
    return v


def check_alpha(mission: Mission, alpha_grid_deg: tuple[float, ...]) -> Mission:
    """Refuse a mission with a flight-path angle outside the design grid's range (the family is
    designed, and valid, there only): checked when the edit arrives, so that the refused value never
    becomes the request that later edits build on."""
    lo, hi = math.radians(min(alpha_grid_deg)), math.radians(max(alpha_grid_deg))
    mission.check_alpha_range(lo, hi)
    return mission


#: the flight-path angle's one label (core.angles.GAMMA_LABEL), in the segment table, the segment box and the
#: status line
GAMMA_LABEL = _GAMMA_LABEL

#: the segment editor's numeric fields (degrees at the edge): key (its bounds are app.model.state.LIMITS[key];
#: the flight-path angle's box takes the design grid's range, within them), label, step, hint
SEGMENT_FIELDS = (
    ("duration", "duration [s]", 0.5, "segment duration (> 0)"),
    ("speed", "speed [m/s]", 0.1, "path speed V"),
    ("gamma_deg", GAMMA_LABEL, 0.1, "the design's scheduling variable alpha: within the design grid's range"),
    ("yaw_rate_deg", "yaw rate [deg/s]", 0.1, "helix only"),
    ("psi_ct_deg", "psi_CT [deg]", 1.0, "yaw relative to the path"),
)
#: what an edit in the segment editor appends to a mission's name
EDITED = " (edited)"


def edited_name(name: str) -> str:
    """The name of a mission after an edit in the segment editor: "<name> (edited)", once."""
    return name if name.endswith(EDITED) else name[: MAX_NAME_CHARS - len(EDITED)] + EDITED


def segment_from_fields(d: dict[str, Any]) -> Segment:
    """A Segment from the GUI's fields (degrees at the edge, radians inside); every value checked here."""
    kind = str(d.get("kind", ""))
    if kind not in ("line", "helix"):
        raise InputError(f"segment kind = {kind!r} is unknown: use line or helix")
    duration = d.get("duration")
    if isinstance(duration, (int, float)) and duration <= 0:
        raise InputError(f"segment duration = {duration} s must be positive")
    yaw = math.radians(check_range("yaw_rate_deg", d.get("yaw_rate_deg", 0.0), " deg/s")) if kind == "helix" else 0.0
    return Segment(
        kind=kind,
        duration=check_range("duration", duration, " s"),
        speed=check_range("speed", d.get("speed"), " m/s"),
        gamma=math.radians(check_range("gamma_deg", d.get("gamma_deg", 0.0), " deg")),
        yaw_rate=yaw,
        psi_ct=math.radians(check_range("psi_ct_deg", d.get("psi_ct_deg", 0.0), " deg")),
    )


def check_mission(mission: Mission) -> Mission:
    """Refuse a mission (an upload, or an edit) that the segment editor could not have made: each
    segment within LIMITS, the design speed within the speed limit. Core's own bounds (segments,
    total time, ticks) hold already."""
    check_range("speed", mission.design_speed, " m/s")
    for i, seg in enumerate(mission.segments):
        try:
            segment_from_fields(segment_fields(seg))
        except InputError as exc:
            raise InputError(f"mission {mission.name!r}: segment {i + 1}: {exc}") from None
    return mission


def segment_fields(s: Segment) -> dict[str, Any]:
    """The GUI's fields of a Segment (degrees, as typed: core.angles.degrees_exact)."""
    return {
        "kind": s.kind,
        "duration": float(s.duration),
        "speed": float(s.speed),
        "gamma_deg": degrees_exact(s.gamma),
        "yaw_rate_deg": degrees_exact(s.yaw_rate),
        "psi_ct_deg": degrees_exact(s.psi_ct),
    }


def shown_segment_fields(s: Segment) -> dict[str, Any]:
    """The segment editor's boxes for ``s`` as they show it: :func:`segment_fields`, each number rounded to 6
    decimals. A step of one box sends that box's new value; the editor reads the others back as shown."""
    return {k: (v if k == "kind" else round(v, 6)) for k, v in segment_fields(s).items()}


def config_following(mission: Mission, base: DesignConfig | None = None, **changes: Any) -> DesignConfig:
    """The design following a mission edit: ``base`` (a DesignConfig, or the defaults), every field kept, with
    its design point (speed, yaw rate, psi_ct) moved to ``mission``'s and ``changes`` applied. Unlike
    core.rotorcraft.family.DesignConfig.for_mission, which builds a fresh configuration from sensors, periods
    and weights, this keeps what the session chose (weights, periods, grid) and moves only the trim point."""
    from core.rotorcraft.design import DesignConfig

    point: dict[str, Any] = {"speed": float(mission.design_speed), "yaw_rate": float(mission.design_yaw_rate),
                             "psi_ct": float(mission.design_psi_ct)}
    point.update(changes)
    if base is None:
        return DesignConfig(**point)
    return dataclasses.replace(base, **point)


@dataclass(frozen=True)
class Settings:
    """One complete request: what to design (``design``) and how to fly it."""

    mission: Mission
    design: DesignConfig
    noise: bool = False
    seed: int = 0
    # the flight's sensor noise [SI]: v m/s, omega rad/s, p m, lambda rad, or one per measured channel
    # (app.model.noise_levels.canonical: four whenever each group is uniform)
    noise_std: tuple[float, ...] = NOISE_STD
    single_rate: bool = False

    @classmethod
    def initial(cls, mission_name: str | None = None, vehicle: str = DEFAULT_VEHICLE) -> Settings:
        """The first view of ``vehicle`` (core.fleet.registry): ``mission_name`` (default: the vehicle's start
        mission) designed as the library and the command line design it (the mission's weight preset,
        core.rotorcraft.presets.preset_for, or the vehicle's defaults; its default suite and noise), with
        the single-rate twin flown from the start: the first view shows what the slower GPS costs."""
        from app.model.noise_levels import canonical as canonical_noise
        from core.fleet.registry import vehicle as vehicle_named

        v = vehicle_named(vehicle)
        name = v.start_mission if mission_name is None else mission_name
        if name not in v.missions:
            raise InputError(f"mission {name!r} is not one of the {v.title}'s ({', '.join(v.missions)})")
        m = v.mission(name)
        if v.name == DEFAULT_VEHICLE:
            from core.rotorcraft.presets import weights_for

            return cls(m, config_following(m, weights=weights_for(m)), single_rate=True)
        return cls(m, v.config_for(m), noise_std=canonical_noise(v.default_noise_std), single_rate=True)

    @property
    def vehicle(self) -> str:
        """The name of the vehicle this request designs for and flies (core.fleet.registry)."""
        return getattr(self.design, "vehicle", DEFAULT_VEHICLE)

    @property
    def sim(self) -> SimSettings:
        """The flight options of this request as core takes them (the noise switch, seed and levels)."""
        from core.flight.simulate import SimSettings  # the flight loop (numba) only where a flight is asked for

        return SimSettings(noise=self.noise, seed=self.seed, noise_std=self.noise_std)

    def single_rate_design(self) -> DesignConfig:
        """The comparison design: every channel, position included, sampled at the base tick
        (app.model.suite_edit.twin_of: one twin for every period of the Sensors tab)."""
        from app.model.suite_edit import twin_of  # it reads this module's tables

        return twin_of(self.design)


@dataclass
class Published:
    """The last good result, everything the scene and the plots show."""

    request_id: int
    settings: Settings
    family: Any
    run: Any
    single_run: Any | None
    analysis: dict | None = None  # {"dense": (alphas, radii), "table1": (periods, norms)} when computed
    designed: bool = False
    elapsed_s: float = 0.0
    flown: int = 0  # flights the worker flew for this request (0: each was made before, e.g. flown ahead)


@dataclass
class AppState:
    """One session's newest request, its published result and progress (guarded by ``cond``, which the
    sessions share with app.runtime.worker.Dispatcher: make one with Dispatcher.new_state)."""

    requested: Settings
    request_id: int = 0
    published: Published | None = None
    busy: bool = False
    progress: float = 0.0
    progress_text: str = ""
    last_error: str | None = None
    requested_at: float = 0.0  # time.monotonic() of the newest request: the dispatcher serves the oldest first
    max_ticks: int = MAX_TICKS  # the most base ticks of one flight on this server (app.guard.budget)
    cond: threading.Condition = field(default_factory=threading.Condition, repr=False)

    def check_ticks(self, mission: Mission, base_period: float) -> int:
        """``mission``'s base ticks at ``base_period``; InputError past this server's :attr:`max_ticks`."""
        why = "" if self.max_ticks >= MAX_TICKS else " (what this server's memory budget holds for one session)"
        return check_ticks(mission, base_period, self.max_ticks, why)

    def request(self, settings: Settings) -> int:
        """Record ``settings`` as the newest request (older pending ones are dropped); returns its id."""
        with self.cond:
            if settings == self.requested and self.request_id > 0:
                return self.request_id
            self.requested = settings
            self.request_id += 1
            self.requested_at = time.monotonic()
            self.cond.notify_all()
            return self.request_id

    def update(self, **changes: Any) -> int:
        """Request the current settings with ``changes`` applied (read-modify-write under the lock)."""
        with self.cond:
            return self.request(dataclasses.replace(self.requested, **changes))

    def update_design(self, **changes: Any) -> int:
        """Request the current settings with the DesignConfig fields ``changes`` replaced."""
        with self.cond:
            design = dataclasses.replace(self.requested.design, **changes)
            return self.request(dataclasses.replace(self.requested, design=design))

    def update_design_with(self, build: Callable[[DesignConfig], DesignConfig]) -> int:
        """Request the current settings with their design replaced by ``build(design)`` (read-modify-write
        under the lock: ``build`` sees the newest request's design)."""
        with self.cond:
            return self.request(dataclasses.replace(self.requested, design=build(self.requested.design)))
