"""Margins of the helicopter's frozen loops, multi-rate beside single-rate (core.multirate.grid_margins, on the
helicopter's linearization: core.rotorcraft.design.linearize). Input channels are core.rotorcraft.sensors.INPUTS,
sensor channels the controller's inputs core.rotorcraft.paper.PAPER_OUTPUT_NAMES (12 measured, then the 4
regulated errors). The JSON layout: core.multirate.grid_margins.margins_payload.
"""

from __future__ import annotations

from typing import Sequence

from core.multirate.grid_margins import FamilyMargins, grid_margins, margins_payload
from core.periodic.margins import GAIN_BOUND, MAX_DELAY, TOL
from core.rotorcraft.design import linearize
from core.rotorcraft.family import DesignFamily
from core.rotorcraft.paper import PAPER_OUTPUT_NAMES
from core.rotorcraft.sensors import INPUTS

__all__ = ["FamilyMargins", "family_margins", "margins_payload"]


def family_margins(design: DesignFamily, alphas: Sequence[float] | None = None, tol: float = TOL,
                   gain_bound: float = GAIN_BOUND, max_delay: int = MAX_DELAY, phases: bool = True,
                   sensors: bool = True) -> FamilyMargins:
    """The margins (core.periodic.margins.loop_margins) at every grid point of ``design`` with its designed
    C_K, or at ``alphas`` [rad] with the interpolated one (core.multirate.grid_margins.grid_margins)."""
    return grid_margins(design, linearize, INPUTS, PAPER_OUTPUT_NAMES, alphas, tol, gain_bound, max_delay, phases,
                        sensors)
