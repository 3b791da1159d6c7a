"""Stabilizing solutions of the periodic Riccati equations (paper Sec. V.D, Eq. 32-33).

Control (backward in time), for the cost sum_k ||C_k x_k + D_k u_k||^2 with
x_{k+1} = A_k x_k + B_k u_k:

    X_k = A_k' X_{k+1} A_k + C_k'C_k
          - (A_k' X_{k+1} B_k + C_k'D_k)(D_k'D_k + B_k' X_{k+1} B_k)^{-1}(.)'

Filter (forward in time), for x_{k+1} = A_k x_k + B_k w_k, y_k = C_k x_k + D_k w_k:

    Y_{k+1} = A_k Y_k A_k' + B_k B_k'
              - (A_k Y_k C_k' + B_k D_k')(D_k D_k' + C_k Y_k C_k')^{-1}(.)'

When a stabilizing solution exists (the solution with every closed-loop
multiplier of A_k + B_k F_k inside the unit circle). Exactly when, at once:
  (i)   D_k'D_k is nonsingular at every tick ("input weight full rank");
  (ii)  (A, B) is stabilizable (PBH on the lift, Lemma III.1);
  (iii) no mode of the lifted pair on the unit circle is unobservable from
        the cost once the cross term is removed, i.e. no eigenvalue z, |z| = 1,
        of A~ = A_bar - B_bar D_bar^+ C_bar with [A~ - zI; C~] rank deficient,
        C~ = (I - D_bar D_bar^+) C_bar (an invariant zero of the lifted system
        on the circle). Unobservable modes off the circle are allowed, stable
        or not: the solution then stabilizes what the cost does not see.
The filter equation is the dual: D_k D_k' nonsingular, (C, A) detectable, no
unit-circle mode that the noise does not excite. When one fails, the
SynthesisError names it with its evidence (tick and rank; the uncontrollable
multiplier; the unit-circle mode and the states it lies in); a failure with
all three holding says so instead ("riccati solver"): no condition that
holds is ever blamed.

Method (Bittanti & Colaneri, "Periodic Systems", 2009,
ch. 13). Which path runs when:

1. Always first, the fast path: each tick's Riccati map is written
   X -> H_k + At_k' X (I + G_k X)^{-1} At_k (the cross term removed by a QR of
   D_k; G_k = Bt_k Bt_k' of rank m_k) and the h maps are composed into the
   one-period map X_h -> X_0, one tick at a time through the Woodbury
   identity (an m_k x m_k Cholesky per tick), the condensed form of the DARE
   of the lifted problem (Eq. 13 applied to the cost) without the lifted
   matrices. A run of bit-equal consecutive ticks (the paper's G_a repeats
   ticks 1 to h-1) is condensed once and composed as one power of its map
   by repeated squaring (:func:`_distinct`, :func:`_power`). Its stabilizing fixed point X_0 is
   found by structure-preserving doubling (Chu, Fan, Lin & Wang 2004), and
   one backward pass in Joseph form (A + B F)' X (A + B F) + (C + D F)'(C + D F),
   symmetrized, gives every other tick (the pass contracts errors along the
   closed loop: the divergence of the plain recursion iterated from a guess cannot occur).
   Doubling starts from H = C~'C~, so it needs (C~, A~) detectable, more than
   (iii): it fails when D is square (C~ = 0), when an unstable mode is unseen
   by the cost, or when the closed loop is within 1e-10 of the circle.
2. When any step of the fast path fails (a Cholesky factor of the period
   map or of the backward pass that is not positive definite, a singular LU
   in the doubling or in the gains, a non-finite value, doubling that does
   not converge) or it returns a non-stabilizing X (:func:`_fast_path`), or
   when its X, after the Newton refinement of item 3, still has a residual
   above WARN_ABOVE (the doubling lost accuracy: seen on a random plant whose
   D21 has relative singular value 1.6e-11 at one sampled tick, residual
   0.13, tests/test_h2syn_random.py; the better of the two results,
   stabilizing first, then by residual, is kept): the lifted-DARE start.
   scipy's solve_discrete_are of the lifted problem at phase 0 (a deflating subspace of the extended pencil, size 2n + sum m_k),
   which needs only (i)-(iii), then the same backward pass. Chosen by
   measurement over the condensed n x n DARE (A = Ac, B B' = Gc, Q = Hc):
   the condensed Gram matrix Gc squares B_bar's small singular values, and
   on the paper-sized plant with a square D12 scipy refused it outright,
   elsewhere it started 0.95 off and needed 7 Newton steps where the lifted
   start needed none (benchmarks/results/h2syn_fallback_choice.txt). Its
   cost is one lifted DARE: at the paper's size (pencil of order 2n + h m =
   136) the whole h2syn takes 2 to 4 times as long as on the fast path
   (benchmarks/bench_h2syn.py, the two timed interleaved on a loaded
   machine; README.md).
3. Accuracy, on every path: the relative residual of every tick,
   ||X_k - Ric_k(X_{k+1})||_F / (||X_k|| + ||A'X_{k+1}A|| + ||C'C|| + ||G H^-1 G'||)
   (Frobenius norms, G = A'X_{k+1}B + C'D, H = D'D + B'X_{k+1}B), is
   evaluated in the plain form, a formula other than the Joseph form the
   solution was built with. Above REFINE_ABOVE = 1e-10, Newton (Hewer)
   steps in correction form follow (:func:`_newton`) until the residual
   stops falling. Still above WARN_ABOVE = 1e-8, the result carries
   ``warning`` and an :class:`core.errors.AccuracyWarning` is issued that
   names the residual and the tick.
4. A closed-loop multiplier within NEAR_CIRCLE = 1e-6 of the circle
   triggers test (iii) on the lifted data: a double pencil eigenvalue on
   the circle splits by about sqrt(eps) in round-off, and either start may
   then return a "stabilizing" X for a problem that has none (seen on the
   helicopter's G_a with only the position weighted). If (iii) fails, the
   result is refused.

Batches. :func:`solve_control_riccatis` and :func:`solve_filter_riccatis` solve several
problems of equal sizes per tick together (a design family's grid points): every step of
the fast path runs on arrays stacked over the problems (N, h, ., .), so that one numpy call
serves all of them; at the paper's sizes the calls, not the arithmetic, were most of the
cost. Each problem's doubling stops at its own convergence; a factorization that fails in
a batch sends each problem through the fast path alone, so each problem's fast path succeeds
or fails on its own, and its results equal the problem's alone to round-off. Items 2-4 run per
problem. A batch holds at most BATCH_TICKS problem-ticks. One problem alone is a batch of one.

Numerically weak where the lift is: for long periods with strongly
unstable A_k the composed map and the lifted DARE, like Phi(h, 0), are
badly conditioned (a periodic Schur method would not be); the residuals
and Newton refinement catch and repair what is lost, as far as a
stabilizing start is found. :func:`lifted_control_dare` keeps the naive
route (scipy's DARE of the lifted problem at one phase) for cross-checks.

The measurement dimension may change from tick to tick (multi-rate sampling):
B, C and D are given as lists whose k-th entries may have different numbers
of columns (control) or rows (filter).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from core.errors import AccuracyWarning, InputError, SynthesisError
from core.periodic.systems import _lift_blocks, _pbh_failures, _stein_doubling

__all__ = ["ControlRiccati", "FilterRiccati", "solve_control_riccati", "solve_filter_riccati", "lifted_control_dare",
           "REFINE_ABOVE", "WARN_ABOVE", "BATCH_TICKS", "batch_size"]


#: Newton refinement runs when the largest relative residual exceeds this.
REFINE_ABOVE = 1e-10
#: A solution whose largest relative residual still exceeds this after refinement carries a warning.
WARN_ABOVE = 1e-8
#: A closed-loop multiplier this close to the unit circle triggers the unit-circle-mode test.
NEAR_CIRCLE = 1e-6
#: At most this many Newton steps; they stop earlier once a step no longer lowers the residual.
MAX_NEWTON = 30
#: A batch of the fast path holds at most this many problem-ticks (N problems x h ticks): each stacked
#: (N, h, n, n) array is then at most 2.8 MB at n = 28, and a batch's memory stays that of a few
#: problems alone (the paper's family, 11 grid points x 20 ticks, is one batch).
BATCH_TICKS = 440


def batch_size(h: int) -> int:
    """How many problems of period ``h`` one batch of the fast path holds (BATCH_TICKS)."""
    return max(1, BATCH_TICKS // max(1, int(h)))


@dataclass(frozen=True)
class ControlRiccati:
    """Stabilizing periodic solution of the control Riccati equation.

    X: (h, n, n), X[k] = X_k. F[k]: (m_k, n), the optimal gain u_k = F_k x_k.
    H[k] = D_k'D_k + B_k' X_{k+1} B_k.
    residuals: (h,), the relative residual of the equation at each tick k,
    ||X_k - Ric_k(X_{k+1})||_F / (||X_k||_F + ||A_k'X_{k+1}A_k||_F + ||C_k'C_k||_F
    + ||G_k H_k^{-1} G_k'||_F), G_k = A_k'X_{k+1}B_k + C_k'D_k, evaluated in the
    plain (not the Joseph) form, so it is an independent check of the returned X.
    ``residual`` is their maximum. closed_loop_radius: largest multiplier
    modulus of A_k + B_k F_k. method: "doubling" or "lifted DARE" (the start),
    newton_steps: Newton refinement steps taken after it. warning: the text of
    the AccuracyWarning issued when ``residual`` > WARN_ABOVE, else None.
    """

    X: np.ndarray
    F: list[np.ndarray]
    H: list[np.ndarray]
    residuals: np.ndarray
    closed_loop_radius: float
    method: str = "doubling"
    newton_steps: int = 0
    warning: str | None = None

    @property
    def residual(self) -> float:
        return float(np.max(self.residuals))


@dataclass(frozen=True)
class FilterRiccati:
    """Stabilizing periodic solution of the filter Riccati equation.

    Y: (h, n, n), Y[k] = Y_k, the one-step prediction error covariance at
    tick k. L[k]: (n, p_k), the predictor gain (A_k Y_k C_k' + B_k D_k') W_k^{-1}.
    W[k] = D_k D_k' + C_k Y_k C_k'. closed_loop_radius: largest multiplier
    modulus of A_k - L_k C_k. residuals[k]: the relative residual (as in
    :class:`ControlRiccati`) of the step Y_k -> Y_{k+1}; residual, method,
    newton_steps, warning as there.
    """

    Y: np.ndarray
    L: list[np.ndarray]
    W: list[np.ndarray]
    residuals: np.ndarray
    closed_loop_radius: float
    method: str = "doubling"
    newton_steps: int = 0
    warning: str | None = None

    @property
    def residual(self) -> float:
        return float(np.max(self.residuals))


_CONTROL_TERMS = {
    "what": "control Riccati equation",
    "pair": "(A, B)",
    "stab": "stabilizable",
    "verb": "cannot be moved by the input",
    "rank": "D'D (the weight on the control input) is singular at tick {k}: rank {r} < {m} inputs",
    "rank_cond": "input weight full rank",
    "circle": "the cost does not see the mode z = {z} (|z| = {a:.9f}) of (A, B, C, D)",
    "circle_hint": "weight it in the cost (an invariant zero of (A, B, C, D) on the unit circle)",
    "state": "state",
}
_FILTER_TERMS = {
    "what": "filter Riccati equation",
    "pair": "(C, A)",
    "stab": "detectable",
    "verb": "is not seen by the measurements",
    "rank": "D D' (the noise on the sampled measurements) is singular at tick {k}: rank {r} < {m} measured channels",
    "rank_cond": "measurement noise full rank",
    "circle": "the noise does not excite the mode z = {z} (|z| = {a:.9f}) of (A, B, C, D)",
    "circle_hint": "add noise that reaches it (an invariant zero of (A, B, C, D) on the unit circle)",
    "state": "state",
}


def lifted_control_dare(A: Sequence[np.ndarray], B, C, D, phase: int = 0) -> np.ndarray:
    """X_phase from the DARE of the lifted LQ problem at ``phase`` (one DARE, Eq. 13).

    The lifted cost over one period is ||C_bar x + D_bar u_bar||^2, so X_phase
    solves A_bar'XA_bar - X - (A_bar'XB_bar + S)(R + B_bar'XB_bar)^{-1}(.)' + Q = 0
    with Q = C_bar'C_bar, S = C_bar'D_bar, R = D_bar'D_bar. This is the naive
    route when called at every phase; the tests and the benchmark use it as the
    independent reference (:func:`solve_control_riccati` does not call it). Raises numpy/scipy LinAlgError
    or ValueError when scipy finds no
    stabilizing solution.
    """
    h = len(A)
    idx = [(phase + i) % h for i in range(h)]
    Abar, Bbar, Cbar, Dbar = _lift_blocks([A[i] for i in idx], [B[i] for i in idx], [C[i] for i in idx], [D[i] for i in idx])
    X = sla.solve_discrete_are(Abar, Bbar, Cbar.T @ Cbar, Dbar.T @ Dbar, s=Cbar.T @ Dbar)
    return 0.5 * (X + X.T)


def _T(M: np.ndarray) -> np.ndarray:
    """The transpose of every matrix of a stack (the last two axes; the method, not np.swapaxes, whose
    wrapper costs three times as much, and this runs about 500 times per synthesis)."""
    return M.swapaxes(-1, -2)


def _radii(Acl: np.ndarray) -> np.ndarray:
    """The largest multiplier modulus of each periodic closed loop of a batch Acl (N, h, n, n), or of one
    (h, n, n): the eigenvalues of its monodromy Acl_{h-1} ... Acl_0 (batched over N)."""
    Phi = Acl[..., 0, :, :]
    for k in range(1, Acl.shape[-3]):
        Phi = Acl[..., k, :, :] @ Phi
    if not Phi.shape[-1]:
        return np.zeros(Acl.shape[:-3])
    return np.max(np.abs(np.linalg.eigvals(Phi)), axis=-1)


def _radius(Acl: np.ndarray) -> float:
    """The largest multiplier modulus of one periodic closed loop Acl (h, n, n) (:func:`_radii`)."""
    return float(_radii(Acl))


def _check_inputs(A, B, C, D) -> int:
    A = np.asarray(A, dtype=float)
    if A.ndim != 3 or A.shape[1] != A.shape[2] or A.shape[0] < 1:
        raise InputError(f"Riccati: A must be (h, n, n) with h >= 1, got shape {A.shape}")
    h, n = A.shape[0], A.shape[1]
    for name, M in (("B", B), ("C", C), ("D", D)):
        if len(M) != h:
            raise InputError(f"Riccati: {name} has period {len(M)} but A has period {h} "
                             f"(give {name} as (h, rows, cols) or a list of h matrices)")
    for name, M in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not (isinstance(M, np.ndarray) and M.ndim == 3) and any(
                (m.ndim if isinstance(m, np.ndarray) else np.ndim(m)) != 2 for m in M):
            k = next(k for k, m in enumerate(M) if np.ndim(m) != 2)
            raise InputError(f"Riccati: {name} at tick {k} must be a matrix, got shape {np.shape(M[k])}")
        # one vectorized screen over all ticks (this check runs on every solve)
        flat = M.ravel() if isinstance(M, np.ndarray) else np.concatenate([np.ravel(m) for m in M])
        if not np.isfinite(flat).all():
            k = next(k for k, m in enumerate(M) if not np.all(np.isfinite(m)))
            raise InputError(f"Riccati: {name} at tick {k} holds a non-finite value")
    for k in range(h):
        if B[k].shape[0] != n or C[k].shape[1] != n or D[k].shape != (C[k].shape[0], B[k].shape[1]):
            raise InputError(
                f"Riccati: inconsistent shapes at tick {k}: A {A[k].shape}, B {B[k].shape}, C {C[k].shape}, D {D[k].shape}"
            )
    return h


def _groups(B, C) -> dict[tuple, list[int]]:
    """The ticks grouped by the sizes of (B_k, C_k), so that per-tick work runs batched."""
    out: dict[tuple, list[int]] = {}
    for k in range(len(B)):
        out.setdefault((B[k].shape[1], C[k].shape[0]), []).append(k)
    return out


def _distinct(padded: _Padded) -> np.ndarray:
    """rep[k]: the first tick of the run of consecutive ticks, bit for bit equal, that tick k is in.

    A multi-rate plant repeats its ticks: the paper's G_a has two distinct ones (the
    slow channels are sampled at tick 0 only, ticks 1 to h-1 are alike), so what
    depends on a tick's data alone (the input-rank check, the condensed map) is
    computed once per run. Found on the padded data (:func:`_padded`), whose sizes
    m, p tell ticks of different sizes apart; for a batch, the runs
    that hold in every problem of it.
    """
    P = padded
    h = P.A.shape[1]
    same = (P.m[1:] == P.m[:-1]) & (P.p[1:] == P.p[:-1])
    for M in (P.A, P.B, P.C, P.D):
        same &= (M[:, 1:] == M[:, :-1]).all(axis=(0, 2, 3))
    rep = np.arange(h)
    for k in np.flatnonzero(same) + 1:  # in increasing order: a run's first tick is set before the rest
        rep[k] = rep[k - 1]
    return rep


def _run_groups(padded: _Padded, rep: np.ndarray) -> dict[tuple, list[int]]:
    """The first tick of each run of equal ticks (``rep``, :func:`_distinct`), grouped by the tick's sizes (m, p)."""
    out: dict[tuple, list[int]] = {}
    for k in np.flatnonzero(rep == np.arange(len(rep))):
        out.setdefault((int(padded.m[k]), int(padded.p[k])), []).append(int(k))
    return out


