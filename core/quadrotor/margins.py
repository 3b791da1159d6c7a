"""Margins of the Hummingbird's frozen loops, multi-rate beside single-rate (core.multirate.grid_margins, on its
linearization: core.quadrotor.family.linearize). Input channels are its rotor-speed commands
(core.quadrotor.sensors.INPUTS), sensor channels the controller's inputs: the 12 measured channels
(core.vehicles.channels.MEASURED), then the 4 regulated errors.
"""

from __future__ import annotations

from typing import Sequence

from core.multirate.grid_margins import FamilyMargins, grid_margins
from core.periodic.margins import GAIN_BOUND, MAX_DELAY, TOL
from core.quadrotor.family import QuadFamily, linearize
from core.quadrotor.sensors import INPUTS
from core.vehicles.channels import MEASURED, REGULATED_WITH

__all__ = ["family_margins", "OUTPUT_NAMES"]

#: the controller's inputs: y_m (12), then y_r = [p_e; psi_e] (4)
OUTPUT_NAMES = MEASURED + tuple(e for e, _ in REGULATED_WITH)


def family_margins(design: QuadFamily, alphas: Sequence[float] | None = None, tol: float = TOL,
                   gain_bound: float = GAIN_BOUND, max_delay: int = MAX_DELAY, phases: bool = True,
                   sensors: bool = True) -> FamilyMargins:
    """The margins at every grid point of ``design`` (or at ``alphas`` [rad], interpolated C_K)."""
    return grid_margins(design, linearize, INPUTS, OUTPUT_NAMES, alphas, tol, gain_bound, max_delay, phases,
                        sensors)
