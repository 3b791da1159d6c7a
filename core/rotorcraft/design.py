"""The helicopter's gain-scheduled multi-rate design family (paper Sec. V.C-D).

At each grid point alpha_0 = gamma_0 of the flight-path angle (the other
trim parameters phi_0 = (V_C, psidot_C, psi_CT) fixed): trim, error
Jacobians A_e, B_e (Eq. 31), ZOH at t_s (Eq. 16), the H2 plant on G_a
(Eq. 17), Theorem III.3, h2syn, and C_K. Then every C_K matrix entry is
fitted per tick by a quadratic in alpha (Sec. V.D; core.multirate.gain_scheduling).

The records DesignConfig and DesignFamily are in core.rotorcraft.family; the family
is cached on disk by a hash of its configuration (core.rotorcraft.design_cache), so a
repeated design loads instead of recomputing. Both are re-exported here.
"""

from __future__ import annotations

import math
import os  # noqa: F401  (tests/core/rotorcraft/test_design_cache.py patches os.replace through this module)
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from core.multirate.grid_design import NUMERIC_FAILURES, dense_radii, design_grid, frozen_loop, numeric_failure  # noqa: F401  (re-exported)
from core.multirate.local_design import table1_sweep
from core.multirate.structure import H2Weights, zoh
from core.periodic.systems import PeriodicSS
from core.rotorcraft.design_cache import (
    CACHE_FORMAT,  # noqa: F401  (re-exported: tests/core/rotorcraft/test_design_cache.py reads it here)
    _cache_load,  # noqa: F401  (the same)
    cached_family,
    evict_cache,
    store_family,
)
from core.rotorcraft.design_cache import cache_limit_bytes as _cache_limit_bytes  # noqa: F401  (the same)
from core.rotorcraft.error_space import error_jacobians, regulated_output_matrix
from core.rotorcraft.family import DEFAULT_WEIGHTS, PAPER_ALPHA_GRID_DEG, DesignConfig, DesignFamily
from core.rotorcraft.trim import Trim, trim

if TYPE_CHECKING:
    from core.flight.mission import Mission
    from core.multirate.suite import SensorSuite

__all__ = ["DesignConfig", "DesignFamily", "cached_family", "design_family", "design_for", "dense_check",
           "frozen_closed_loops", "linearize", "table1",
           "DEFAULT_WEIGHTS", "PAPER_ALPHA_GRID_DEG", "evict_cache"]

Progress = Callable[[float, str], None]

#: the paper's sensor noise levels (Sec. V.E): 0.02 m/s, 0.3 deg/s, 0.1 m, 0.5 deg.
NOISE_STD = (0.02, math.radians(0.3), 0.1, math.radians(0.5))


def linearize(config: DesignConfig, alpha: float, trim_point: Trim | None = None, model: str = "design"):
    """(A_d, B_d, C_dm, C_dr, trim) at alpha: Eq. 31 discretized with the ZOH of Eq. 16.

    y_m = x_e (C_dm = I_12) and y_r = [p_e; psi_e] (C_dr = C_er). ``model="truth"``
    linearizes the 16-state truth model (flapping, rotor speed, governor) about its
    own trim instead, with C_dm = [I_12 0]: the plant the designed loop really
    closes around, for checks (the design itself is always on the 12-state model).
    """
    tr = trim_point or trim(config.speed, alpha, config.yaw_rate, config.psi_ct, model=model)
    A_e, B_e = error_jacobians(tr, model=model)
    Ad, Bd = zoh(A_e, B_e, config.base_period)
    Cm = np.eye(12, A_e.shape[0])
    return Ad, Bd, Cm, regulated_output_matrix() @ Cm, tr


def design_family(config: DesignConfig, progress: Progress | None = None, cache: bool = True) -> DesignFamily:
    """Design C_K at every grid point and fit the quadratic family (Sec. V.D).

    Raises TrimError for a grid point outside the flight envelope and
    SynthesisError (with the Theorem III.3 report) for a failed design,
    each naming the grid point (the first in the grid's order). The syntheses of
    all grid points run in batches (core.multirate.grid_design.design_grid).
    ``progress(fraction, text)`` is called after each grid point's linearization
    and once the syntheses are done. With ``cache``, a family designed before with the same
    config is loaded from $MRTRACK_CACHE (default ~/.cache/mrtrack).
    """
    import time

    t0 = time.perf_counter()
    if cache:
        fam = cached_family(config)
        if fam is not None:
            if progress:
                progress(1.0, "loaded from cache")
            return fam
    grid = design_grid(config.alphas, lambda a: linearize(config, a), config.schedule, config.weights, progress)
    fam = DesignFamily(
        config=config,
        alphas=config.alphas,
        trims=grid.trims,
        controllers=grid.controllers,
        norms=grid.norms,
        fit=grid.fit,
        reports=grid.reports,
        design_s=time.perf_counter() - t0,
        residuals=grid.residuals,
    )
    if cache:
        store_family(fam)
    return fam


def design_for(mission: Mission, sensors: str | SensorSuite = "multi", progress=None,
               position_period: float | None = None, weights: H2Weights | None = None,
               base_period: float | None = None) -> DesignFamily:
    """The design family a mission is flown with: phi_0 from the mission, the sensors ("multi", "single", a
    built-in suite's name or a suite file, or a SensorSuite: DesignConfig.for_mission), the GPS period [s]
    (default: the suite's, 0.4 s for "multi"), the H2 weights (default: the mission's preset,
    core.rotorcraft.presets.preset_for) and the base tick [s] (default: the suite's, else 0.02)."""
    config = DesignConfig.for_mission(mission, sensors, position_period, weights, base_period)
    return design_family(config, progress=progress)


def frozen_closed_loops(design: DesignFamily, alphas, model: str = "design") -> list[PeriodicSS]:
    """The frozen-alpha loops y^A -> C_K(alpha) -> y^C around G_a(alpha), each with its own
    trim and linearization and the interpolated C_K (the reference input left out).
    ``model="truth"``: G_a built on the truth model's linearization (:func:`linearize`)."""
    return [_frozen_loop(design, float(a), model) for a in alphas]


def _frozen_loop(design: DesignFamily, alpha: float, model: str) -> PeriodicSS:
    """One loop of :func:`frozen_closed_loops`, at ``alpha``."""
    *point, _ = linearize(design.config, alpha, model=model)
    return frozen_loop(tuple(point), design.schedule, design.fit.controller(alpha))


def dense_check(design: DesignFamily, n: int = 201, model: str = "design",
                progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A posteriori check (Sec. V.D): the largest closed-loop multiplier modulus with the
    interpolated controller, on n frozen alpha values spanning the grid.

    Each point uses the true linearization at that alpha (its own trim), not an
    interpolated plant; ``model="truth"`` closes the loop around the truth model's
    linearization instead. ``progress(fraction, text)`` is called after each point (an
    exception it raises stops the check there: the dashboard's worker cancels it so). Returns
    (alphas [rad], radii).
    """
    return dense_radii(design.alpha_range, lambda a: _frozen_loop(design, a, model), n, progress)


def table1(config: DesignConfig, periods: Sequence[float] = (0.02, 0.04, 0.1, 0.2, 0.4), alpha: float = 0.0):
    """Closed-loop H2 norm against the position sampling period at one operating point (Table 1): the GPS of
    ``config``'s suite sampled every period of ``periods`` [s], everything else as ``config`` samples it."""
    tr = trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    return table1_sweep(
        A_e, B_e, np.eye(A_e.shape[0]), regulated_output_matrix(), config.weights, periods,
        schedule_for=config.schedule_at,
    )
