"""One exception type per kind of failure (shared/DESIGN.md, "Conventions").

Every message names the offending value and the limit it broke, so that the
CLI can print it as is and the dashboard can show it as a notification.
"""

from __future__ import annotations

import math


def check_finite(label: str, value: object) -> None:
    """InputError "``label`` = value must be a finite number" unless ``value`` is a finite int or float."""
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{label} = {value!r} must be a finite number")


class MRTrackError(Exception):
    """Base class of every error the library raises on purpose."""


class InputError(MRTrackError, ValueError):
    """Bad input: a wrong shape, a non-finite value, a value outside its range."""


class SynthesisError(MRTrackError):
    """A design whose existence conditions fail.

    ``condition`` is a short machine-readable name of the failed condition
    (for example ``"stabilizable"`` or ``"unit-circle zero"``); the message
    says the same in words, with the evidence.
    """

    def __init__(self, message: str, condition: str):
        super().__init__(message)
        self.condition = condition


class TrimError(MRTrackError):
    """No admissible trim: a limit of the flight envelope or the solver failed."""


class Cancelled(Exception):
    """A long computation stopped because its caller asked it to: its ``cancel()`` callable returned True.

    Raised between compiled chunks of a flight (core.simulate, at most every 50 ticks); the
    partial result is discarded.
    """
