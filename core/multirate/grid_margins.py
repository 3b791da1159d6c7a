"""Margins of any vehicle's frozen multi-rate loops, multi-rate beside single-rate.

At each grid point alpha_0 of a design family (core.multirate.grid_design.GridFamily): the plant the local
design linearizes (the vehicle's ``linearize_at(config, alpha)``: Eq. 31 in the error space, ZOH at t_s,
Eq. 16), outputs y = [y_m; e] = [C_dm; C_dr] x (the reference left out), closed through the periodic
controller C(alpha_0) of Eq. 21-22 (core.multirate.structure.local_controller on the grid point's C_K),
u = C y. Off the grid (``alphas`` given) the controller is the interpolated one (GridFamily.local_controller)
around that alpha's own linearization. The margins, their conventions and what the disk margin covers:
core.periodic.margins. The vehicles' own entries: core.rotorcraft.margins, core.quadrotor.margins.

The JSON layout (:func:`margins_payload`): ``{"multi": {"points": [...]}, "single": {"points": [...]}}``,
one point per alpha, ``{"alpha": rad, "inputs": {NAME: {"gain_margin": [lower, upper],
"delay_margin_ticks": d, "delay_margin_s": s, "phase_margin_rad": p, "disk_margin": a}}, "sensors":
{...}, "input_disk_margin": a, "spectral_radius": r}``; a margin that is infinite (none found up to the
stated bound) is written null.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from core.multirate.structure import local_controller
from core.periodic.margins import GAIN_BOUND, MAX_DELAY, TOL, LoopMargins, loop_margins
from core.periodic.systems import PeriodicSS

__all__ = ["FamilyMargins", "grid_margins", "margins_payload", "frozen_parts", "frozen_responses"]


@dataclass(frozen=True)
class FamilyMargins:
    """The margins of a family's frozen loops: ``alphas`` [rad] and one LoopMargins per alpha."""

    alphas: np.ndarray
    loops: tuple[LoopMargins, ...]


def grid_margins(design: Any, linearize_at: Callable[..., tuple], inputs: Sequence[str], outputs: Sequence[str],
                 alphas: Sequence[float] | None = None, tol: float = TOL, gain_bound: float = GAIN_BOUND,
                 max_delay: int = MAX_DELAY, phases: bool = True, sensors: bool = True) -> FamilyMargins:
    """The margins (core.periodic.margins.loop_margins) at every grid point of ``design`` with its designed
    C_K, or at ``alphas`` [rad] with the interpolated one; ``linearize_at(config, alpha)`` returns (A_d, B_d,
    C_dm, C_dr, ...), ``inputs`` and ``outputs`` name the plant's inputs and the controller's inputs."""
    config = design.config
    at = design.alphas if alphas is None else np.asarray(alphas, dtype=float)
    loops = []
    for i, a in enumerate(at):
        plant, K = frozen_parts(design, linearize_at, float(a), i if alphas is None else None)
        loops.append(loop_margins(plant, K, config.base_period, tuple(inputs), tuple(outputs), gain_bound=gain_bound,
                                  max_delay=max_delay, tol=tol, phases=phases, sensors=sensors))
    return FamilyMargins(np.asarray(at), tuple(loops))


def frozen_parts(design: Any, linearize_at: Callable[..., tuple], alpha: float,
                 grid_index: int | None = None) -> tuple[PeriodicSS, PeriodicSS]:
    """The frozen loop's plant (outputs [C_dm; C_dr], the reference left out) and controller at ``alpha``: the
    controller C(alpha_0) of grid point ``grid_index`` as designed, or (None) the interpolated one."""
    Ad, Bd, Cm, Cr, *_ = linearize_at(design.config, float(alpha))
    C = np.vstack([Cm, Cr])
    plant = PeriodicSS.constant(Ad, Bd, C, np.zeros((C.shape[0], Bd.shape[1])))
    K = (local_controller(design.controllers[grid_index], design.schedule) if grid_index is not None
         else design.local_controller(float(alpha)))
    return plant, K


def frozen_responses(design: Any, linearize_at: Callable[..., tuple], alpha: float, omegas: np.ndarray,
                     sides: tuple[str, ...] = ("input", "output")) -> dict:
    """The frozen loop at ``alpha`` (interpolated controller) broken at all plant inputs ("input") and at all
    sensors ("output"), each of ``sides`` (core.periodic.responses.loop_response): the return ratio's singular
    values and the largest singular values of S and T at ``omegas`` [rad/s]. The output side is the larger
    (16 sensors against 4 inputs per tick: some 60x the work on the paper's suite)."""
    from core.periodic.margins import break_loop
    from core.periodic.responses import loop_response

    plant, K = frozen_parts(design, linearize_at, alpha)
    ts = design.config.base_period
    return {side: loop_response(break_loop(plant, K, brk, range(n)), omegas, ts)
            for side, brk, n in (("input", "input", plant.ninputs), ("output", "sensor", plant.noutputs))
            if side in sides}


def _num(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


def _ticks(x: float) -> int | None:
    return None if not math.isfinite(x) else int(x)


def _points(fm: FamilyMargins) -> list[dict]:
    def channels(chs) -> dict:
        return {c.name: {"gain_margin": [_num(c.gain[0]), _num(c.gain[1])], "delay_margin_ticks": _ticks(c.delay_ticks),
                         "delay_margin_s": _num(c.delay_s), "phase_margin_rad": _num(c.phase),
                         "disk_margin": _num(c.disk)} for c in chs}
    return [{"alpha": float(a), "inputs": channels(lm.inputs), "sensors": channels(lm.sensors),
             "input_disk_margin": _num(lm.input_disk), "spectral_radius": lm.spectral_radius, "h": lm.h,
             "ts": lm.ts} for a, lm in zip(fm.alphas, fm.loops)]


def margins_payload(multi: FamilyMargins, single: FamilyMargins, tol: float = TOL, gain_bound: float = GAIN_BOUND,
                    max_delay: int = MAX_DELAY) -> dict:
    """The JSON of the module's docstring, with the bounds the margins were searched to."""
    return {"multi": {"points": _points(multi)}, "single": {"points": _points(single)},
            "bounds": {"tolerance": tol, "gain_bound": gain_bound, "max_delay_ticks": max_delay,
                       "null": "no loss of stability found up to the bound"}}
