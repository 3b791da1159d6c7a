"""The Hummingbird's truth-model parameter errors (core.vehicles.model_error: the text form ``NAME=CHANGE``).

Names: ``mass`` [kg], the inertias ``Ixx``, ``Iyy``, ``Izz`` [kg m^2], the rotor coefficients ``k_eta``
(thrust), ``k_m`` (yaw moment), ``k_d`` (rotor drag) and ``k_z`` (induced inflow), the frame drag ``c_Dx``,
``c_Dy``, ``c_Dz`` and the motor time constant ``tau_m`` [s] (core.quadrotor.params). Each takes a relative
change or an absolute one in its unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core.vehicles.model_error import ParameterErrors

__all__ = ["PARAMETERS", "QuadModelError"]

#: name -> (HummingbirdParams fields it changes, unit, relative changes allowed)
PARAMETERS: dict[str, tuple[tuple[str, ...], str, bool]] = {
    "mass": (("m",), "kg", True),
    "Ixx": (("Ixx",), "kg m^2", True),
    "Iyy": (("Iyy",), "kg m^2", True),
    "Izz": (("Izz",), "kg m^2", True),
    "k_eta": (("k_eta",), "N/(rad/s)^2", True),
    "k_m": (("k_m",), "N m/(rad/s)^2", True),
    "k_d": (("k_d",), "kg/rad", True),
    "k_z": (("k_z",), "kg/rad", True),
    "c_Dx": (("c_Dx",), "N/(m/s)^2", True),
    "c_Dy": (("c_Dy",), "N/(m/s)^2", True),
    "c_Dz": (("c_Dz",), "N/(m/s)^2", True),
    "tau_m": (("tau_m",), "s", True),
}


@dataclass(frozen=True)
class QuadModelError(ParameterErrors):
    """The Hummingbird's parameter errors (module docstring), applied to core.quadrotor.params.HummingbirdParams."""

    PARAMETERS: ClassVar[dict[str, tuple[tuple[str, ...], str, bool]]] = PARAMETERS
    EXAMPLE: ClassVar[str] = "mass=+10% or k_eta=-5%"
