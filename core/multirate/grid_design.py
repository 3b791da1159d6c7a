"""A gain-scheduled family's grid, for any vehicle: each grid point linearized, the points designed in
batches, every C_K entry fitted in alpha (paper Sec. V.C-D).

:func:`design_grid` takes the grid alpha_0 (the flight-path angles [rad]) and a vehicle's
``linearize_at(alpha) -> (A_d, B_d, C_dm, C_dr, trim)`` (Eq. 31 discretized with the ZOH of Eq. 16, about
that vehicle's trim); the designs run through core.multirate.local_design.design_locals (Theorem III.3 and
h2syn), a bounded batch of points at a time (core.periodic.riccati.batch_size), and the controllers are
fitted per tick by a quadratic in alpha (core.multirate.gain_scheduling.fit_quadratic). The helicopter's
family (core.rotorcraft.design) and the quadrotor's (core.quadrotor.family) are this grid with their own
linearization, configuration and cache.

Errors name the grid point: the first failure in the grid's order (a point that does not trim is reported
after the points before it are designed, so an earlier synthesis failure is named first). A synthesis that
runs out of digits (inf or NaN entries, an SVD that does not converge) is a SynthesisError naming the
largest weight and the smallest positive one (:func:`numeric_failure`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Callable

import numpy as np

from core.errors import MRTrackError, SynthesisError
from core.multirate.gain_scheduling import QuadraticFamily, fit_quadratic
from core.multirate.local_design import design_locals
from core.multirate.sampling import Schedule
from core.multirate.structure import H2Weights, local_controller
from core.periodic.riccati import batch_size
from core.periodic.systems import PeriodicSS, lft

__all__ = ["GridDesign", "GridFamily", "dense_radii", "design_grid", "frozen_loop", "grid_point", "numeric_failure",
           "NUMERIC_FAILURES"]

Progress = Callable[[float, str], None]

#: what numpy and LAPACK raise when a synthesis runs out of digits (inf or NaN entries, an SVD that does
#: not converge): turned into a SynthesisError naming the weights by :func:`numeric_failure`
NUMERIC_FAILURES = (ValueError, ArithmeticError, np.linalg.LinAlgError)


def numeric_failure(exc: BaseException, weights: H2Weights, where: str) -> SynthesisError:
    """A SynthesisError for a synthesis that failed in its arithmetic, naming the largest weight and the
    smallest positive one (the usual cause: weights many decades apart, whose products overflow or lose
    every digit), with numpy's or LAPACK's own words."""
    entries = [(float(v), f.name) for f in fields(weights) for v in getattr(weights, f.name)]
    big = max(entries)
    small = min((e for e in entries if e[0] > 0), default=big)
    return SynthesisError(f"{where}: the synthesis failed numerically ({type(exc).__name__}: {exc}); the largest "
                          f"weight is {big[1]} = {big[0]:.6g} and the smallest positive one {small[1]} = "
                          f"{small[0]:.6g}: bring the weights closer together", "numerics")


@dataclass(frozen=True)
class GridDesign:
    """What :func:`design_grid` designed: per grid point the vehicle's trim, C_K (y^A -> y^C, h2syn's observer
    form), the closed-loop H2 norm (Eq. 33), the Theorem III.3 report (text) and the Riccati residuals (plain
    data); the quadratic fit of the C_K in alpha."""

    trims: tuple[Any, ...]
    controllers: tuple[PeriodicSS, ...]
    norms: np.ndarray
    fit: QuadraticFamily
    reports: tuple[str, ...]
    residuals: tuple[dict, ...]


@dataclass(frozen=True)
class GridFamily:
    """A designed gain-scheduled family of any vehicle: its configuration (the vehicle's record, its cache key),
    the grid ``alphas`` [rad] and per point the trim, C_K (y^A -> y^C), the closed-loop H2 norm (Eq. 33), the
    Theorem III.3 report and the Riccati residuals; ``fit``, the quadratic in alpha of every C_K entry; the
    seconds the design took. Picklable, so it can come back from a worker process."""

    config: Any
    alphas: np.ndarray
    trims: tuple[Any, ...]
    controllers: tuple[PeriodicSS, ...]
    norms: np.ndarray
    fit: QuadraticFamily
    reports: tuple[str, ...]
    design_s: float = 0.0
    residuals: tuple[dict, ...] = ()

    @property
    def schedule(self) -> Schedule:
        return self.config.schedule

    @property
    def alpha_range(self) -> tuple[float, float]:
        return float(self.alphas.min()), float(self.alphas.max())

    def local_controller(self, alpha: float) -> PeriodicSS:
        """C(alpha) (Eq. 21-22) with the interpolated C_K."""
        return local_controller(self.fit.controller(alpha), self.schedule)


def frozen_loop(point: tuple, schedule: Schedule, C_K: PeriodicSS) -> PeriodicSS:
    """The frozen-alpha loop y^A -> C_K -> y^C around G_a of the linearization ``point`` = (A_d, B_d, C_dm, C_dr)
    (Sec. V.D's a posteriori check: its spectral radius below 1 is a stable frozen loop); the reference input
    left out."""
    from core.multirate.structure import augmented_plant

    m = schedule.n_inputs
    Ad, Bd, Cdm, Cdr = point
    Ga = augmented_plant(Ad, Bd, Cdm, Cdr, schedule)
    # [w; u] -> [y; y] with w entering like u: lft closes u = C_K y, the loop matrix is what counts
    P = PeriodicSS(Ga.A, np.concatenate([Ga.B[:, :, :m]] * 2, axis=2), np.concatenate([Ga.C] * 2, axis=1),
                   np.zeros((schedule.h, 2 * Ga.noutputs, 2 * m)))
    return lft(P, C_K, Ga.noutputs, m)


def dense_radii(alpha_range: tuple[float, float], loop_at: Callable[[float], PeriodicSS], n: int = 201,
                progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sec. V.D's a posteriori check on any vehicle: the spectral radius of ``loop_at(alpha)`` (a frozen loop,
    :func:`frozen_loop`, with the interpolated C_K and the plant linearized at alpha itself) on ``n`` alphas
    spanning ``alpha_range`` [rad]. ``progress(fraction, text)`` after each point (an exception it raises stops
    the check there). Returns (alphas [rad], radii). A radius below 1 says that frozen loop is stable; it
    says nothing of the loop while alpha moves (the paper's slow-variation argument)."""
    lo, hi = alpha_range
    alphas = np.linspace(lo, hi, int(n))
    radii = np.empty(alphas.size)
    for i, a in enumerate(alphas):
        radii[i] = loop_at(float(a)).spectral_radius()
        if progress:
            progress((i + 1) / alphas.size, f"dense check {i + 1}/{alphas.size}")
    return alphas, radii


def grid_point(alpha: float) -> str:
    """How an error names the grid point ``alpha`` [rad]."""
    return f"grid point gamma = {math.degrees(alpha):.4g} deg"


def design_grid(alphas: np.ndarray, linearize_at: Callable[[float], tuple], schedule: Schedule, weights: H2Weights,
                progress: Progress | None = None) -> GridDesign:
    """Design C_K at every grid point ``alphas`` [rad] and fit the quadratic family (module docstring).
    ``progress(fraction, text)`` is called after each point's linearization and after each batch."""
    N = len(alphas)
    points: list[tuple] = []
    trims: list[Any] = []
    failed: Exception | None = None
    for i, a in enumerate(alphas):
        try:
            *point, tr = linearize_at(float(a))
        except Exception as exc:  # the grid points before it are designed first: an earlier failure is named first
            failed = exc
            break
        points.append(tuple(point))
        trims.append(tr)
        if progress:
            progress(0.5 * (i + 1) / N, f"linearized {grid_point(a)} ({i + 1}/{N})")
    Ks, norms, reports, residuals = [], [], [], []
    step = batch_size(schedule.h)  # the syntheses batched (core.periodic.h2.h2syns), a bounded batch at a time
    for j in range(0, len(points), step):
        try:
            designs = design_locals(points[j:j + step], schedule, weights)
        except MRTrackError as exc:
            exc.args = (f"{grid_point(alphas[j])}: {exc}",) + exc.args[1:]
            raise
        except NUMERIC_FAILURES as exc:
            raise numeric_failure(exc, weights, grid_point(alphas[j])) from exc
        for a, d in zip(alphas[j:j + step], designs):
            if isinstance(d, NUMERIC_FAILURES) and not isinstance(d, MRTrackError):
                raise numeric_failure(d, weights, grid_point(a)) from d
            if isinstance(d, Exception):
                d.args = (f"{grid_point(a)}: {d}",) + d.args[1:]
                raise d
            Ks.append(d.C_K)  # only what the family keeps: a LocalDesign holds its plant and Riccati solutions
            norms.append(d.norm)
            reports.append(str(d.report))
            assert d.h2.residuals is not None  # the Riccati route always reports them
            residuals.append(d.h2.residuals.as_dict())
        if progress:
            progress(0.5 + 0.5 * len(Ks) / N, f"designed {len(Ks)} of {N} grid points")
    if failed is not None:
        failed.args = (f"{grid_point(alphas[len(points)])}: {failed}",) + failed.args[1:]
        raise failed
    return GridDesign(trims=tuple(trims), controllers=tuple(Ks), norms=np.asarray(norms),
                      fit=fit_quadratic(alphas, Ks), reports=tuple(reports), residuals=tuple(residuals))

