"""The Hummingbird's gain-scheduled multi-rate design family (paper Sec. V.C-D, on the quadrotor).

At each grid point alpha_0 = gamma_0 of the flight-path angle (the speed, yaw rate and psi_CT fixed): the
quadrotor's trim with its drag (core.quadrotor.trim), the error Jacobians A_e, B_e of Eq. 31 about it
(core.quadrotor.linear), the ZOH at the suite's base tick (Eq. 16), then the grid every vehicle shares
(core.multirate.grid_design: Theorem III.3, h2syn, the quadratic fit of C_K in alpha).

The measured outputs are every vehicle's error state (C_dm = I_12), the regulated errors y_er = [p_e;
psi_e]; the inputs are the four rotor speeds [rad/s], so the weights are the quadrotor's own
(core.quadrotor.weights: a rotor-speed increment of 1 rad/s is a small step, a collective's of 1 rad is
not). No disk cache yet: a family takes about as long as the helicopter's to design.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from core.errors import InputError, check_finite
from core.limits import check_grid_points
from core.multirate.grid_design import GridFamily, Progress, dense_radii, design_grid, frozen_loop
from core.multirate.local_design import SweepResult, table1_sweep
from core.multirate.sampling import Schedule
from core.multirate.structure import H2Weights, zoh
from core.multirate.suite import SensorSuite
from core.quadrotor.linear import error_jacobians
from core.quadrotor.sensors import default_suite, suite_schedule
from core.quadrotor.trim import QuadTrim, trim
from core.quadrotor.weights import DEFAULT_WEIGHTS
from core.vehicles.channels import MEASURED
from core.vehicles.error_space import regulated_output_matrix

__all__ = ["QuadDesignConfig", "QuadFamily", "ALPHA_GRID_DEG", "linearize", "design_family", "dense_check", "table1"]

#: the flight-path angles of the grid points [deg]: climbs and descents to 40 deg at the design speed
ALPHA_GRID_DEG = (-40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0)


@dataclass(frozen=True)
class QuadDesignConfig:
    """Everything a quadrotor design family depends on: the trim parameters phi_0 (``speed`` [m/s],
    ``yaw_rate`` [rad/s], ``psi_ct`` [rad]), the grid ``alpha_grid_deg`` [deg], the H2 ``weights`` and the
    sensor ``suite`` (default: the Hummingbird's, core.quadrotor.sensors.default_suite). InputError for a
    non-finite parameter, a grid of fewer than 3 or unsorted angles, or a suite the quadrotor cannot fly."""

    #: the vehicle (core.fleet.registry)
    vehicle: ClassVar[str] = "hummingbird"

    speed: float = 2.0
    yaw_rate: float = 0.0
    psi_ct: float = 0.0
    alpha_grid_deg: tuple[float, ...] = ALPHA_GRID_DEG
    weights: H2Weights = field(default=DEFAULT_WEIGHTS)
    suite: SensorSuite = field(default_factory=default_suite)

    def __post_init__(self) -> None:
        for name in ("speed", "yaw_rate", "psi_ct"):
            check_finite(f"QuadDesignConfig: {name}", getattr(self, name))
        if not isinstance(self.suite, SensorSuite):
            raise InputError(f"QuadDesignConfig: suite must be a SensorSuite, got {type(self.suite).__name__}")
        try:
            suite_schedule(self.suite)  # the quadrotor's channels and inputs: refused here, named
        except InputError as exc:
            raise InputError(f"QuadDesignConfig: sensor suite: {exc}") from None
        grid = tuple(float(a) for a in self.alpha_grid_deg)
        if len(grid) < 3 or list(grid) != sorted(set(grid)) or any(not math.isfinite(a) or abs(a) >= 90 for a in grid):
            raise InputError(f"QuadDesignConfig: the alpha grid must be at least 3 strictly increasing angles inside "
                             f"(-90, 90) deg, got {grid}")
        check_grid_points(len(grid), self.suite.h, "QuadDesignConfig: ")
        object.__setattr__(self, "alpha_grid_deg", grid)
        if not isinstance(self.weights, H2Weights):
            raise InputError(f"QuadDesignConfig: weights must be H2Weights, got {type(self.weights).__name__}")

    @property
    def base_period(self) -> float:
        return self.suite.base_period

    @property
    def position_period(self) -> float:
        """The GPS's period [s]: the sensor measuring the position x."""
        return self.suite.sensor_of("x").period

    @property
    def schedule(self) -> Schedule:
        return suite_schedule(self.suite)

    @property
    def sensor_suite(self) -> SensorSuite:
        return self.suite

    @property
    def sensor_noise(self) -> tuple[float, ...]:
        """The flight's sensor noise per measured channel (core.vehicles.channels.MEASURED), the suite's."""
        return self.suite.noise_std(MEASURED)

    @property
    def alphas(self) -> np.ndarray:
        return np.radians(self.alpha_grid_deg)

    def with_position_period(self, period: float) -> QuadDesignConfig:
        """The same design with the GPS every ``period`` seconds."""
        return replace(self, suite=self.suite.with_period(self.suite.sensor_of("x").name, period))

    def schedule_at(self, position_period: float) -> Schedule:
        """The schedule with the GPS every ``position_period`` seconds, everything else as it is (the H2-norm
        sweep of :func:`table1`; not checked against the design limits, as no family is designed from it)."""
        return suite_schedule(self.suite.with_period(self.suite.sensor_of("x").name, position_period))

    def key(self) -> str:
        """A stable hash of the configuration (a task's name in a campaign's graph: equal configurations, one
        design)."""
        import hashlib
        import json
        from dataclasses import asdict

        blob = json.dumps({"vehicle": self.vehicle, **asdict(self)}, sort_keys=True, default=repr).encode()
        return hashlib.sha256(blob).hexdigest()[:20]

    def single_rate(self) -> QuadDesignConfig:
        """The single-rate twin: every sensor and actuator at the base tick."""
        return replace(self, suite=self.suite.single_rate())


@dataclass(frozen=True)
class QuadFamily(GridFamily):
    """The Hummingbird's designed family (core.multirate.grid_design.GridFamily) of a QuadDesignConfig."""

    config: QuadDesignConfig
    trims: tuple[QuadTrim, ...]

    def trim_at(self, alpha: float) -> QuadTrim:
        c = self.config
        return trim(c.speed, alpha, c.yaw_rate, c.psi_ct)


def linearize(config: QuadDesignConfig, alpha: float, trim_point: QuadTrim | None = None):
    """(A_d, B_d, C_dm, C_dr, trim) at ``alpha``: Eq. 31 of the quadrotor's design model discretized with the
    ZOH of Eq. 16 at the suite's base tick; y_m = x_e (C_dm = I_12), y_r = [p_e; psi_e]."""
    tr = trim_point or trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    Ad, Bd = zoh(A_e, B_e, config.base_period)
    Cm = np.eye(12)
    return Ad, Bd, Cm, regulated_output_matrix(), tr


def design_family(config: QuadDesignConfig, progress: Progress | None = None) -> QuadFamily:
    """Design C_K at every grid point of ``config`` and fit the quadratic family (module docstring). TrimError
    or InputError for a grid point the quadrotor cannot trim, SynthesisError (with the Theorem III.3 report)
    for a failed design, each naming the grid point."""
    t0 = time.perf_counter()
    grid = design_grid(config.alphas, lambda a: linearize(config, a), config.schedule, config.weights, progress)
    return QuadFamily(config=config, alphas=config.alphas, trims=grid.trims, controllers=grid.controllers,
                      norms=grid.norms, fit=grid.fit, reports=grid.reports, design_s=time.perf_counter() - t0,
                      residuals=grid.residuals)


def dense_check(family: QuadFamily, n: int = 201, progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sec. V.D's a posteriori check (core.multirate.grid_design.dense_radii): the largest multiplier modulus of
    the frozen loop with the interpolated C_K on ``n`` alphas spanning the grid, each with its own trim and
    linearization. Returns (alphas [rad], radii)."""
    def loop_at(alpha: float):
        *point, _ = linearize(family.config, alpha)
        return frozen_loop(tuple(point), family.schedule, family.fit.controller(alpha))

    return dense_radii(family.alpha_range, loop_at, n, progress)


def table1(config: QuadDesignConfig, periods=(0.01, 0.02, 0.05, 0.1, 0.2, 0.4), alpha: float = 0.0) -> SweepResult:
    """The closed-loop H2 norm against the GPS period at one operating point (the paper's Table 1 on the
    quadrotor): the GPS of ``config``'s suite every period of ``periods`` [s], everything else as ``config``
    samples it (core.multirate.local_design.table1_sweep; a failed point gives nan and its message)."""
    tr = trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    return table1_sweep(A_e, B_e, np.eye(12), regulated_output_matrix(), config.weights, periods,
                        schedule_for=config.schedule_at)
