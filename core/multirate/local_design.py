"""One local design and Table 1 (paper Sec. III.D, V.D).

- :func:`design_local`: Theorem III.3 checked, the H2 plant built, C_K synthesized
  (core.periodic.h2.h2syn) and C(alpha_0) composed; :func:`design_locals` for several
  operating points at once (a design family's grid);
- :func:`table1_sweep`: the closed-loop H2 norm against the slow channel's period (Table 1).

The method in prose: docs/theory.md, sections 2-3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from core.errors import InputError, SynthesisError
from core.multirate.sampling import Schedule
from core.multirate.structure import H2Weights, h2_plant, local_controller, zoh
from core.multirate.theorem import TheoremReport, theorem_iii3s
from core.periodic.h2 import H2Result, h2syns
from core.periodic.systems import PeriodicSS

__all__ = ["LocalDesign", "design_local", "design_locals", "SweepResult", "table1_sweep"]


# -- the design pipeline -----------------------------------------------------------------
@dataclass(frozen=True)
class LocalDesign:
    """Result of :func:`design_local`.

    C_K: y^A -> y^C (state: prediction of G_a's state [x; x^I; x^D]);
    controller: C(alpha_0), [y_m; e] -> u, state [x^K; x^D; x^I] (Eq. 22);
    closed_loop: w -> z of the H2 plant with C_K; norm: its H2 norm (Eq. 33);
    plant: the H2 design plant (:func:`h2_plant`); report: Theorem III.3;
    h2: the full synthesis result.
    """

    C_K: PeriodicSS
    controller: PeriodicSS
    norm: float
    plant: PeriodicSS
    report: TheoremReport
    h2: H2Result

    @property
    def closed_loop(self) -> PeriodicSS:
        return self.h2.closed_loop  # formed on first use (core.periodic.h2.H2Result)


def design_local(
    Ad: np.ndarray, Bd: np.ndarray, Cdm: np.ndarray, Cdr: np.ndarray, schedule: Schedule, weights: H2Weights
) -> LocalDesign:
    """One local design at a frozen operating point (Sec. III.D, V.D).

    Checks Theorem III.3 first and raises SynthesisError (``condition`` = the
    first failed condition's key; the message is the full report) when a
    condition fails; then builds the H2 plant, synthesizes C_K with
    core.periodic.h2.h2syn and composes C(alpha_0). The one-point case of :func:`design_locals`.
    """
    out = design_locals([(Ad, Bd, Cdm, Cdr)], schedule, weights)[0]
    if isinstance(out, SynthesisError):
        raise out
    return out


def design_locals(points: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]], schedule: Schedule,
                  weights: H2Weights) -> list[LocalDesign | SynthesisError]:
    """:func:`design_local` at each operating point (Ad, Bd, Cdm, Cdr) of ``points``, one schedule and weights.

    Theorem III.3 is checked at all points together (core.multirate.theorem.theorem_iii3s) and the H2
    syntheses of all points run together (core.periodic.h2.h2syns: one batch through the Riccati fast
    path), each result equal to the point designed alone to round-off. A point whose
    design fails (Theorem III.3 or the synthesis) gets its SynthesisError in its place (returned,
    not raised); bad input raises InputError.
    """
    out: list = [None] * len(points)
    plants: dict[int, tuple[PeriodicSS, TheoremReport]] = {}
    reports = theorem_iii3s(points, schedule)  # the points' eigenvalues and singular values in stacked calls
    for i, ((Ad, Bd, Cdm, Cdr), report) in enumerate(zip(points, reports)):
        if not report.passed:
            out[i] = SynthesisError(
                "design_local: Theorem III.3 fails, G_a may not be stabilizable and detectable:\n" + str(report),
                report.failed[0].key,
            )
            continue
        plants[i] = (h2_plant(Ad, Bd, Cdm, Cdr, schedule, weights), report)
    results = h2syns([P for P, _ in plants.values()], schedule.n_outputs, schedule.n_inputs)
    for (i, (P, report)), res in zip(plants.items(), results):
        out[i] = res if isinstance(res, SynthesisError) else LocalDesign(
            C_K=res.controller,
            controller=local_controller(res.controller, schedule),
            norm=res.norm,
            plant=P,
            report=report,
            h2=res,
        )
    return out


@dataclass(frozen=True)
class SweepResult:
    """Closed-loop H2 norm against the slow channel's sampling period (paper Table 1).

    periods (s), h (ticks per period), norms (nan where the design failed),
    errors (the failure message or None), all of the same length.
    """

    periods: np.ndarray
    h: np.ndarray
    norms: np.ndarray
    errors: tuple[str | None, ...]


def table1_sweep(
    A: np.ndarray,
    B: np.ndarray,
    Cm: np.ndarray,
    Cr: np.ndarray,
    weights: H2Weights,
    periods: Sequence[float],
    schedule_for: Callable[[float], Schedule],
) -> SweepResult:
    """Closed-loop H2 norm of :func:`design_local` for each slow-channel period (Table 1).

    (A, B, Cm, Cr) is the continuous-time plant (Eq. 11); ``schedule_for(T)``
    gives the schedule with the slow channel at period T (the paper's suite:
    core.rotorcraft.paper.paper_schedule). Each point discretizes at the schedule's
    base tick (Eq. 16). A failed design gives nan and its message, so a
    sweep always returns every point.
    """
    norms: list[float] = []
    hs: list[int] = []
    errors: list[str | None] = []
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for T in periods:
        try:
            sch = schedule_for(float(T))
            if sch.base_period not in cache:
                cache[sch.base_period] = zoh(A, B, sch.base_period)
            Ad, Bd = cache[sch.base_period]
            d = design_local(Ad, Bd, Cm, Cr, sch, weights)
            norms.append(d.norm)
            hs.append(sch.h)
            errors.append(None)
        except (InputError, SynthesisError) as exc:
            norms.append(np.nan)
            hs.append(0)
            errors.append(str(exc))
    return SweepResult(np.asarray(periods, dtype=float), np.asarray(hs), np.asarray(norms), tuple(errors))
