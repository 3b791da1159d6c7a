"""Truth-model parameter errors of any vehicle: the vehicle flown differs from the one designed for.

The text form (``--model-error``, campaign specs) is a comma-separated list of ``NAME=CHANGE``; a change
ending in ``%`` is relative, otherwise it is added in the parameter's SI unit, for example
``mass=+10%,Ixx=-15%``. Each vehicle states its names in a subclass of :class:`ParameterErrors`
(core.rotorcraft.model_error.ModelError, core.quadrotor.model_error.QuadModelError): for each, the fields of its
parameter class it changes, their unit and whether a relative change is allowed. A relative change is held
to +-:data:`MAX_RELATIVE`: beyond it the model is another vehicle.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from typing import Any, ClassVar

from core.errors import InputError, did_you_mean

__all__ = ["MAX_RELATIVE", "ParameterErrors"]

#: the largest relative change accepted
MAX_RELATIVE = 0.5
_ITEM = re.compile(r"^\s*([A-Za-z_]+)\s*=\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(%?)\s*$")


@dataclass(frozen=True)
class ParameterErrors:
    """Changes to a truth model's parameters: (name, value, relative) triples, in order. A subclass gives
    :attr:`PARAMETERS` (name -> (fields changed, unit, relative allowed)), :attr:`EXAMPLE` (its text in
    messages) and :attr:`MAY_CROSS_ZERO` (fields allowed to reach zero or below)."""

    PARAMETERS: ClassVar[dict[str, tuple[tuple[str, ...], str, bool]]] = {}
    EXAMPLE: ClassVar[str] = "mass=+10%"
    MAY_CROSS_ZERO: ClassVar[tuple[str, ...]] = ()

    changes: tuple[tuple[str, float, bool], ...] = ()

    def __post_init__(self) -> None:
        seen = set()
        for name, value, relative in self.changes:
            if name not in self.PARAMETERS:
                raise InputError(f"model error: unknown parameter {name!r}: "
                                 f"{did_you_mean(name, self.PARAMETERS, 'parameters')}")
            if name in seen:
                raise InputError(f"model error: {name} is given twice")
            seen.add(name)
            if not math.isfinite(value):
                raise InputError(f"model error: {name} change {value} must be finite")
            if relative and not self.PARAMETERS[name][2]:
                raise InputError(f"model error: {name} takes an absolute change in {self.PARAMETERS[name][1]}, "
                                 "not a percentage")
            if relative and abs(value) > MAX_RELATIVE:
                raise InputError(f"model error: {name} {value * 100:+.6g}% is beyond the +-{MAX_RELATIVE:.0%} accepted")

    @classmethod
    def parse(cls, text: str) -> Any:
        """The text form (module docstring); an empty string is no error."""
        if not isinstance(text, str):
            raise InputError(f"model error must be text like 'mass=+10%,Ixx=-15%', got {type(text).__name__}")
        if len(text) > 1000:
            raise InputError(f"model error: {len(text)} characters; the limit is 1000")
        changes = []
        for item in filter(None, (s.strip() for s in text.split(","))):
            m = _ITEM.match(item)
            if not m:
                raise InputError(f"model error: {item[:60]!r} is not NAME=CHANGE (for example {cls.EXAMPLE})")
            name, value, pct = m.group(1), float(m.group(2)), bool(m.group(3))
            changes.append((name, value / 100.0 if pct else value, pct))
        return cls(tuple(changes))

    def __str__(self) -> str:
        return ",".join(f"{n}={v * 100:+g}%" if rel else f"{n}={v:+g}" for n, v, rel in self.changes)

    def __bool__(self) -> bool:
        return bool(self.changes)

    def apply(self, params: Any) -> Any:
        """``params`` with the changes made; a change that leaves a parameter out of its range (a negative drag
        area, say) is refused, here or by the parameter class, with its name."""
        new = {}
        for name, value, relative in self.changes:
            for f in self.PARAMETERS[name][0]:
                old = getattr(params, f)
                new[f] = old * (1.0 + value) if relative else old + value
                if new[f] <= 0.0 and f not in self.MAY_CROSS_ZERO:
                    raise InputError(f"model error {self}: {f} = {old:g} becomes {new[f]:g}; it must stay positive")
        try:
            return replace(params, **new)
        except InputError as exc:
            raise InputError(f"model error {self}: {exc}") from exc
