"""The LMI route to periodic H2 analysis and synthesis (cvxpy + Clarabel).

The paper (Sec. V.D) notes that the periodic H2 problem "can be obtained by
solving two periodic Riccati equations or by the solution of two LMI
optimization problems" (its Ref. 2: Wisniewski & Stoustrup, "Periodic H2
Synthesis for Spacecraft Attitude Control with Magnetometers", JGCD 27(5),
2004). core.periodic.riccati / core.periodic.h2 is the
fast route; this module is the independent cross-check. Periodic Lyapunov
inequalities follow Bittanti & Colaneri, "Periodic Systems" (Springer 2009,
ch. 3 and 13) and de Souza & Trofino ("An LMI approach to the stabilization
of linear discrete-time periodic systems", IJC 73(8), 2000); the output-
feedback change of variables is the discrete-time one of de Oliveira,
Geromel & Bernussou (IJC 75(9), 2002), after Scherer, Gahinet & Chilali
(IEEE TAC 42(7), 1997), written tick by tick with periodic variables.

Convention: the paper's Eq. 33, the average over the period (as
core.periodic.systems.h2norm), every tick index taken modulo h:

    ||G||_2^2 = (1/h) sum_k tr(C_k P_k C_k' + D_k D_k'),
    P_{k+1} = A_k P_k A_k' + B_k B_k'.

The SDPs replace the equation by the inequality P_{k+1} >= A_k P_k A_k' +
B_k B_k' (as it stands when A_k is data, in Schur complement form when the
closed loop depends on decision variables) and minimize the same cost: any
feasible P_k bounds the Gramian from above, so the minimum is the norm.

Numerics. Clarabel is run with tight tolerances (1e-9 by default, see
``SOLVER_OPTIONS``; 1e-10 often stalls, and a stalled solve is repeated
once at 1e-8, ``RETRY_OPTIONS``; options passed by the caller are laid over
SOLVER_OPTIONS and disable the retry; each solve is run by
core.periodic.lmi_solve). The data are normalized (the w, z, u, y channels
scaled by scalars so that their blocks have entries of size 1) before the
problem is built, and the scaling is undone on the results;
the output-feedback SDP is also preconditioned by a balancing state
transformation from a pilot solve (see :func:`h2syn_lmi`), and the
state-feedback SDP can be solved in the coordinates of any stabilizing start
gain (``start``), which the helicopter's G_a needs: in its own coordinates the
SDP stops "optimal" with a bound 7.9 % and a design 2.6 % above the optimum,
in those of a start gain its design agrees with the Riccati route to 2.5e-13
and its bound to 6e-10 (benchmarks/bench_lmi.py --plant ga).

Where the route is weak: near-singular optimal Gramians (w, or in the
output-feedback case the sampled measurements, reach some state direction
only weakly: Clarabel then stalls at "optimal_inaccurate"), closed loops
with multipliers close to the unit circle (the Lyapunov matrices grow
without bound), plants with no stabilizing controller (the SDP is only
weakly infeasible; see ``CAP``), and size: Clarabel's cost per iteration
grows steeply with the size of each PSD cone (its dense cone algebra). On
the paper-sized stand-in (28 states, h = 20; benchmarks/bench_lmi.py, 2
shared cores) the norm of a 28-state closed loop takes about 20 s and 1 GB,
the state-feedback synthesis about 4.5 min and 7 GB (on the helicopter's G_a,
with a start gain, 2 min and 4 GB); output feedback at that size (cones of
4n + nw rows per tick) is out of reach: on G_a it passed 20 GB within 48 s
of setting up the problem. The solver's
objective is reported as ``bound``; ``norm`` is always recomputed from the
returned closed loop by the periodic Lyapunov equation (core.periodic.systems.h2norm).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Sequence

import cvxpy as cp
import numpy as np

from core.errors import InputError, SynthesisError
from core.periodic.common_lyapunov import Certificate, family_arrays, unstable_member
from core.periodic.lmi_solve import (
    CAP,  # noqa: F401  (re-exported, with the solver's options)
    RETRY_OPTIONS,
    SOLVER_OPTIONS,
    SolveInfo,
    _check_cap,
    _check_system,
    _require_optimal,
    _scale,
    _solve,
    _sym,
)
from core.periodic.plant import partition, sampled_channels
from core.periodic.systems import PeriodicSS, h2norm, lft

__all__ = [
    "SOLVER_OPTIONS",
    "RETRY_OPTIONS",
    "SolveInfo",
    "NormLMI",
    "StateFeedbackLMI",
    "OutputFeedbackLMI",
    "Certificate",
    "h2norm_lmi",
    "h2syn_state_feedback_lmi",
    "h2syn_lmi",
    "certify_family",
]


@dataclass(frozen=True)
class NormLMI:
    """Result of :func:`h2norm_lmi`: norm = sqrt of the SDP optimum; P: (h, n, n) Gramian bound."""

    norm: float
    P: np.ndarray
    info: SolveInfo


@dataclass(frozen=True)
class StateFeedbackLMI:
    """Result of :func:`h2syn_state_feedback_lmi`.

    F: (h, ncon, n), u_k = F_k x_k. closed_loop: w -> z, (A + B2 F, B1, C1 + D12 F, 0).
    norm: h2norm(closed_loop) (Lyapunov); bound: sqrt of the SDP optimum.
    P: (h, n, n), the Gramian bound of the closed loop.
    """

    F: np.ndarray
    closed_loop: PeriodicSS
    norm: float
    bound: float
    P: np.ndarray
    info: SolveInfo


@dataclass(frozen=True)
class OutputFeedbackLMI:
    """Result of :func:`h2syn_lmi`.

    controller: PeriodicSS y -> u, full order (n states), with feedthrough D_K.
    closed_loop: w -> z. norm: h2norm(closed_loop); bound: sqrt of the SDP optimum.
    X, Y: (h, n, n), the LMI variables (X_k the plant block of the closed-loop
    Gramian bound, Y_k the plant block of its inverse; for form = "dual" those of
    the dual, re-indexed to P's ticks). sampled: (h, nmeas) bool. form: "primal" or "dual".
    """

    controller: PeriodicSS
    closed_loop: PeriodicSS
    norm: float
    bound: float
    X: np.ndarray
    Y: np.ndarray
    sampled: np.ndarray
    form: str
    info: SolveInfo


# -- H2 norm -----------------------------------------------------------------------------
def h2norm_lmi(sys: PeriodicSS, solver_options: dict[str, Any] | None = None) -> NormLMI:
    """Periodic H2 norm (Eq. 33 convention) as an SDP over periodic Gramians.

        minimize   (1/h) sum_k tr(C_k P_k C_k') + (1/h) sum_k ||D_k||_F^2
        subject to P_{k+1} - A_k P_k A_k' - B_k B_k' >= 0,   k = 0..h-1, P_h = P_0

    (Bittanti & Colaneri 2009, ch. 3). A_k is data, so the inequality is
    already linear in P: it is imposed as it stands, an n x n cone per tick,
    rather than as its Schur complement [[P_{k+1} - B_k B_k', A_k P_k],
    [P_k A_k', P_k]] >= 0, which is equivalent but twice the size; Clarabel's
    cost grows like the cube of the cone's entries, so this matters (a 56-state
    closed loop with h = 2 took 450 s and 5 GB in the Schur form). P_k >= 0
    follows from the inequalities for a stable system. The minimizer is the
    periodic Gramian of core.periodic.systems.gramian. The system must be stable: the inequality alone
    does not see an unstable mode that B_k does not excite, so stability is
    checked first from the multipliers (InputError, as h2norm does).
    Data are normalized by sB = max|B| and sC = max|C|: P -> P / sB^2, the
    cost by (sB sC)^2.
    """
    sys = _check_system(sys, "h2norm_lmi")
    if not sys.is_stable():
        raise InputError(
            f"h2norm_lmi: the system is not stable (largest multiplier modulus {sys.spectral_radius():.6g} >= 1); "
            "its H2 norm is infinite"
        )
    t0 = time.perf_counter()
    h, n = sys.h, sys.n
    sB, sC = _scale(sys.B), _scale(sys.C)
    A, B, C = sys.A, sys.B / sB, sys.C / sC
    P = [cp.Variable((n, n), symmetric=True) for _ in range(h)]
    cons = []
    cost = 0
    for k in range(h):
        Pn = P[(k + 1) % h]
        cons.append(_sym(Pn - A[k] @ P[k] @ A[k].T - B[k] @ B[k].T) >> 0)
        cost = cost + cp.sum(cp.multiply(C[k].T @ C[k], P[k]))
    prob = cp.Problem(cp.Minimize(cost / h), cons)
    info = _solve(prob, solver_options, t0)
    _require_optimal(info, "h2norm_lmi")
    val = float(prob.value) * (sB * sC) ** 2 + float(np.sum(sys.D**2)) / h
    Pv = np.stack([_sym(p.value) * sB**2 for p in P])
    return NormLMI(norm=float(np.sqrt(max(val, 0.0))), P=Pv, info=info)


# -- state feedback -------------------------------------------------------------------------
def _split(P: PeriodicSS, nmeas: int, ncon: int, who: str):
    parts = partition(P, nmeas, ncon) if nmeas else None
    if parts is None:
        if int(ncon) != ncon or not 1 <= ncon < P.ninputs:
            raise InputError(f"{who}: ncon = {ncon} is out of range: it must be an integer from 1 to {P.ninputs - 1}")
        nw = P.ninputs - ncon
        z = P.noutputs
        parts = (P.A, P.B[:, :, :nw], P.B[:, :, nw:], P.C, P.C[:, z:], P.D[:, :, :nw], P.D[:, :, nw:],
                 P.D[:, z:, :nw], P.D[:, z:, nw:])
    A, B1, B2, C1, C2, D11, D12, D21, D22 = parts
    for name, M in (("D11", D11), ("D22", D22)):
        if np.any(M != 0):
            k = int(np.argwhere(M != 0)[0][0])
            raise InputError(f"{who}: requires {name} = 0, but {name} at tick {k} has max |entry| {np.abs(M[k]).max():.3g}")
    return A, B1, B2, C1, C2, D12, D21


def h2syn_state_feedback_lmi(
    P: PeriodicSS, ncon: int, nmeas: int = 0, solver_options: dict[str, Any] | None = None,
    start: np.ndarray | None = None,
) -> StateFeedbackLMI:
    """Optimal periodic state feedback u_k = F_k x_k for the H2 norm, by LMIs.

    Plant x+ = A x + B1 w + B2 u, z = C1 x + D12 u (D11 = 0); the last ``ncon``
    inputs are u; the last ``nmeas`` outputs (if any) are measurements and are
    ignored (the state is measured). With the change of variables L_k = F_k P_k:

        minimize   (1/h) sum_k tr W_k
        subject to [[P_{k+1} - B1_k B1_k',  A_k P_k + B2_k L_k],
                    [(.)',                  P_k               ]] >= 0,
                   [[W_k,  C1_k P_k + D12_k L_k],
                    [(.)', P_k                 ]] >= 0,

    the Schur complements of P_{k+1} >= (A + B2 F) P (A + B2 F)' + B1 B1' and
    W_k >= (C1 + D12 F) P (C1 + D12 F)' (de Souza & Trofino 2000 for the
    periodic stabilization LMI; the H2 cost as in Bittanti & Colaneri 2009).
    F_k = L_k P_k^{-1}: weak when P_k is nearly singular, i.e. when w barely
    reaches some state direction within a period. Infeasible LMIs (no
    stabilizing periodic feedback) raise SynthesisError("infeasible").

    ``start``: an optional stabilizing gain F0, (h, ncon, n), used only to
    condition the SDP. The problem is then solved in the periodic coordinates
    x_k = T_k x~_k with T_k T_k' = G_k, the Gramian of the F0 closed loop
    (Cholesky factor; A~_k = T_{k+1}^{-1} A_k T_k, B~_k = T_{k+1}^{-1} B_k,
    C~_k = C_k T_k), each input scaled to a unit D12 column (u = S^-1 u~), and
    the gain mapped back, F_k = S^-1 F~_k T_k^{-1}. The optimum
    does not depend on the coordinates, only Clarabel's accuracy does: when the
    Gramians span many decades (slow integrator modes driven by small noise, as
    on the helicopter's G_a), the unconditioned SDP stops "optimal" well above
    the optimum, while in these coordinates every P~_k is near I when F0 is near
    optimal. F0 may come from any method (the benchmark takes it from scipy's
    DARE of the lifted problem, independent of core.periodic.riccati).
    """
    P = _check_system(P, "h2syn_state_feedback_lmi")
    A, B1, B2, C1, _, D12, _ = _split(P, nmeas, ncon, "h2syn_state_feedback_lmi")
    if start is not None:
        return _state_feedback_preconditioned(A, B1, B2, C1, D12, np.asarray(start, dtype=float), solver_options)
    t0 = time.perf_counter()
    h, n, m = P.h, P.n, B2.shape[2]
    sw, sz, su = _scale(B1), _scale(C1, D12), _scale(B2)
    B1s, C1s, B2s, D12s = B1 / sw, C1 / sz, B2 / su, D12 / (sz * su)  # u_s = su u
    # The cost and the constraints scale by sw^2: P_s = P / sw^2.
    Pv = [cp.Variable((n, n), symmetric=True) for _ in range(h)]
    L = [cp.Variable((m, n)) for _ in range(h)]
    W = [cp.Variable((C1.shape[1], C1.shape[1]), symmetric=True) for _ in range(h)]
    cons = []
    for k in range(h):
        Pn = Pv[(k + 1) % h]
        T = A[k] @ Pv[k] + B2s[k] @ L[k]
        cons.append(_sym(cp.bmat([[Pn - B1s[k] @ B1s[k].T, T], [T.T, Pv[k]]])) >> 0)
        Z = C1s[k] @ Pv[k] + D12s[k] @ L[k]
        cons.append(_sym(cp.bmat([[W[k], Z], [Z.T, Pv[k]]])) >> 0)
    cons.append(sum(cp.trace(p) for p in Pv) <= CAP * h * n)
    cons.append(sum(cp.trace(w) for w in W) <= CAP * h * W[0].shape[0])
    prob = cp.Problem(cp.Minimize(sum(cp.trace(w) for w in W) / h), cons)
    info = _solve(prob, solver_options, t0)
    _require_optimal(info, "h2syn_state_feedback_lmi", inaccurate_ok=True)
    _check_cap([p.value for p in Pv], h * n, "h2syn_state_feedback_lmi", info)
    _check_cap([w.value for w in W], h * W[0].shape[0], "h2syn_state_feedback_lmi", info)
    bound = float(np.sqrt(max(float(prob.value), 0.0))) * sw * sz
    Ps = np.stack([_sym(p.value) for p in Pv])
    F = np.stack([np.linalg.solve(Ps[k], np.asarray(L[k].value).T).T for k in range(h)]) / su
    return _state_feedback_result(A, B1, B2, C1, D12, F, bound, Ps * sw**2, info)


def _state_feedback_loop(A, B1, B2, C1, D12, F) -> PeriodicSS:
    """The closed loop w -> z of u_k = F_k x_k: (A + B2 F, B1, C1 + D12 F, 0)."""
    return PeriodicSS(A + B2 @ F, B1, C1 + D12 @ F, np.zeros((A.shape[0], C1.shape[1], B1.shape[2])))


def _state_feedback_result(A, B1, B2, C1, D12, F, bound: float, P: np.ndarray, info: SolveInfo) -> StateFeedbackLMI:
    """The result for the recovered gain F; SynthesisError when its closed loop is not stable."""
    cl = _state_feedback_loop(A, B1, B2, C1, D12, F)
    if not cl.is_stable():
        raise SynthesisError(
            f"h2syn_state_feedback_lmi: the recovered closed loop is not stable (multiplier modulus "
            f"{cl.spectral_radius():.6g}); the LMI solution is too inaccurate (solver status '{info.status}')",
            "closed-loop stability",
        )
    return StateFeedbackLMI(F=F, closed_loop=cl, norm=h2norm(cl), bound=bound, P=P, info=info)


def _state_feedback_preconditioned(A, B1, B2, C1, D12, F0: np.ndarray, solver_options) -> StateFeedbackLMI:
    """h2syn_state_feedback_lmi in the coordinates of the F0 closed loop's Gramian (see ``start`` there)."""
    from core.periodic.systems import gramian

    h, n, m = A.shape[0], A.shape[1], B2.shape[2]
    if F0.shape != (h, m, n) or not np.all(np.isfinite(F0)):
        raise InputError(f"h2syn_state_feedback_lmi: start must be a finite (h, ncon, n) = {(h, m, n)} gain, "
                         f"got shape {F0.shape}")
    nz, nw = C1.shape[1], B1.shape[2]
    cl0 = _state_feedback_loop(A, B1, B2, C1, D12, F0)
    if not cl0.is_stable():
        raise InputError(f"h2syn_state_feedback_lmi: the start gain does not stabilize the plant "
                         f"(multiplier modulus {cl0.spectral_radius():.6g})")
    G = gramian(cl0)
    try:
        T = np.linalg.cholesky(G)
    except np.linalg.LinAlgError as exc:
        raise InputError("h2syn_state_feedback_lmi: the start gain's closed-loop Gramian is singular (w does not "
                         "reach every state); it cannot serve as coordinates") from exc
    Ti = np.linalg.inv(T)
    Tin = np.roll(Ti, -1, axis=0)  # T_{k+1}^{-1} at index k
    # each input scaled to a unit D12 column (u = S^-1 u~; the H2 problem is invariant under it), so
    # that heavily weighted input increments do not set the scale of the whole cost
    S = np.sqrt(np.max(np.sum(D12**2, axis=1), axis=0))
    S = np.where(S > 0, S, 1.0)
    At, B1t, B2t, C1t, D12t = Tin @ A @ T, Tin @ B1, Tin @ B2 / S, C1 @ T, D12 / S
    plant = PeriodicSS(At, np.concatenate([B1t, B2t], axis=2), C1t, np.concatenate([np.zeros((h, nz, nw)), D12t], axis=2))
    res = h2syn_state_feedback_lmi(plant, m, solver_options=solver_options)
    F = (res.F / S[:, None]) @ Ti
    return _state_feedback_result(A, B1, B2, C1, D12, F, res.bound, T @ res.P @ np.swapaxes(T, 1, 2), res.info)


# -- output feedback ----------------------------------------------------------------------------
def h2syn_lmi(
    P: PeriodicSS,
    nmeas: int,
    ncon: int,
    form: str = "auto",
    solver_options: dict[str, Any] | None = None,
) -> OutputFeedbackLMI:
    """Optimal full-order periodic H2 output feedback with feedthrough D_K, by LMIs.

    Plant as core.periodic.h2 (python-control partition, D11 = D22 = 0); controller
    xK+ = AK xK + BK y, u = CK xK + DK y, every matrix h-periodic. With the
    closed-loop Gramian bound Pcl_k = [[X_k, M_k], [M_k', .]] and
    Pcl_k^{-1} = [[Y_k, N_k], [N_k', .]] (so X_k Y_k + M_k N_k' = I), the
    congruences with T_k = [[I, Y_k], [0, N_k']] turn Pcl_{k+1} >= Acl Pcl_k Acl'
    + Bcl Bcl' and W_k >= Ccl Pcl_k Ccl' + Dcl Dcl' into LMIs in the new
    variables (de Oliveira, Geromel & Bernussou, IJC 2002, made periodic:
    the left factor uses tick k+1, the right one tick k):

        Ah_k = Y_{k+1}(A + B2 DK C2) X_k + Y_{k+1} B2 CK M_k' + N_{k+1} BK C2 X_k + N_{k+1} AK M_k'
        Bh_k = Y_{k+1} B2 DK + N_{k+1} BK,   Ch_k = DK C2 X_k + CK M_k',   Dh_k = DK

        [[X_{k+1}, I,       A X_k + B2 Ch,  A + B2 Dh C2,      B1 + B2 Dh D21 ],
         [I,       Y_{k+1}, Ah,             Y_{k+1} A + Bh C2, Y_{k+1} B1 + Bh D21],
         [(.)',    (.)',    X_k,            I,                 0              ],
         [(.)',    (.)',    I,              Y_k,               0              ],
         [(.)',    (.)',    0,              0,                 I              ]] >= 0

        [[W_k,  C1 X_k + D12 Ch,  C1 + D12 Dh C2,  D12 Dh D21],
         [(.)', X_k,              I,               0         ],
         [(.)', I,                Y_k,             0         ],
         [(.)', 0,                0,               I         ]] >= 0

    minimize (1/h) sum_k tr W_k. D_K is a variable (the current-estimator
    controller needs it; fixing D_K = 0 would give the strictly proper, larger,
    optimum). Dcl = D12 DK D21 is part of the cost. Unsampled measurement
    channels (zero rows of [C2_k D21_k]) get no columns in Bh_k, Dh_k, and
    controls that do not act at tick k (zero columns of [B2_k; D12_k]) no rows
    in Ch_k, Dh_k: the controller has zero gains there, and the SDP has no
    free variables that no constraint sees.

    Recovery: M_k = X_k, N_k = X_k^{-1} - Y_k (nonsingular because
    [[X, I], [I, Y]] > 0 makes X - Y^{-1} > 0), then DK, CK, BK, AK from the
    definitions above.

    ``form``: "primal" is the above (controllability Gramian);
    "dual" applies it to the dual plant P.transpose() (time-reversed,
    transposed; its controllability Gramian is P's observability Gramian) and
    transposes the controller back (F_l(P, K)~ = F_l(P~, K~), same norm);
    "auto" takes the dual when some tick has no measurement sampled at all
    while the controls act at every tick; "best" solves both and returns the
    one whose closed loop has the smaller norm (twice the time). Why: the primal Gramian's controller block is excited
    only through BK at the sampled ticks, so with rare samples it is nearly
    singular, the optimum sits at the edge of the cone and Clarabel stalls
    (observed: 1e-2 relative error with one measurement sampled once per
    period); in the dual the controller block is seen through CK at every
    tick. Still numerically weak when X_k - Y_k^{-1} is nearly singular (the
    recovery divides by N_k) and for large h n (LMIs of size 4n + nw per tick).
    """
    P = _check_system(P, "h2syn_lmi")
    A, B1, B2, C1, C2, D12, D21 = _split(P, nmeas, ncon, "h2syn_lmi")
    if form not in ("auto", "primal", "dual", "best"):
        raise InputError(f"h2syn_lmi: form = {form!r}; it must be 'auto', 'primal', 'dual' or 'best'")
    sampled = sampled_channels(C2, D21)
    active = np.any(B2 != 0, axis=1) | np.any(D12 != 0, axis=1)
    if form == "best":
        results = []
        for f in ("primal", "dual"):
            try:
                results.append(h2syn_lmi(P, nmeas, ncon, form=f, solver_options=solver_options))
            except SynthesisError:
                if f == "dual" and not results:
                    raise
        return min(results, key=lambda r: r.norm)
    if form == "auto":
        no_sample = not sampled.sum(axis=1).min()
        form = "dual" if no_sample and active.sum(axis=1).min() else "primal"
    t0 = time.perf_counter()
    try:
        if form == "primal":
            K, bound, Xv, Yv, info = _of_primal(P, nmeas, ncon, solver_options, t0)
        else:
            Kd, bound, Xv, Yv, info = _of_primal(P.transpose(), ncon, nmeas, solver_options, t0)
    except SynthesisError as exc:
        if exc.condition == "infeasible":
            raise
        _explain_failure(P, nmeas, ncon, solver_options, exc)
        raise
    if form != "primal":
        K = Kd.transpose()  # noqa: F821 (set in the dual branch above)
        idx = (P.h - np.arange(P.h)) % P.h  # dual tick j holds the costate of tick h - j
        Xv, Yv = Xv[idx], Yv[idx]
    cl = lft(P, K, nmeas, ncon)
    if not cl.is_stable():
        raise SynthesisError(
            f"h2syn_lmi: the recovered closed loop is not stable (multiplier modulus {cl.spectral_radius():.6g}); "
            f"the LMI solution is too inaccurate to invert the change of variables (solver status '{info.status}')",
            "closed-loop stability",
        )
    return OutputFeedbackLMI(
        controller=K, closed_loop=cl, norm=h2norm(cl), bound=bound, X=Xv, Y=Yv, sampled=sampled, form=form, info=info
    )


PILOT_OPTIONS: dict[str, Any] = {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-6, "max_iter": 200}


def _balancing(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T_k and T_k^{-1} with T X T' = T^{-T} Y T^{-1} = diag(sqrt(eig(X Y))), per tick."""
    h, n = X.shape[0], X.shape[1]
    T = np.empty((h, n, n))
    Ti = np.empty((h, n, n))
    for k in range(h):
        R = np.linalg.cholesky(_sym(X[k]))
        lam, U = np.linalg.eigh(_sym(R.T @ Y[k] @ R))
        sig = np.sqrt(np.sqrt(np.maximum(lam, 1e-300)))  # Sigma^(1/2), Sigma = sqrt(lam)
        T[k] = (sig[:, None] * U.T) @ np.linalg.inv(R)
        Ti[k] = R @ U / sig[None, :]
    return T, Ti


def _explain_failure(P: PeriodicSS, nmeas: int, ncon: int, solver_options, exc: SynthesisError) -> None:
    """After a numerical failure of the output-feedback SDP: is it infeasible?

    The full-order LMIs are feasible exactly when the state-feedback LMIs of P
    (stabilizability by u) and of its dual P~ (detectability from y, the
    filtering problem) are (the coupling [[X, I], [I, Y]] >= 0 can then be met
    by scaling X up). Without a stabilizing controller the output-feedback SDP
    is only weakly infeasible (the cost grows without bound as the residuals
    shrink) and Clarabel stops with a numerical error rather than a
    certificate; the two smaller SDPs are strictly infeasible and say so.
    Raises SynthesisError("infeasible") naming the failed half; returns if both
    are feasible.
    """
    for plant, m, c, what in ((P, nmeas, ncon, "(A, B2): no periodic state feedback stabilizes the plant"),
                              (P.transpose(), ncon, nmeas,
                               "(C2, A): no periodic filter is stable (the dual has no stabilizing feedback)")):
        try:
            h2syn_state_feedback_lmi(plant, c, nmeas=m, solver_options=solver_options)
        except SynthesisError as sub:
            if sub.condition == "infeasible":
                raise SynthesisError(f"h2syn_lmi: the LMIs are infeasible, {what}: {sub}", "infeasible") from exc


def _of_primal(P: PeriodicSS, nmeas: int, ncon: int, solver_options, t0: float, precondition: bool = True):
    """The primal SDP of :func:`h2syn_lmi`: returns (K, bound, X, Y, info).

    With ``precondition``, a pilot solve at loose tolerances (PILOT_OPTIONS)
    gives X_k, Y_k; the plant is then rewritten in the state coordinates
    x~_k = T_k x_k that balance them (T X T' = T^{-T} Y T^{-1} diagonal, as
    in balanced truncation), and solved again at the tight tolerances. The
    controller maps y to u, so it serves the original plant unchanged. This
    takes the condition numbers of the LMI variables to about their square
    roots; without it Clarabel stalls ("optimal_inaccurate") on plants whose
    Gramians have condition numbers of 1e4 and more.
    """
    if precondition:
        try:
            _, _, Xp, Yp, pilot = _of_primal(P, nmeas, ncon, PILOT_OPTIONS, t0, precondition=False)
        except SynthesisError as exc:
            if exc.condition != "solver":
                raise
            return _of_primal(P, nmeas, ncon, solver_options, t0, precondition=False)  # no pilot: solve as is
        T, Ti = _balancing(Xp, Yp)
        Tn = np.roll(T, -1, axis=0)  # T_{k+1}
        Pt = PeriodicSS(Tn @ P.A @ Ti, Tn @ P.B, P.C @ Ti, P.D)
        K, bound, Xv, Yv, info = _of_primal(Pt, nmeas, ncon, solver_options, t0, precondition=False)
        Xv = Ti @ Xv @ np.swapaxes(Ti, 1, 2)
        Yv = np.swapaxes(T, 1, 2) @ Yv @ T
        info = SolveInfo(
            status=info.status, compile_s=info.compile_s + pilot.compile_s, solve_s=info.solve_s + pilot.solve_s,
            total_s=time.perf_counter() - t0, iterations=info.iterations + pilot.iterations,
            variables=info.variables, constraints=info.constraints,
        )
        return K, bound, Xv, Yv, info

    A, B1, B2, C1, C2, D12, D21 = _split(P, nmeas, ncon, "h2syn_lmi")
    h, n = P.h, P.n
    nw, nz = B1.shape[2], C1.shape[1]
    sampled = sampled_channels(C2, D21)
    active = np.any(B2 != 0, axis=1) | np.any(D12 != 0, axis=1)
    # Scalar channel scalings: w = w_s / sw, z_s = z / sz, u = u_s / su, y_s = y / sy.
    sw = _scale(B1, D21)
    sz = _scale(C1, D12)
    su = _scale(B2, D12)
    sy = _scale(C2, D21)
    B1s, D21s = B1 / sw, D21 / (sw * sy)
    C1s, D12s = C1 / sz, D12 / (sz * su)
    B2s, C2s = B2 / su, C2 / sy
    I = np.eye(n)
    X = [cp.Variable((n, n), symmetric=True) for _ in range(h)]
    Y = [cp.Variable((n, n), symmetric=True) for _ in range(h)]
    W = [cp.Variable((nz, nz), symmetric=True) for _ in range(h)]
    Ah = [cp.Variable((n, n)) for _ in range(h)]
    Ch, Bh, Dh = [], [], []
    for k in range(h):
        s, a = int(sampled[k].sum()), int(active[k].sum())
        Ch.append(cp.Variable((a, n)) if a else None)
        Bh.append(cp.Variable((n, s)) if s else None)
        Dh.append(cp.Variable((a, s)) if s and a else None)
    cons = []
    Zw = np.zeros((n, nw))
    r13: Any  # the blocks: constant arrays, or cvxpy expressions where a tick's variables enter
    r14: Any
    r15: Any
    q2: Any
    q3: Any
    q4: Any
    for k in range(h):
        kn = (k + 1) % h
        s, a = sampled[k], active[k]
        Xk, Yk, Xn, Yn = X[k], Y[k], X[kn], Y[kn]
        B2a, D12a = B2s[k][:, a], D12s[k][:, a]
        C2k, D21k = C2s[k][s], D21s[k][s]
        r13, q2 = A[k] @ Xk, C1s[k] @ Xk
        r14, r15 = A[k], B1s[k]
        q3, q4 = C1s[k], np.zeros((nz, nw))
        r24, r25 = Yn @ A[k], Yn @ B1s[k]
        if Ch[k] is not None:
            r13 = r13 + B2a @ Ch[k]
            q2 = q2 + D12a @ Ch[k]
        if Dh[k] is not None:
            r14 = r14 + B2a @ Dh[k] @ C2k
            r15 = r15 + B2a @ Dh[k] @ D21k
            q3 = q3 + D12a @ Dh[k] @ C2k
            q4 = q4 + D12a @ Dh[k] @ D21k
        if Bh[k] is not None:
            r24 = r24 + Bh[k] @ C2k
            r25 = r25 + Bh[k] @ D21k
        r13, r14, r15, q2, q3, q4 = (cp.Constant(v) if isinstance(v, np.ndarray) else v for v in (r13, r14, r15, q2, q3, q4))
        M1 = cp.bmat(
            [
                [Xn, I, r13, r14, r15],
                [I, Yn, Ah[k], r24, r25],
                [r13.T, Ah[k].T, Xk, I, Zw],
                [r14.T, r24.T, I, Yk, Zw],
                [r15.T, r25.T, Zw.T, Zw.T, np.eye(nw)],
            ]
        )
        cons.append(_sym(M1) >> 0)
        M2 = cp.bmat(
            [
                [W[k], q2, q3, q4],
                [q2.T, Xk, I, Zw],
                [q3.T, I, Yk, Zw],
                [q4.T, Zw.T, Zw.T, np.eye(nw)],
            ]
        )
        cons.append(_sym(M2) >> 0)
    prob = cp.Problem(cp.Minimize(sum(cp.trace(w) for w in W) / h), cons)
    info = _solve(prob, solver_options, t0)
    _require_optimal(info, "h2syn_lmi", inaccurate_ok=True)
    bound = float(np.sqrt(max(float(prob.value), 0.0))) * sw * sz

    Xv = np.stack([_sym(x.value) for x in X])
    Yv = np.stack([_sym(y.value) for y in Y])
    Nv = np.stack([np.linalg.inv(Xv[k]) - Yv[k] for k in range(h)])
    AK = np.zeros((h, n, n))
    BK = np.zeros((h, n, nmeas))
    CK = np.zeros((h, ncon, n))
    DK = np.zeros((h, ncon, nmeas))
    for k in range(h):
        kn = (k + 1) % h
        s, a = sampled[k], active[k]
        Dhk, Bhk, Chv = Dh[k], Bh[k], Ch[k]
        if Dhk is not None:
            DK[k][np.ix_(a, s)] = Dhk.value
        if Bhk is not None:
            BK[k][:, s] = np.linalg.solve(Nv[kn], Bhk.value - Yv[kn] @ B2s[k] @ DK[k][:, s])
        Chk = np.zeros((ncon, n))
        if Chv is not None:
            Chk[a] = Chv.value
        CK[k] = np.linalg.solve(Xv[k], (Chk - DK[k] @ C2s[k] @ Xv[k]).T).T  # M_k = X_k
        rest = (
            Ah[k].value
            - Yv[kn] @ (A[k] + B2s[k] @ DK[k] @ C2s[k]) @ Xv[k]
            - Yv[kn] @ B2s[k] @ CK[k] @ Xv[k]
            - Nv[kn] @ BK[k] @ C2s[k] @ Xv[k]
        )
        AK[k] = np.linalg.solve(Xv[k], np.linalg.solve(Nv[kn], rest).T).T
    # Undo the channel scalings: K maps y = sy y_s to u = u_s / su.
    K = PeriodicSS(AK, BK / sy, CK / su, DK / (su * sy))
    return K, bound, Xv * sw**2, Yv / sw**2, info


# -- common Lyapunov certificate for a family -------------------------------------------------------
def certify_family(
    systems: Sequence[PeriodicSS],
    tol: float = 1e-3,
    rho_max: float = 1.0 - 1e-6,
    solver_options: dict[str, Any] | None = None,
) -> Certificate:
    """Search for periodic Lyapunov matrices P_k common to a family of frozen closed loops.

    For systems i = 1..N (the frozen-alpha closed loops on the scheduling grid
    and its midpoints; every system with the same state size and period),
    find P_k = P_{k+h} > 0 and the smallest rho with

        rho^2 P_k - A_k^(i)' P_{k+1} A_k^(i) >= 0,    P_k >= I,   all i, k,

    the periodic Lyapunov inequality (Bittanti & Colaneri 2009 ch. 3; de
    Souza & Trofino 2000), linear in P as it stands (n x n cones; the Schur
    form [[rho^2 P_k, A' P_{k+1}], [P_{k+1} A, P_{k+1}]] >= 0 is equivalent
    and twice the size). P_k >= I only normalizes the homogeneous problem. For fixed rho
    the LMIs are an SDP feasibility problem; rho is found by bisection on
    [lower_bound, rho_max] to ``tol`` (a generalized eigenvalue problem).

    What a certificate means: the P-norm x_k' P_k x_k decreases by at least
    rho^2 per tick for every system, hence also when the closed loop switches
    arbitrarily between the systems (or convex combinations of their A_k)
    from tick to tick; over one period it decreases by rate^2 = rho^(2h).
    It covers the alpha values between the grid points only to the extent
    that those closed loops lie in the convex hull of the sampled ones
    (midpoints are in the list to check that). The rho reported is verified
    a posteriori from the P_k returned, by eigenvalues, not taken from the
    solver. No certificate is information, not a failure: the family may be
    stable point by point with no common quadratic Lyapunov function.
    Weak for large families of large systems (N h LMIs of size n, each solve
    cubic in n^2), and near rho = 1 the P_k grow without bound: for those,
    core.periodic.common_lyapunov.common_certificate solves the same inequalities
    (blocks = h) or the lifted ones (blocks = 1) with a barrier method that
    exploits their structure.
    """
    systems = list(systems)
    _, radii = family_arrays(systems, "certify_family")
    if not 0 < tol < 1 or not 0 < rho_max <= 1:
        raise InputError(f"certify_family: need 0 < tol < 1 and 0 < rho_max <= 1, got tol = {tol}, rho_max = {rho_max}")
    h, n = systems[0].h, systems[0].n
    lower = float(radii.max() ** (1.0 / h))
    solves: list[SolveInfo] = []
    worst = int(np.argmax(radii))
    msg = unstable_member(radii, h, rho_max)
    if msg:
        return Certificate(found=False, rho=None, rate=None, margin=None, lower_bound=lower, P=None, message=msg,
                           solves=solves, blocks=h)

    rho2 = cp.Parameter(nonneg=True)
    Pv = [cp.Variable((n, n), symmetric=True) for _ in range(h)]
    cons = [p >> np.eye(n) for p in Pv]
    for s in systems:
        for k in range(h):
            Pn = Pv[(k + 1) % h]
            cons.append(_sym(rho2 * Pv[k] - s.A[k].T @ Pn @ s.A[k]) >> 0)
    prob = cp.Problem(cp.Minimize(0), cons)

    def attempt(rho: float) -> np.ndarray | None:
        rho2.value = rho**2
        t0 = time.perf_counter()
        info = _solve(prob, solver_options, t0)
        solves.append(info)
        if info.status not in ("optimal", "optimal_inaccurate"):
            return None
        return np.stack([_sym(p.value) for p in Pv])

    def verified(Pk: np.ndarray) -> float:
        worst_ = 0.0
        for k in range(h):
            if np.linalg.eigvalsh(Pk[k])[0] <= 0:
                return np.inf
            Lc = np.linalg.cholesky(Pk[k])
            for s in systems:
                G = np.linalg.solve(Lc, s.A[k].T @ Pk[(k + 1) % h] @ s.A[k])
                G = np.linalg.solve(Lc, G.T).T
                worst_ = max(worst_, float(np.linalg.eigvalsh(_sym(G))[-1]))
        return float(np.sqrt(max(worst_, 0.0)))

    best_P, best_rho = None, np.inf
    Pk = attempt(rho_max)
    if Pk is not None:
        r = verified(Pk)
        if r < 1.0:
            best_P, best_rho = Pk, r
    if best_P is None:
        return Certificate(
            found=False, rho=None, rate=None, margin=None, lower_bound=lower, P=None,
            message=(
                f"no common periodic Lyapunov certificate found for the {len(systems)} systems "
                f"(every one is stable: largest multiplier modulus {radii[worst]:.6g}, system {worst}); "
                f"the SDP at rho = {rho_max:g} returned '{solves[-1].status}'"
            ),
            solves=solves, blocks=h,
        )
    lo, hi = lower, min(best_rho, rho_max)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        Pk = attempt(mid)
        r = verified(Pk) if Pk is not None else np.inf
        if r < best_rho:
            best_P, best_rho = Pk, r
        if Pk is not None and r <= mid * (1 + 1e-6):
            hi = min(mid, r)
        else:
            lo = mid
    rate = best_rho**h
    return Certificate(
        found=True, rho=best_rho, rate=rate, margin=1.0 - rate, lower_bound=lower, P=best_P,
        message=(
            f"common periodic Lyapunov certificate for {len(systems)} systems: per-tick contraction "
            f"rho = {best_rho:.6g}, per period {rate:.6g} (decay margin {1.0 - rate:.6g}); "
            f"no certificate can beat rho = {lower:.6g}, the worst system's multiplier {radii[worst]:.6g} ^ (1/{h})"
        ),
        solves=solves, blocks=h,
    )
