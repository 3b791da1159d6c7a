"""Truth-model parameter errors: the helicopter flown differs from the one designed for.

The text form (``--model-error``, campaign specs) is a comma-separated list of
``NAME=CHANGE``; a change ending in ``%`` is relative, otherwise it is added
in the parameter's SI unit:

    mass=+10%,Ixx=-15%,S_x=+0.02,cg_z=+0.01

Names (:data:`PARAMETERS`): ``mass`` [kg], the inertias ``Ixx``, ``Iyy``,
``Izz`` [kg m^2], the fuselage drag areas ``S_x``, ``S_y``, ``S_z`` [m^2],
and ``cg_z`` [m], a vertical c.g. offset (positive: the c.g. lower, so both hub
heights above it, h_mr and h_tr, grow by that much; absolute only). A
longitudinal c.g. offset is not offered: the model places the main-rotor hub
on the c.g. axis and has no parameter for its moment arm.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

from core.errors import InputError, did_you_mean
from core.rotorcraft.params import XCellParams

__all__ = ["PARAMETERS", "ModelError"]

#: name -> (XCellParams fields it changes, unit, relative changes allowed)
PARAMETERS = {
    "mass": (("m",), "kg", True),
    "Ixx": (("Ixx",), "kg m^2", True),
    "Iyy": (("Iyy",), "kg m^2", True),
    "Izz": (("Izz",), "kg m^2", True),
    "S_x": (("S_x",), "m^2", True),
    "S_y": (("S_y",), "m^2", True),
    "S_z": (("S_z",), "m^2", True),
    "cg_z": (("h_mr", "h_tr"), "m", False),
}
#: the largest relative change accepted: beyond it the model is another helicopter
MAX_RELATIVE = 0.5
_ITEM = re.compile(r"^\s*([A-Za-z_]+)\s*=\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(%?)\s*$")


@dataclass(frozen=True)
class ModelError:
    """Changes to the truth model's parameters: (name, value, relative) triples, in order."""

    changes: tuple[tuple[str, float, bool], ...] = ()

    def __post_init__(self) -> None:
        seen = set()
        for name, value, relative in self.changes:
            if name not in PARAMETERS:
                raise InputError(f"model error: unknown parameter {name!r}: {did_you_mean(name, PARAMETERS, 'parameters')}")
            if name in seen:
                raise InputError(f"model error: {name} is given twice")
            seen.add(name)
            if not math.isfinite(value):
                raise InputError(f"model error: {name} change {value} must be finite")
            if relative and not PARAMETERS[name][2]:
                raise InputError(f"model error: {name} takes an absolute change in {PARAMETERS[name][1]}, not a percentage")
            if relative and abs(value) > MAX_RELATIVE:
                raise InputError(f"model error: {name} {value * 100:+.6g}% is beyond the +-{MAX_RELATIVE:.0%} accepted")

    @classmethod
    def parse(cls, text: str) -> ModelError:
        """The text form (module docstring); an empty string is no error."""
        if not isinstance(text, str):
            raise InputError(f"model error must be text like 'mass=+10%,Ixx=-15%', got {type(text).__name__}")
        if len(text) > 1000:
            raise InputError(f"model error: {len(text)} characters; the limit is 1000")
        changes = []
        for item in filter(None, (s.strip() for s in text.split(","))):
            m = _ITEM.match(item)
            if not m:
                raise InputError(f"model error: {item[:60]!r} is not NAME=CHANGE (for example mass=+10% or S_x=+0.02)")
            name, value, pct = m.group(1), float(m.group(2)), bool(m.group(3))
            changes.append((name, value / 100.0 if pct else value, pct))
        return cls(tuple(changes))

    def __str__(self) -> str:
        return ",".join(f"{n}={v * 100:+g}%" if rel else f"{n}={v:+g}" for n, v, rel in self.changes)

    def __bool__(self) -> bool:
        return bool(self.changes)

    def apply(self, params: XCellParams) -> XCellParams:
        """``params`` with the changes made; a change that leaves a parameter out of its
        range (a negative drag area, say) is refused by XCellParams with its name."""
        new = {}
        for name, value, relative in self.changes:
            for f in PARAMETERS[name][0]:
                old = getattr(params, f)
                new[f] = old * (1.0 + value) if relative else old + value
                if new[f] <= 0.0 and f != "h_mr":
                    raise InputError(f"model error {self}: {f} = {old:g} becomes {new[f]:g}; it must stay positive")
        try:
            return replace(params, **new)
        except InputError as exc:
            raise InputError(f"model error {self}: {exc}") from exc
