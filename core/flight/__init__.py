"""Flying a design (paper Sec. V.E): missions, turbulence, the compiled closed loop, simulation, metrics.

- ``mission``     missions: trimming-trajectory segments as one reference
- ``turbulence``  Dryden gusts
- ``controller_tick``  one compiled tick of the Eq. 23 controller (the loop's and the benchmark's)
- ``loop``        the closed loop's ticks, compiled (sensors, the Eq. 23 controller, the truth model)
- ``simulate``    closed-loop nonlinear simulation with multi-rate sensors (SimSettings, SimResult)
- ``metrics``     tracking metrics of a flown run

The public names below (``__all__``) are imported from their modules on first use (core.faces):
``import core.flight`` stays cheap. docs/api.md shows each of them.
"""

from core.faces import lazy_face

#: module (relative to this package) -> the public names it defines
_FROM = {
    "mission": ("Mission", "Segment", "load_mission", "builtin_mission", "mission_from_toml"),
    "simulate": ("SimSettings", "SimResult", "simulate", "simulate_many"),
    "metrics": ("FlightMetrics", "SegmentMetrics", "flight_metrics"),
    "turbulence": ("Dryden",),
}

__all__ = [name for names in _FROM.values() for name in names]
__getattr__, __dir__ = lazy_face(__name__, _FROM)
