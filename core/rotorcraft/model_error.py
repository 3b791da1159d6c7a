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

from dataclasses import dataclass
from typing import ClassVar

from core.vehicles.model_error import MAX_RELATIVE, ParameterErrors

__all__ = ["PARAMETERS", "ModelError", "MAX_RELATIVE"]

#: name -> (XCellParams fields it changes, unit, relative changes allowed)
PARAMETERS: dict[str, tuple[tuple[str, ...], str, bool]] = {
    "mass": (("m",), "kg", True),
    "Ixx": (("Ixx",), "kg m^2", True),
    "Iyy": (("Iyy",), "kg m^2", True),
    "Izz": (("Izz",), "kg m^2", True),
    "S_x": (("S_x",), "m^2", True),
    "S_y": (("S_y",), "m^2", True),
    "S_z": (("S_z",), "m^2", True),
    "cg_z": (("h_mr", "h_tr"), "m", False),
}


@dataclass(frozen=True)
class ModelError(ParameterErrors):
    """The helicopter's parameter errors (module docstring; core.vehicles.model_error.ParameterErrors): applied
    to core.rotorcraft.params.XCellParams."""

    PARAMETERS: ClassVar[dict[str, tuple[tuple[str, ...], str, bool]]] = PARAMETERS
    EXAMPLE: ClassVar[str] = "mass=+10% or S_x=+0.02"
    MAY_CROSS_ZERO: ClassVar[tuple[str, ...]] = ("h_mr",)  # the main-rotor hub may sit at or below the c.g.
