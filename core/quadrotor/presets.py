"""The Hummingbird's H2 weight presets: TOML files in ``weight_presets/`` (package data), in the format every
vehicle shares (core.multirate.weight_book), with the quadrotor's ranges.

The ranges are the helicopter's (core.rotorcraft.presets.WEIGHT_RANGES) with the two input fields in rotor-speed
units: the input-increment weight divided by the ratio of the input ranges (core.quadrotor.weights.INPUT_SCALE,
1500 rad/s against 0.2 rad), the held input's random walk up to 100 rad/s per tick.
"""

from __future__ import annotations

from core.multirate.structure import H2Weights
from core.multirate.weight_book import WeightBook
from core.quadrotor.weights import INPUT_SCALE

__all__ = ["WEIGHT_RANGES", "BOOK", "preset_names", "load_weights"]

WEIGHT_RANGES = {
    "state": (0.0, 1e3),
    "integrator": (0.0, 1e2),
    "input_rate": (1.0 / INPUT_SCALE, 1e4 / INPUT_SCALE),
    "process_noise": (0.0, 10.0),
    "measurement_noise_std": (1e-6, 10.0),
    "regulated_noise_std": (1e-6, 10.0),
    "integrator_noise": (1e-7, 100.0),
    "increment_noise_std": (1e-6, 10.0),
}
BOOK = WeightBook("core.quadrotor", tuple(WEIGHT_RANGES.items()))


def preset_names() -> tuple[str, ...]:
    """The shipped presets' names ("default" first)."""
    return BOOK.names()


def load_weights(name_or_path: str) -> H2Weights:
    """A shipped preset by name, or a preset TOML file by path (InputError naming the file, key and limit)."""
    return BOOK.load(name_or_path)
