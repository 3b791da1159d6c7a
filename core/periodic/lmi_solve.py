"""One SDP solve of the LMI route (core.periodic.lmi): Clarabel's settings, its one retry, what the solve
cost and returned, and how a status becomes a SynthesisError.

Clarabel (an interior-point solver, through cvxpy) stops at a primal-dual gap and residuals within
``tol_gap_abs``, ``tol_gap_rel`` and ``tol_feas``. SOLVER_OPTIONS asks for 1e-9; tighter (1e-10) often
stalls. A solve that stalls short of them ("optimal_inaccurate", Clarabel's AlmostSolved, about 1e-5) is
repeated once with RETRY_OPTIONS, ten times looser; options the caller passes are laid over
SOLVER_OPTIONS and disable the retry (:func:`_solve`). "optimal" is required, "optimal_inaccurate"
allowed only where the result is checked independently (the syntheses recompute their norm from the
closed loop they return; :func:`_require_optimal`); "infeasible" means no periodic controller makes the
closed loop stable with a finite H2 norm.

Conditioning. The data are brought to entries of size 1 by scalars (:func:`_scale`) before a problem is
built, and the Lyapunov variables are capped (CAP = 1e6 on their mean eigenvalue, :func:`_check_cap`): a plant
with no stabilizing controller otherwise gives a weakly infeasible SDP, whose cost grows without bound
while the residuals shrink, and Clarabel may end in a numerical error instead of a certificate. Weak
where the route is (core.periodic.lmi): near-singular optimal Gramians, closed loops near the unit
circle, and the size of each PSD cone (Clarabel's dense cone algebra).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from core.errors import InputError, SynthesisError
from core.periodic.systems import PeriodicSS

__all__ = ["SOLVER_OPTIONS", "RETRY_OPTIONS", "CAP", "SolveInfo"]


#: Clarabel settings used unless the caller passes ``solver_options``.
SOLVER_OPTIONS: dict[str, Any] = {
    "tol_gap_abs": 1e-9,
    "tol_gap_rel": 1e-9,
    "tol_feas": 1e-9,
    "tol_ktratio": 1e-7,
    "max_iter": 400,
}
#: When Clarabel stalls short of SOLVER_OPTIONS ("optimal_inaccurate"), the solve
#: is repeated once with these looser (still tight) tolerances; 1e-10 stalls often.
RETRY_OPTIONS: dict[str, Any] = {k: (v * 10 if k.startswith("tol") else v) for k, v in SOLVER_OPTIONS.items()}

_OK = ("optimal",)
_INFEASIBLE = ("infeasible", "infeasible_inaccurate")


@dataclass(frozen=True)
class SolveInfo:
    """What one cvxpy/Clarabel solve cost and returned.

    status: cvxpy's status string. compile_s: cvxpy's canonicalization time
    (``problem.compilation_time``); solve_s: Clarabel's own time
    (``solver_stats.solve_time``); total_s: wall time of the whole call,
    problem construction included. iterations: interior-point iterations.
    variables / constraints: scalar variables and PSD constraints.
    """

    status: str
    compile_s: float
    solve_s: float
    total_s: float
    iterations: int
    variables: int
    constraints: int


def _sym(M):
    return 0.5 * (M + M.T)


def _solve(prob: cp.Problem, options: dict[str, Any] | None, t0: float) -> SolveInfo:
    """Solve with Clarabel; one retry with RETRY_OPTIONS if it stalls ("optimal_inaccurate")."""
    iters = 0
    compile_s = solve_s = 0.0
    for attempt in (SOLVER_OPTIONS, RETRY_OPTIONS):
        opts = dict(attempt)
        if options:
            opts.update(options)
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                prob.solve(solver="CLARABEL", **opts)
        except cp.error.SolverError as exc:
            raise SynthesisError(
                f"LMI: Clarabel stopped with a numerical error ({exc}); the problem is too badly conditioned", "solver"
            ) from exc
        stats = prob.solver_stats
        compile_s += float(prob.compilation_time or 0.0)
        solve_s += float(stats.solve_time or 0.0) if stats is not None else 0.0
        iters += int(stats.num_iters or 0) if stats is not None else 0
        if prob.status != "optimal_inaccurate" or options:
            break
    return SolveInfo(
        status=str(prob.status),
        compile_s=compile_s,
        solve_s=solve_s,
        total_s=time.perf_counter() - t0,
        iterations=iters,
        variables=int(sum(v.size for v in prob.variables())),
        constraints=len(prob.constraints),
    )


def _require_optimal(info: SolveInfo, what: str, inaccurate_ok: bool = False) -> None:
    """Raise SynthesisError unless the solve is optimal (or merely inaccurate, when allowed).

    The synthesis routes allow Clarabel's "optimal_inaccurate" (AlmostSolved:
    gap and residuals within the reduced tolerances, about 1e-5): their norm is
    recomputed from the closed loop they return, so the controller is checked
    independently; the status is kept in ``info``.
    """
    if info.status in _INFEASIBLE:
        raise SynthesisError(
            f"{what}: the LMIs are infeasible (Clarabel status '{info.status}' after {info.iterations} iterations): "
            "no periodic controller makes the closed loop stable with a finite H2 norm",
            "infeasible",
        )
    if info.status not in _OK and not (inaccurate_ok and info.status == "optimal_inaccurate"):
        raise SynthesisError(
            f"{what}: Clarabel did not reach an optimum (status '{info.status}' after {info.iterations} iterations)",
            "solver",
        )


#: Bound on the mean eigenvalue of the (normalized) Lyapunov variables and of
#: the cost variables W_k of the state-feedback SDP. Without it a plant with
#: no stabilizing controller gives a weakly infeasible SDP (the cost grows
#: without bound while the residuals shrink) and Clarabel may end in a
#: numerical error instead of a certificate; with it the SDP is strictly
#: infeasible and Clarabel says so. The output-feedback SDP is not capped (a
#: cap there cost accuracy); its failures are explained by the two
#: state-feedback SDPs instead (:func:`_explain_failure`).
CAP = 1e6


def _check_cap(values, count: int, who: str, info: SolveInfo) -> None:
    total = sum(float(np.trace(v)) for v in values)
    if total >= 0.5 * CAP * count:
        raise SynthesisError(
            f"{who}: the Lyapunov variables reach the bound CAP = {CAP:g} (mean eigenvalue "
            f"{total / count:.3g}, Clarabel status '{info.status}'): the LMIs are infeasible for any "
            "reasonable H2 norm, there is no stabilizing controller or only one with an enormous norm",
            "infeasible",
        )


def _scale(*blocks: np.ndarray) -> float:
    """A positive scalar that brings the largest entry of the given blocks to about 1."""
    s = max((float(np.abs(b).max()) for b in blocks if b.size), default=1.0)
    return s if s > 0 else 1.0


def _check_system(sys: Any, who: str) -> PeriodicSS:
    if not isinstance(sys, PeriodicSS):
        raise InputError(f"{who}: expected a PeriodicSS, got {type(sys).__name__}")
    if sys.n == 0:
        raise InputError(f"{who}: the system has no state (n = 0); nothing to solve")
    return sys
