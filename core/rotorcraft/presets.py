"""H2 weight presets: the helicopter design plant's weights and noise levels as TOML files.

A preset is a flat TOML table whose keys are the fields of
:class:`core.multirate.structure.H2Weights`; each value is a number (the same on every
channel) or an array with one entry per channel of this plant (:data:`CHANNELS`).
The shipped presets live beside this module in ``weight_presets/NAME.toml``, each
with a comment saying where it comes from; ``mrtrack calibrate --out`` writes
files of the same form.

A file is untrusted input: an unknown key (with the closest valid one), a
value of the wrong type, length or sign is an :class:`InputError` naming the
file, the key and the limit.
"""

from __future__ import annotations

from core.multirate.structure import H2Weights
from core.multirate.weight_book import CHANNELS, MAX_PRESET_BYTES, WeightBook
from core.multirate.weight_book import weights_to_toml as _weights_to_toml

__all__ = ["START_PRESET", "MISSION_PRESETS", "preset_for", "weights_for", "CHANNELS", "WEIGHT_RANGES", "check_weights",
           "preset_names", "preset_matching", "load_weights", "weights_from_toml",
           "weights_to_toml"]

#: Channel count of every H2Weights field on the helicopter's G_a (core.multirate.weight_book.CHANNELS): 12
#: error states [v_e, omega_e, p_e, lambda_e], 4 inputs [collective, lon, lat, tail], 4 regulated [p_e, psi_e].
CHANNELS = CHANNELS

#: The range of every channel of each field [SI: 1/unit for the weights, the channel's unit for the
#: noise levels], for every front end: a weights file, a session file, a campaign spec and the dashboard's
#: per-channel boxes refuse a value outside it (the dashboard's sliders offer a part of it). Beyond it
#: the synthesis loses its digits or overflows (a state weight of 1e308 made the filter's matrices inf)
#: or the design is one no actuator flies (an input-increment weight of 1e-300).
WEIGHT_RANGES = {
    "state": (0.0, 1e3),
    "integrator": (0.0, 1e2),
    "input_rate": (1.0, 1e4),
    "process_noise": (0.0, 10.0),
    "measurement_noise_std": (1e-6, 10.0),
    "regulated_noise_std": (1e-6, 10.0),
    "integrator_noise": (1e-7, 1.0),
    "increment_noise_std": (1e-6, 10.0),
}

#: The preset a mission without one of its own (:data:`MISSION_PRESETS`) is designed with, and Table 1's
#: level design (no mission). "paper-calibrated" and not "default": with it the closed-loop H2 norm
#: grows with the GPS period as the paper's Table 1 does, and a noise-free flight degrades as the GPS
#: slows; with "default" it does not (a slower GPS looks better). docs/reproduction/README.md gives
#: both presets' numbers. The dataclass default ``DesignConfig().weights``, a configuration built field
#: by field without a mission, stays "default".
START_PRESET = "paper-calibrated"

#: The built-in missions (by name) designed with a preset of their own: the paper retunes its weights
#: for its second flight, for sensor-noise rejection (Sec. V.E, Fig. 7).
MISSION_PRESETS = {"paper-helix": "paper-helix"}


def preset_for(mission: object = None) -> str:
    """The name of the weights preset ``mission`` is designed with when no weights are given: the one
    place that says it, read by the library (core.rotorcraft.family.DesignConfig.for_mission,
    core.rotorcraft.design.design_for, core.studies.sweep), the command line (``--weights`` left out)
    and the dashboard (its start design, the preset it suggests when a mission is chosen).

    ``mission``: a core.flight.mission.Mission or its name, or None (no mission: Table 1's level
    design). A built-in mission of :data:`MISSION_PRESETS` by its name gets its own preset, every other
    mission (an edited or uploaded one too) :data:`START_PRESET`."""
    name = getattr(mission, "name", mission)
    return MISSION_PRESETS.get(name, START_PRESET) if isinstance(name, str) else START_PRESET


def weights_for(mission: object = None) -> H2Weights:
    """The H2 weights of :func:`preset_for` ``(mission)``."""
    return load_weights(preset_for(mission))


#: The helicopter's presets (core/rotorcraft/weight_presets, package data) and ranges: the format and its
#: checks are every vehicle's (core.multirate.weight_book); MAX_PRESET_BYTES the largest file read
BOOK = WeightBook("core.rotorcraft", tuple(WEIGHT_RANGES.items()))
MAX_PRESET_BYTES = MAX_PRESET_BYTES


def preset_names() -> tuple[str, ...]:
    """The shipped presets' names, sorted ("default" first)."""
    return BOOK.names()


def preset_matching(weights: H2Weights) -> str | None:
    """The name of the shipped preset whose weights are ``weights``, or None (read once, then cached:
    the shipped presets are package data)."""
    return BOOK.matching(weights)


def weights_from_toml(text: str, source: str = "<string>") -> H2Weights:
    """Parse a preset (schema in the module docstring)."""
    return BOOK.from_toml(text, source)


def check_weights(weights: H2Weights) -> H2Weights:
    """``weights`` when every channel of every field lies in :data:`WEIGHT_RANGES`; an InputError naming
    the field, the channel, the value and the range otherwise."""
    return BOOK.check(weights)


def load_weights(name_or_path: str) -> H2Weights:
    """A shipped preset by name (:func:`preset_names`), or a preset TOML file by path."""
    return BOOK.load(name_or_path)


def weights_to_toml(weights: H2Weights, comment: str = "") -> str:
    """The preset file of ``weights``, headed by ``comment`` (core.multirate.weight_book.weights_to_toml);
    :func:`weights_from_toml` reads it back to the same weights."""
    return _weights_to_toml(weights, comment)
