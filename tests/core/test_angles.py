"""core.angles: degrees as typed, radians inside, and the round trip exact."""

from __future__ import annotations

import math
import random

from core.angles import degrees_exact


def test_a_typed_angle_reads_back_as_typed_and_to_the_same_radians():
    for typed in (14.9, -50.0, 0.1, 7.5, 0.0, -0.3, 59.99, 1e-7):
        rad = math.radians(typed)
        assert degrees_exact(rad) == typed
        assert math.radians(degrees_exact(rad)) == rad
    assert math.degrees(math.radians(14.9)) != 14.9  # what the files said before


def test_any_radian_value_reads_back_exactly_when_a_decimal_can_and_else_is_the_nearest_degrees():
    rng = random.Random(1)
    for _ in range(20000):
        rad = rng.uniform(-math.pi, math.pi)
        d = degrees_exact(rad)
        if math.radians(d) != rad:  # no decimal of up to 17 digits maps back: the nearest degrees
            assert d == math.degrees(rad)
            assert all(math.radians(float(f"{d:.{p}g}")) != rad for p in range(1, 18))
        else:  # never longer than the plain conversion
            assert len(repr(d)) <= len(repr(math.degrees(rad)))
    assert math.isnan(degrees_exact(math.nan)) and degrees_exact(math.inf) == math.inf