def _input_rank_failures(padded: _Padded, rep: np.ndarray) -> list[tuple[int, int, int] | None]:
    """Per problem of the batch, (k, rank, m) for the first tick whose D_k lacks full column rank (at 1e-12 of
    its largest singular value), or None. Checked at the first tick of each run of equal ticks (``rep``)."""
    N = padded.A.shape[0]
    bad: list[list] = [[] for _ in range(N)]
    for (mk, pk), ks in _run_groups(padded, rep).items():
        if mk == 0:
            continue
        sv = np.linalg.svd(padded.D[:, ks, :pk, :mk], compute_uv=False)  # (N, len(ks), min(p, m))
        r = (np.sum(sv > 1e-12 * np.maximum(sv[..., :1], 1e-300), axis=-1) if sv.shape[-1]
             else np.zeros((N, len(ks)), int))
        for i, j in zip(*np.nonzero(r < mk)):
            bad[i].append((ks[j], int(r[i, j]), mk))
    return [min(b) if b else None for b in bad]


def _condense(padded: _Padded, rep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every tick's Riccati map written as X -> H + At' X (I + Bt Bt' X)^{-1} At, returned stacked as (At, Bt, H, m).

    With D = Q1 R1 (thin QR, R1 nonsingular): At = A - B R1^{-1} Q1' C,
    Bt = B R1^{-1} (so G = Bt Bt' = B (D'D)^{-1} B', kept factored: its rank
    is the tick's input count m[k]), H = C'(I - D (D'D)^{-1} D') C, the last formed
    as a Gram matrix of the projected C so that it stays positive
    semidefinite. Computed at the first tick of each run of equal ticks
    (``rep``, :func:`_distinct`), batched over the problems of the batch and over those ticks
    of equal sizes (:func:`_run_groups`), on the padded data (:func:`_padded`); At, Bt, H are
    (N, h, ., .), Bt padded like B.
    """
    P = padded
    N, h, n, mmax = P.B.shape
    At, Bt, Ht = np.empty((N, h, n, n)), np.zeros((N, h, n, mmax)), np.empty((N, h, n, n))
    for (mk, pk), ks in _run_groups(P, rep).items():
        Ak, Bk, Ck = P.A[:, ks], P.B[:, ks, :, :mk], P.C[:, ks, :pk]
        if mk == 0:
            At[:, ks], Ht[:, ks] = Ak, _T(Ck) @ Ck
        else:
            Q1, R1 = np.linalg.qr(P.D[:, ks, :pk, :mk])
            BR = _T(np.linalg.solve(_T(R1), _T(Bk)))  # B R1^{-1}
            QC = _T(Q1) @ Ck
            Cp = Ck - Q1 @ QC
            At[:, ks], Bt[:, ks, :, :mk], Ht[:, ks] = Ak - BR @ QC, BR, _T(Cp) @ Cp
    return At[:, rep], Bt[:, rep], Ht[:, rep], P.m


def _sym(M: np.ndarray) -> np.ndarray:
    return 0.5 * (M + _T(M))


def _lu_solve(W: np.ndarray, R: np.ndarray) -> np.ndarray:
    """W^{-1} R for each matrix of the stacks W (N, n, n), R (N, n, r), or for one W, R, by LAPACK's
    dgesv called directly.

    A loop over the batch: numpy.linalg.solve on the stack costs more here (its checks and
    copies: 322 us against 225 us for 11 problems at n = 28 with 56 right-hand sides).
    Raises LinAlgError when some W is singular.
    """
    if W.ndim == 3:
        out = np.empty(R.shape)
        for i in range(len(W)):
            out[i] = _lu_solve(W[i], R[i])
        return out
    _lu, _piv, out, info = lapack.dgesv(W, R)
    if info != 0:
        raise np.linalg.LinAlgError(f"I + G H is singular (LAPACK dgesv info {info})")
    return out


def _compose(outer, inner):
    """Parameters (A, G, H) of outer(inner(X)) for two maps X -> H + A' X (I + G X)^{-1} A, batched (N, n, n)
    or of one problem (n, n).

    With W = I + G1 H2: A = A2 W^{-1} A1, G = G2 + A2 W^{-1} G1 A2',
    H = H1 + A1' H2 W^{-1} A1 (one LU of W for both right-hand sides,
    :func:`_lu_solve`). The doubling step of the
    structure-preserving doubling algorithm is the composition of a map with
    itself (Chu, Fan, Lin, Wang, Int. J. Control 77(8), 2004). Raises
    LinAlgError when some W is singular.
    """
    A1, G1, H1 = outer
    A2, G2, H2 = inner
    n = A1.shape[-1]
    W = G1 @ H2
    W[..., np.arange(n), np.arange(n)] += 1.0
    WAG = _lu_solve(W, np.concatenate([A1, G1], axis=-1))  # [W^{-1} A1, W^{-1} G1]
    WA = WAG[..., :n]
    return A2 @ WA, _sym(G2 + A2 @ WAG[..., n:] @ _T(A2)), H1 + _sym(_T(A1) @ H2 @ WA)


def _inverse_cholesky(S: np.ndarray) -> np.ndarray:
    """L^{-1} for the Cholesky factor of each symmetric positive definite S = L L' of a stack (N, m, m).

    Then S^{-1} R = L^{-T} (L^{-1} R) is two matrix products, and
    M S^{-1} M' = (M L^{-T})(M L^{-T})' is a Gram matrix. Why not
    np.linalg.solve: at these sizes (S of order 4 to 28, up to 56
    right-hand sides) OpenBLAS's triangular solves with many right-hand
    sides cost several times the factorization; dpotrf + dtrtri and two
    products took 2-10 us against 7-29 us (measured on the design's sizes).
    The accuracy is that of a Cholesky solve with an explicit triangular
    inverse: relative error about cond(S) eps, as for LU. Raises
    LinAlgError when some S is not numerically positive definite. S may also be one matrix.
    """
    if S.ndim == 3:
        out = np.empty(S.shape)
        for i in range(len(S)):
            out[i] = _inverse_cholesky(S[i])
        return out
    L, info = lapack.dpotrf(S, lower=1, clean=1)
    if info == 0:
        L, info = lapack.dtrtri(L, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"matrix not positive definite (LAPACK info {info})")
    return L


def _compose_tick(tick, inner):
    """:func:`_compose` for an outer map of one tick, given factored as (A1, B1, H1) with G1 = B1 B1'.

    Woodbury: W^{-1} = (I + B1 B1' H2)^{-1} = I - B1 S^{-1} B1' H2 and
    W^{-1} G1 = B1 S^{-1} B1' with S = I + B1' H2 B1 (symmetric positive
    definite, at least I, of the tick's input size m <= n). With
    S = L L' and Bl = B1 L^{-T}: W^{-1} A1 = A1 - Bl (H2 Bl)' A1 and
    G = G2 + (A2 Bl)(A2 Bl)', a sum of Gram matrices. One small Cholesky
    instead of an LU of the nonsymmetric n x n matrix W. Batched (N, ., .), or one problem's matrices.
    """
    A1, B1, H1 = tick
    A2, G2, H2 = inner
    m = B1.shape[-1]
    if m == 0:
        return A2 @ A1, G2, H1 + _sym(_T(A1) @ H2 @ A1)
    HB = H2 @ B1
    Lit = _T(_inverse_cholesky(np.eye(m) + _T(B1) @ HB))
    Bl = B1 @ Lit
    WA = A1 - Bl @ (_T(HB @ Lit) @ A1)
    V = A2 @ Bl
    return A2 @ WA, G2 + V @ _T(V), H1 + _sym(_T(A1) @ H2 @ WA)


def _full(tick):
    """A tick's map (A, B, H), G = B B' factored, as a map (A, G, H) with G formed."""
    A, B, H = tick
    return A, _sym(B @ _T(B)), H


#: a run of at least this many equal ticks is composed by repeated squaring (below)
_POWER_RUN = 4


def _power(tick, length: int):
    """The map of ``length`` equal ticks, tick o tick o ... o tick, by repeated squaring (:func:`_compose`).

    About 2 log2(length) compositions instead of ``length`` - 1: a run of 19
    takes 6. The powers of one map commute, so the order of the products is free.
    """
    base = _full(tick)
    out = None
    while True:
        if length & 1:
            out = base if out is None else _compose(base, out)
        length >>= 1
        if not length:
            return out
        base = _compose(base, base)


def _period_map(condensed, rep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The one-period map X_h -> X_0 = map_0(map_1(... map_{h-1}(X_h))), as (A, G, H), each (N, n, n)
    (or (n, n) for one problem's condensed maps (h, ., .)).

    Composed from the last tick to the first, one tick at a time
    (:func:`_compose_tick`), except that a run of at least _POWER_RUN equal
    ticks (``rep``, :func:`_distinct`: ticks 1 to h-1 of the paper's G_a) is
    composed as one power of its map (:func:`_power`). Raises LinAlgError when
    a factorization fails.
    """
    At, Bt, Ht, m = condensed
    if At.ndim == 4 and len(At) == 1:  # a batch of one: as that problem alone (see _alone)
        return tuple(M[None] for M in _period_map((At[0], Bt[0], Ht[0], m), rep))
    h = At.shape[-3]
    tick = lambda k: (At[..., k, :, :], Bt[..., k, :, :m[k]], Ht[..., k, :, :])  # noqa: E731
    period = None
    k = h - 1
    while k >= 0:
        start = int(rep[k])  # the run of equal ticks start..k
        if k - start + 1 >= _POWER_RUN:
            run = _power(tick(k), k - start + 1)
            period = run if period is None else _compose(run, period)
            k = start - 1
            continue
        if period is None:
            period = _full(tick(k))
        else:
            period = _compose_tick(tick(k), period)
        k -= 1
    return period


def _sda(A: np.ndarray, G: np.ndarray, H: np.ndarray, maxit: int = 40) -> np.ndarray:
    """Stabilizing solution of X = H + A' X (I + G X)^{-1} A by doubling, for each map of a batch (N, n, n).

    NaN for a problem whose doubling does not converge. Converges quadratically when the
    closed loop is stable: about log2(log(eps) / log(rho)) steps for closed-loop spectral
    radius rho, so 17 steps even at rho = 0.9999. It does not converge for unit-circle
    eigenvalues or a loss of stabilizability. maxit = 40 covers
    rho up to 1 - 1e-10; past that many doublings round-off alone can drive
    A_k to zero for a unitary A, so more iterations would prove nothing. Each problem stops
    at its own convergence: one in a batch gets the steps it would get alone.
    """
    with np.errstate(all="ignore"):  # a diverging iteration is detected below, not warned about
        if A.ndim == 3 and len(A) == 1:  # a batch of one: as that problem alone (see _alone)
            return _sda_loop(A[0], G[0], H[0], maxit)[None]
        return _sda_loop(A, G, H, maxit)


def _sda_loop(A: np.ndarray, G: np.ndarray, H: np.ndarray, maxit: int) -> np.ndarray:
    """:func:`_sda` on a batch (N, n, n), or on one problem's matrices (n, n) (see :func:`_alone`)."""
    batch = A.ndim == 3
    out = np.full(H.shape, np.nan)
    live = np.arange(len(H)) if batch else None  # the problems still iterating
    fro = lambda M: np.sqrt(np.einsum("...ij,...ij->...", M, M))  # noqa: E731
    for step in range(maxit):
        try:
            An, G, Hn = _compose((A, G, H), (A, G, H))
        except np.linalg.LinAlgError:  # I + G H singular: the iteration broke down (for which: each alone)
            if batch and len(live) > 1:
                for j, i in enumerate(live):
                    out[i] = _sda_loop(A[j], G[j], H[j], maxit - step)
            return out
        A = An
        finite = np.isfinite(Hn).all(axis=(-2, -1))
        # A_k -> 0 like rho^(2^k) exactly when the fixed point is stabilizing; a
        # settled H alone is not enough (H = 0 is a fixed point for a zero cost).
        with np.errstate(invalid="ignore"):
            settled = fro(Hn - H) <= 1e-15 * np.maximum(fro(Hn), 1e-300)
            done = finite & settled & (fro(A) <= 1e-8)
        keep = finite & ~done  # a non-finite H has diverged: NaN
        if np.all(keep):  # all still iterating (the usual case): no copies
            H = Hn
            continue
        if not batch:
            return Hn if done else out
        out[live[done]] = Hn[done]
        live, A, G, H = live[keep], A[keep], G[keep], Hn[keep]
        if not len(live):
            break
    return out


# -- one period of the equation, evaluated --------------------------------------------
@dataclass(frozen=True)
class _Evaluation:
    """F_k, H_k, A_k + B_k F_k and R_k = Ric_k(X_{k+1}) - X_k for a periodic X, with the relative residuals."""

    F: list[np.ndarray]
    H: list[np.ndarray]
    Acl: np.ndarray
    R: np.ndarray
    residuals: np.ndarray

    @property
    def worst(self) -> float:
        return float(np.max(self.residuals))


class _Padded(NamedTuple):
    """A batch of N problems of equal sizes per tick (:func:`_padded`).

    A (N, h, n, n), B (N, h, n, m), C (N, h, p, n), D (N, h, p, m), padded; DD = D'D, DC = D'C,
    CC = C'C per problem and tick; mask (h, m), m (h,), p (h,): shared by the batch.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    mask: np.ndarray
    m: np.ndarray
    p: np.ndarray
    DD: np.ndarray
    DC: np.ndarray
    CC: np.ndarray


#: the fields of a _Padded that hold one entry per problem of the batch
_PER_PROBLEM = ("A", "B", "C", "D", "DD", "DC", "CC")


def _padded(problems: Sequence[tuple]) -> _Padded:
    """Problems (A, B, C, D) of equal sizes per tick (:func:`_signature`) as one batch (:class:`_Padded`).

    Each stacked over the period, B and D padded with zero columns and C, D with zero rows.
    Zero rows change neither C'C nor C'D; a zero column j of B and D gets 1
    on the diagonal of H (``mask``), so that its gain row is 0 and G H^{-1} G'
    is unchanged. One batched evaluation then serves ticks of any size.
    m[k], p[k]: the input and output counts of tick k. DD = D'D, DC = D'C,
    CC = C'C per tick, formed once for the backward pass and the evaluations.
    Filled batched over the problems and the ticks of equal sizes (:func:`_groups`).
    """
    A0, B0, C0, _D0 = problems[0]
    N, h, n = len(problems), len(A0), A0[0].shape[0]
    m = max(b.shape[1] for b in B0)
    p = max(c.shape[0] for c in C0)
    Bs, Cs, Ds = np.zeros((N, h, n, m)), np.zeros((N, h, p, n)), np.zeros((N, h, p, m))
    mask = np.zeros((h, m))
    for (mk, pk), ks in _groups(B0, C0).items():
        Bs[:, ks, :, :mk] = np.array([[B[k] for k in ks] for _A, B, _C, _D in problems])
        Cs[:, ks, :pk] = np.array([[C[k] for k in ks] for _A, _B, C, _D in problems])
        Ds[:, ks, :pk, :mk] = np.array([[D[k] for k in ks] for _A, _B, _C, D in problems])
        mask[ks, mk:] = 1.0
    Dt = _T(Ds)
    As = np.array([A for A, _B, _C, _D in problems], dtype=float)
    return _Padded(As, Bs, Cs, Ds, mask, np.array([b.shape[1] for b in B0], dtype=np.int64),
                   np.array([c.shape[0] for c in C0], dtype=np.int64), Dt @ Ds, Dt @ Cs, _T(Cs) @ Cs)


def _signature(A, B, C) -> tuple:
    """What problems must share to be solved in one batch: the sizes, per tick."""
    return np.shape(A), tuple(b.shape[1] for b in B), tuple(c.shape[0] for c in C)


def _take(padded: _Padded, idx) -> _Padded:
    """The problems ``idx`` (an index array, or a slice) of a batch."""
    return padded._replace(**{f: getattr(padded, f)[idx] for f in _PER_PROBLEM})


def _evaluate(X: np.ndarray, padded: _Padded) -> list[_Evaluation]:
    """The plain-form right-hand side at every tick of every problem, from the X_{k+1} given (X: (N, h, n, n)).

    The plain form A'XA + C'C - G H^{-1} G' is used (not the Joseph form that
    :func:`_sweep` builds X with), so that the residual is a check by another
    formula. Its round-off is of the size of eps times the terms, which is
    why the residual is normalized by their sum (Benner's relative residual).
    Batched over the problems and the period (``padded``: :func:`_padded` of A, B, C, D).
    """
    As, Bs, mask = padded.A, padded.B, padded.mask
    N, h, n, m = Bs.shape
    Xn = np.concatenate((X[:, 1:], X[:, :1]), axis=1)  # X_{k+1}
    XB = Xn @ Bs
    Hs = _sym(padded.DD + _T(Bs) @ XB)
    Hs[..., np.arange(m), np.arange(m)] += mask
    G = _T(As) @ XB + _T(padded.DC)
    Fs = -np.linalg.solve(Hs, _T(G)) if m else np.zeros((N, h, 0, n))
    GHG = -G @ Fs  # symmetric to round-off; R is symmetrized below
    AXA = _T(As) @ Xn @ As
    CC = padded.CC
    R = AXA + CC
    R -= GHG
    R -= X
    R = _sym(R)
    fro = lambda M: np.sqrt(np.einsum("...ij,...ij->...", M, M))  # noqa: E731
    scale = fro(X) + fro(AXA) + fro(CC) + fro(GHG)
    res = np.divide(fro(R), scale, out=np.zeros((N, h)), where=scale > 0)
    Acl = As + Bs @ Fs
    widths = padded.m
    return [_Evaluation([Fs[i, k, :widths[k]] for k in range(h)], [Hs[i, k, :widths[k], :widths[k]] for k in range(h)],
                        Acl[i], R[i], res[i]) for i in range(N)]


def _cholesky_solve(S: np.ndarray, R: np.ndarray, k: int) -> np.ndarray:
    """S^{-1} R for each matrix of the stacks S (N, m, m), symmetric positive definite, and R (N, m, r),
    or for one S, R, by one LAPACK dposv each. Raises LinAlgError when some S is not positive definite
    (at tick ``k``)."""
    if S.ndim == 3:
        out = np.empty(R.shape)
        for i in range(len(S)):
            out[i] = _cholesky_solve(S[i], R[i], k)
        return out
    _c, out, info = lapack.dposv(S, R, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"backward pass: D'D + B'XB not positive definite at tick {k}")
    return out


def _alone(padded: _Padded) -> _Padded:
    """A batch of one as that problem's own arrays (h, ., .), for the sequential loops: numpy's product of
    28 x 28 matrices costs about 3 us less than that of (1, 28, 28) stacks, and a synthesis takes a few
    hundred of them one after the other. The loops index ticks as [..., k, :, :], so they take either."""
    return padded._replace(**{f: getattr(padded, f)[0] for f in _PER_PROBLEM})


def _sweep(padded: _Padded, X0: np.ndarray) -> np.ndarray:
    """X_{h-1}, ..., X_0 from X_h = X0 (N, n, n) by one backward pass in Joseph form, symmetrized: (N, h, n, n).

    (A + B F)' X (A + B F) + (C + D F)'(C + D F) with the optimal F is
    symmetric positive semidefinite by construction, and the pass contracts
    errors along the closed loop. D'D and D'C come with the padded data
    (:func:`_padded`). Batched over the problems; a batch of one runs as that problem alone
    (:func:`_alone`). Raises LinAlgError when some D'D + B'XB is not positive definite (X far
    from a solution).
    """
    if padded.A.shape[0] == 1:
        return _sweep_loop(_alone(padded), X0[0])[None]
    return _sweep_loop(padded, X0)


def _sweep_loop(P: _Padded, X0: np.ndarray) -> np.ndarray:
    h, n = P.A.shape[-3], P.A.shape[-1]
    X = np.empty(P.A.shape[:-3] + (h, n, n))
    Xn = X0
    for k in range(h - 1, -1, -1):
        mk, pk = P.m[k], P.p[k]
        Ak, Ck = P.A[..., k, :, :], P.C[..., k, :pk, :]
        if mk:
            Bk, Dk = P.B[..., k, :, :mk], P.D[..., k, :pk, :mk]
            XB = Xn @ Bk
            # F_k = -H_k^{-1}(B'XA + D'C), H_k = D'D + B'XB, by one Cholesky solve (LAPACK dposv)
            Fk = -_cholesky_solve(P.DD[..., k, :mk, :mk] + _T(Bk) @ XB, _T(XB) @ Ak + P.DC[..., k, :mk, :], k)
            Acl, Ccl = Ak + Bk @ Fk, Ck + Dk @ Fk
        else:
            Acl, Ccl = Ak, Ck
        Xn = X[..., k, :, :] = _sym(_T(Acl) @ Xn @ Acl + _T(Ccl) @ Ccl)
    return X


def _periodic_stein(Acl: list[np.ndarray], R: list[np.ndarray]) -> np.ndarray | None:
    """Delta_k = Acl_k' Delta_{k+1} Acl_k + R_k, h-periodic; None unless the closed loop is stable.

    Condensed to Delta_0 = Psi' Delta_0 Psi + sum_k Psi_k' R_k Psi_k with
    Psi_k = Acl_{k-1} ... Acl_0, Psi = Psi_h (Smith doubling, scipy's Stein
    solver as fallback), then one backward pass.
    """
    h, n = len(Acl), Acl[0].shape[0]
    Psi = np.eye(n)
    W = np.zeros((n, n))
    for k in range(h):
        W += Psi.T @ R[k] @ Psi
        Psi = Acl[k] @ Psi
    if not np.all(np.isfinite(Psi)) or np.max(np.abs(np.linalg.eigvals(Psi))) >= 1.0:
        return None
    D0, _ = _stein_doubling(Psi.T, W)  # stability decided above
    if D0 is None:
        D0 = sla.solve_discrete_lyapunov(Psi.T, W)
    Dl = np.empty((h, n, n))
    Dn = 0.5 * (D0 + D0.T)
    for k in range(h - 1, -1, -1):
        Dk = Acl[k].T @ Dn @ Acl[k] + R[k]
        Dn = Dl[k] = 0.5 * (Dk + Dk.T)
    return Dl


def _newton(X: np.ndarray, ev: _Evaluation, padded) -> tuple[np.ndarray, _Evaluation, int]:
    """Newton (Hewer) refinement of a stabilizing X (h, n, n) in correction form, while it helps.

    Each step solves the periodic Stein equation of the current closed loop
    for the correction, Delta_k = Acl_k' Delta_{k+1} Acl_k + R_k (the
    derivative of the Riccati map at the optimal gain is Acl' . Acl), which
    converges quadratically to the stabilizing solution from a stabilizing
    start (Hewer 1971; Bittanti & Colaneri 2009, ch. 13), monotonically
    (each step is the cost of the previous step's gain), so far from the
    solution a step may only halve the error. Stops below REFINE_ABOVE / 100,
    after MAX_NEWTON steps, or as soon as a step does not lower the residual
    (round-off reached) or cannot be taken (a LinAlgError or a non-finite
    correction); the best iterate is kept. ``padded``: the problem, a batch of one.
    """
    steps = 0
    while ev.worst > REFINE_ABOVE * 1e-2 and steps < MAX_NEWTON:
        try:
            with np.errstate(all="ignore"):
                Dl = _periodic_stein(ev.Acl, ev.R)
                if Dl is None or not np.all(np.isfinite(Dl)):
                    break
                Xn = X + Dl
                evn = _evaluate(Xn[None], padded)[0]
        except (np.linalg.LinAlgError, ValueError):  # a step that cannot be taken does not help either
            break
        steps += 1
        if not evn.worst < ev.worst:  # round-off reached (or a non-finite step): keep the better iterate
            break
        X, ev = Xn, evn
    return X, ev, steps


# -- the fast path -----------------------------------------------------------------------
_Fast = tuple[np.ndarray, _Evaluation, float]


def _fast_path(padded: _Padded, rep: np.ndarray) -> list[_Fast | None]:
    """(X, its evaluation, closed-loop radius) from the fast path of the module docstring, or None, per problem.

    The problems of the batch go through every step together (one numpy call serves all
    of them: at the paper's sizes the calls, not the arithmetic, are most of the cost).
    Every linear-algebra step of the path runs inside one guard: the
    condensation (a triangular solve per tick), the period map and its
    per-tick Woodbury Cholesky factors, the doubling (an LU per step), the
    backward pass (a Cholesky per tick) and the gains of the evaluation
    (batched LU). A LinAlgError from any of them in a batch of several sends each problem
    through the path alone; for a problem alone, as do a non-finite value
    anywhere (overflow of the composed map for strongly unstable A_k) or a
    closed loop that is not stable, it gives None, and the caller takes the
    lifted-DARE start (item 2): the fast path only ever decides that it
    cannot be used, never that a solution does not exist. ``rep``: runs of equal ticks that
    hold in every problem of the batch (:func:`_distinct`).
    """
    N = padded.A.shape[0]
    try:
        with np.errstate(all="ignore"):  # overflow is detected below, not warned about
            return _fast_batch(padded, rep)
    except np.linalg.LinAlgError:
        if N == 1:
            return [None]
        alone = [_take(padded, slice(i, i + 1)) for i in range(N)]
        return [_fast_path(one, _distinct(one))[0] for one in alone]


def _fast_batch(padded: _Padded, rep: np.ndarray) -> list[_Fast | None]:
    N = padded.A.shape[0]
    out: list[_Fast | None] = [None] * N
    A, G, H = _period_map(_condense(padded, rep), rep)
    finite = lambda M: np.isfinite(M).all(axis=tuple(range(1, M.ndim)))  # noqa: E731  per problem
    ok = finite(A) & finite(G) & finite(H)
    X0 = np.full(H.shape, np.nan)
    if ok.any():
        X0[ok] = _sda(A[ok], G[ok], H[ok])
    idx = np.flatnonzero(finite(X0))
    if not len(idx):
        return out
    sub = padded if len(idx) == N else _take(padded, idx)
    X = _sweep(sub, X0[idx])
    evs = _evaluate(X, sub)
    good = [j for j, ev in enumerate(evs)
            if np.all(np.isfinite(X[j])) and np.all(np.isfinite(ev.residuals)) and np.all(np.isfinite(ev.Acl))]
    if good:
        radii = _radii(np.stack([evs[j].Acl for j in good]))
        for j, radius in zip(good, radii):
            if radius < 1.0 - 1e-10:
                out[idx[j]] = (X[j], evs[j], float(radius))
    return out


# -- starts ------------------------------------------------------------------------------
def _start_lifted(A, B, C, D) -> np.ndarray:
    """X_0 from scipy's DARE of the lifted problem at phase 0 (deflating subspace of the extended pencil).

    Needs only the existence conditions: (A_bar, B_bar) stabilizable, D_bar
    full column rank, no unobservable unit-circle mode. Raises LinAlgError /
    ValueError when scipy finds none.
    """
    Abar, Bbar, Cbar, Dbar = _lift_blocks(A, B, C, D)
    X = sla.solve_discrete_are(Abar, Bbar, Cbar.T @ Cbar, Dbar.T @ Dbar, s=Cbar.T @ Dbar)
    return 0.5 * (X + X.T)


# -- diagnosis ---------------------------------------------------------------------------
def _unit_circle_modes(At: np.ndarray, Ct: np.ndarray, tol: float = 1e-6) -> list[tuple[complex, np.ndarray, float]]:
    """Modes of At with ||z| - 1| <= tol that Ct does not see: (z, eigenvector, smallest singular value).

    PBH on [At - z I; basis of the row space of Ct], the basis orthonormal so
    that the decision does not depend on the size of the weights; rank
    decided at 1e-8 max(1, ||At||).
    """
    n = At.shape[0]
    basis = np.zeros((0, n))
    if Ct.size:
        _, sv, Vt = np.linalg.svd(Ct, full_matrices=False)
        if sv.size and sv[0] > 0:
            basis = Vt[sv > 1e-12 * sv[0]]
    scale = max(1.0, np.linalg.norm(At, 2))
    out = []
    for z in np.linalg.eigvals(At):
        if abs(abs(z) - 1.0) > tol:
            continue
        _, s, Vh = np.linalg.svd(np.vstack([At - z * np.eye(n), basis.astype(complex)]))
        if s[n - 1] <= 1e-8 * scale:
            out.append((complex(z), Vh[n - 1].conj(), float(s[n - 1])))
    return out


def _circle_error(Abar, Bbar, Cbar, Dbar, terms) -> SynthesisError | None:
    """The error naming a unit-circle mode of the lifted pair that the cost does not see, or None.

    The pair is the lift with the cross term removed, A~ = A_bar - B_bar
    D_bar^+ C_bar, C~ = (I - D_bar D_bar^+) C_bar; such a mode is an
    invariant zero of the lifted system on the unit circle.
    """
    n = Abar.shape[0]
    if Dbar.shape[1]:
        Q1, R1 = np.linalg.qr(Dbar)
        At = Abar - Bbar @ sla.solve_triangular(R1, Q1.T @ Cbar)
        Ct = Cbar - Q1 @ (Q1.T @ Cbar)
    else:
        At, Ct = Abar, Cbar
    circle = _unit_circle_modes(At, Ct)
    if not circle:
        return None
    z, v, s = circle[0]
    big = [int(i) for i in np.argsort(-np.abs(v))[: min(4, n)] if abs(v[i]) >= 0.1 * np.abs(v).max()]
    return SynthesisError(
        f"{terms['what']}: no stabilizing solution: "
        + terms["circle"].format(z=f"{z:.6g}", a=abs(z))
        + f" (PBH smallest singular value {s:.1e}; the mode lies mostly in {terms['state']}s "
        + ", ".join(str(i) for i in big) + f"); {terms['circle_hint']}",
        "unit-circle zero",
    )


def _diagnose(A, B, C, D, terms, reason: str) -> SynthesisError:
    """The failed existence condition, with its evidence, or a solver failure that says which conditions hold.

    Computed only on failure, on the lifted data (Lemma III.1): PBH of
    (A_bar, B_bar) for stabilizability (the Gram matrix of the condensed map
    would square B_bar's small singular values), then the lifted pair with
    the cross term removed, A~ = A_bar - B_bar D_bar^+ C_bar,
    C~ = (I - D_bar D_bar^+) C_bar, for a mode on the unit circle that the
    cost does not see (an invariant zero of the lifted system there).
    """
    Abar, Bbar, Cbar, Dbar = _lift_blocks(A, B, C, D)
    bad = _pbh_failures(Abar, Bbar, 1e-9)
    if bad:
        return SynthesisError(
            f"{terms['what']}: {terms['pair']} is not {terms['stab']}: multiplier {bad[0]:.6g} "
            f"(|.| = {abs(bad[0]):.6g}) {terms['verb']}",
            terms["stab"],
        )
    circle = _circle_error(Abar, Bbar, Cbar, Dbar, terms)
    if circle is not None:
        return circle
    return SynthesisError(
        f"{terms['what']}: no stabilizing solution found ({reason}), although {terms['pair']} is {terms['stab']}, "
        f"the {terms['rank_cond']} condition holds and no unit-circle mode is hidden (to the tolerances of "
        "core.periodic.riccati): the problem is too ill-conditioned for the solver",
        "riccati solver",
    )


def _refined(X, ev, radius, method, padded):
    """(X, evaluation, radius, method, Newton steps) after the refinement of item 3 of the module docstring."""
    steps = 0
    if ev.worst > REFINE_ABOVE or not radius < 1.0 - 1e-10:
        X, ev, steps = _newton(X, ev, padded)
        radius = _radius(ev.Acl)
    return X, ev, radius, method, steps


# -- the solver ----------------------------------------------------------------------------
def _finish(A, B, C, D, padded: _Padded, fast: _Fast | None, terms) -> ControlRiccati:
    """One problem's solution from its fast-path result (or None): items 2-4 of the module docstring.
    ``padded``: the problem, a batch of one. Raises SynthesisError naming the failed condition."""
    best = None  # (X, evaluation, radius, method, Newton steps)
    if fast is not None:
        best = _refined(*fast, "doubling", padded)
    if best is None or best[1].worst > WARN_ABOVE:
        # doubling needs (C~, A~) detectable, the stabilizing solution does not; and where doubling lost
        # accuracy that Newton could not restore, the lifted start may not have lost it
        try:
            with np.errstate(all="ignore"):
                X0 = _start_lifted(A, B, C, D)
                X = _sweep(padded, X0[None])[0]
                if not np.all(np.isfinite(X)):
                    raise np.linalg.LinAlgError("the backward pass from the lifted-DARE start overflowed")
                ev = _evaluate(X[None], padded)[0]
                radius = _radius(ev.Acl)
        except (np.linalg.LinAlgError, ValueError) as exc:
            if best is None:
                raise _diagnose(A, B, C, D, terms, f"scipy: {exc}") from None
        else:
            lifted = _refined(X, ev, radius, "lifted DARE", padded)
            rank = lambda c: (not c[2] < 1.0 - 1e-10, c[1].worst)  # noqa: E731  stabilizing first, then accurate
            if best is None or rank(lifted) < rank(best):
                best = lifted
    X, ev, radius, method, steps = best
    if not radius < 1.0 - 1e-10:
        raise _diagnose(A, B, C, D, terms, f"closed-loop multiplier modulus {radius:.6g} >= 1")
    if radius > 1.0 - NEAR_CIRCLE:
        # A unit-circle pencil eigenvalue of multiplicity two splits by about sqrt(eps) in round-off, so a
        # solver may return a "stabilizing" X with a multiplier 1 - 1e-8 for a problem that has none.
        circle = _circle_error(*_lift_blocks(A, B, C, D), terms)
        if circle is not None:
            raise circle
    return ControlRiccati(X=X, F=ev.F, H=ev.H, residuals=ev.residuals, closed_loop_radius=radius,
                          method=method, newton_steps=steps)


def _solve_many(problems, terms, checked: bool = False) -> list[ControlRiccati | SynthesisError]:
    """Control Riccati equations with per-tick input sizes, each (A, B, C, D) of ``problems``;
    ``terms`` words the errors (module docstring). A problem whose solution does not exist gets
    the SynthesisError naming why in its place (an InputError is raised). Problems with the
    same sizes per tick (:func:`_signature`) take the fast path as one batch; the rest is per problem.
    ``checked``: the caller has run :func:`_check_inputs` on these data (or on their dual) already."""
    out: list = [None] * len(problems)
    batches: dict[tuple, list[int]] = {}
    for i, (A, B, C, D) in enumerate(problems):
        if not checked:
            _check_inputs(A, B, C, D)
        batches.setdefault(_signature(A, B, C), []).append(i)
    chunks = []
    for ids in batches.values():
        step = batch_size(len(problems[ids[0]][0]))
        chunks += [ids[j:j + step] for j in range(0, len(ids), step)]
    for ids in chunks:
        padded = _padded([problems[i] for i in ids])
        rep = _distinct(padded)  # the runs of equal ticks hold in any subset of the chunk too
        keep = []
        for j, bad in enumerate(_input_rank_failures(padded, rep)):
            if bad is None:
                keep.append(j)
            else:
                out[ids[j]] = SynthesisError(f"{terms['what']}: " + terms["rank"].format(k=bad[0], r=bad[1], m=bad[2]),
                                             terms["rank_cond"])
        if not keep:
            continue
        for j, fast in zip(keep, _fast_path(padded if len(keep) == len(ids) else _take(padded, keep), rep)):
            try:
                out[ids[j]] = _finish(*problems[ids[j]], _take(padded, slice(j, j + 1)), fast, terms)
            except SynthesisError as exc:
                out[ids[j]] = exc
    return out


def _accuracy_warning(what: str, residuals: np.ndarray, steps: int, method: str) -> str | None:
    """The AccuracyWarning text when the largest residual exceeds WARN_ABOVE (and issue it), else None."""
    worst = float(np.max(residuals))
    if not worst > WARN_ABOVE:
        return None
    k = int(np.argmax(residuals))
    text = (f"{what}: relative residual {worst:.2e} at tick {k} exceeds {WARN_ABOVE:g} after {steps} Newton "
            f"step(s) from the {method} start; the controller may be measurably worse than the optimum")
    warnings.warn(text, AccuracyWarning, stacklevel=4)
    return text


def _one(results: list):
    """The only result of a batch of one, raised when it is an error."""
    if isinstance(results[0], Exception):
        raise results[0]
    return results[0]


def solve_control_riccati(A, B, C, D, checked: bool = False) -> ControlRiccati:
    """Stabilizing periodic solution X_k of the control Riccati equation (module docstring).

    A: (h, n, n); B, C, D: (h, ., .) arrays or lists of per-tick matrices.
    A stabilizing solution exists, and is returned, exactly when D_k'D_k is
    nonsingular at every tick, (A, B) is stabilizable and no mode of the
    lifted pair on the unit circle is unobservable from the cost (once the
    cross term is removed). When one fails, :class:`SynthesisError` names it
    (``condition`` "input weight full rank", "stabilizable" or "unit-circle
    zero") with its evidence: the tick and rank, the uncontrollable
    multiplier, or the unit-circle mode and the states it lives in. Should
    the solver fail with all three holding, the error says so ("riccati
    solver"). A residual above WARN_ABOVE after refinement issues an
    :class:`core.errors.AccuracyWarning` and is kept in ``warning``.
    ``checked``: the data come from a core.periodic.systems.PeriodicSS, which
    checked their shapes and values already (core.periodic.h2.h2syn).
    """
    return _one(solve_control_riccatis([(A, B, C, D)], checked=checked))


def solve_control_riccatis(problems, checked: bool = False) -> list[ControlRiccati | SynthesisError]:
    """:func:`solve_control_riccati` of each (A, B, C, D) of ``problems``, solved together.

    Problems of equal sizes per tick (a design family's grid points) go through the fast
    path as one batch, so that each numpy call serves all of them; the results equal those
    of each problem solved alone to round-off. A problem without a solution gets its
    SynthesisError in its place (returned, not raised); an InputError is raised.
    """
    as_list = lambda M: [np.asarray(m, dtype=float) for m in M]  # noqa: E731
    data = [(np.asarray(A, dtype=float), as_list(B), as_list(C), as_list(D)) for A, B, C, D in problems]
    out = []
    for sol in _solve_many(data, _CONTROL_TERMS, checked=checked):
        text = None if isinstance(sol, SynthesisError) else _accuracy_warning(
            _CONTROL_TERMS["what"], sol.residuals, sol.newton_steps, sol.method)
        out.append(dataclasses.replace(sol, warning=text) if text else sol)
    return out


def solve_filter_riccati(A, B, C, D, checked: bool = False) -> FilterRiccati:
    """Stabilizing periodic solution Y_k of the filter Riccati equation (module docstring).

    A: (h, n, n); B: noise input matrices; C[k], D[k]: the measurement rows
    used at tick k (their number may vary with k; unsampled channels must be
    removed by the caller: they would make W_k singular).

    Solved as the control equation of the dual, time-reversed system: dual
    tick j holds (A'_{h-1-j}, C'_{h-1-j}, B'_{h-1-j}, D'_{h-1-j}), so that
    Y_k = X~_{(h-k) mod h}, L_k = -F~'_{h-1-k}, and the residual of the step
    Y_k -> Y_{k+1} is the dual's at tick h-1-k. Existence conditions, the
    dual of the control equation's: D_k D_k' nonsingular, (C, A)
    detectable, no unit-circle mode that the noise does not excite.
    ``checked`` as for :func:`solve_control_riccati`.
    """
    return _one(solve_filter_riccatis([(A, B, C, D)], checked=checked))


def solve_filter_riccatis(problems, checked: bool = False) -> list[FilterRiccati | SynthesisError]:
    """:func:`solve_filter_riccati` of each (A, B, C, D) of ``problems``, solved together
    (as :func:`solve_control_riccatis`: errors of the equations returned in their place)."""
    duals = []
    for A, B, C, D in problems:
        A = np.asarray(A, dtype=float)
        h = A.shape[0] if A.ndim == 3 else 0
        Bl = [np.asarray(m, dtype=float) for m in B]
        Cl = [np.asarray(m, dtype=float) for m in C]
        Dl = [np.asarray(m, dtype=float) for m in D]
        if not checked:
            _check_inputs(A, Bl, Cl, Dl)
        rev = [h - 1 - j for j in range(h)]
        duals.append((np.stack([A[i].T for i in rev]), [Cl[i].T for i in rev], [Bl[i].T for i in rev],
                      [Dl[i].T for i in rev]))
    out = []
    for dual in _solve_many(duals, _FILTER_TERMS, checked=True):
        if isinstance(dual, SynthesisError):
            out.append(dual)
            continue
        h = dual.X.shape[0]
        rev = [h - 1 - j for j in range(h)]
        Y = np.stack([dual.X[(h - k) % h] for k in range(h)])
        L = [-dual.F[h - 1 - k].T for k in range(h)]
        W = [dual.H[h - 1 - k] for k in range(h)]
        res = dual.residuals[rev].copy()
        text = _accuracy_warning(_FILTER_TERMS["what"], res, dual.newton_steps, dual.method)
        out.append(FilterRiccati(Y=Y, L=L, W=W, residuals=res, closed_loop_radius=dual.closed_loop_radius,
                                 method=dual.method, newton_steps=dual.newton_steps, warning=text))
    return out
