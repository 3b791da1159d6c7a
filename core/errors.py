"""One exception type per kind of failure.

Every message names the offending value and the limit it broke, so that the
CLI can print it as is and the dashboard can show it as a notification.
"""

from __future__ import annotations

import difflib
import math


def check_finite(label: str, value: object) -> None:
    """InputError "``label`` = value must be a finite number" unless ``value`` is a finite int or float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{label} = {fmt(value)} must be a finite number")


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
    """A computation stopped on request (cooperative cancellation): not a failure, so not an MRTrackError.

    Long loops (``core.flight.simulate.simulate`` and ``simulate_many``, between compiled chunks of at most
    50 ticks; the design family, between grid points) take ``cancel: Callable[[], bool] | None``;
    when it returns True they raise ``Cancelled`` and the partial result is discarded. The
    dashboard's worker uses it so that a newer request stops a running job instead of waiting.
    """


def did_you_mean(name: str, valid, what: str = "keys") -> str:
    """The hint after an unknown name: the closest valid one, or the list of valid ones."""
    valid = tuple(valid)
    close = difflib.get_close_matches(name, valid, n=1, cutoff=0.6)
    return f"did you mean {close[0]}?" if close else f"valid {what} are {', '.join(valid)}"


def fmt(value: object) -> str:
    """A number as it belongs in an error message: ``%.6g`` for reals (no 300-digit floats),
    ``repr`` (shortened to 60 characters) for anything else."""
    if isinstance(value, bool):
        return repr(value)
    if isinstance(value, (int, float)):
        if isinstance(value, int) and abs(value) < 10**12:
            return str(value)
        short = repr(float(value))
        return short if len(short) <= 12 else f"{float(value):.6g}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class AccuracyWarning(UserWarning):
    """A result computed, but less accurately than its documented threshold (the message names the
    measured error and the threshold); issued with :func:`warnings.warn` and also kept on the result."""
