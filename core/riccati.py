"""Stabilizing solutions of the periodic Riccati equations (paper Sec. V.D, Eq. 32-33).

Control (backward in time), for the cost sum_k ||C_k x_k + D_k u_k||^2 with
x_{k+1} = A_k x_k + B_k u_k:

    X_k = A_k' X_{k+1} A_k + C_k'C_k
          - (A_k' X_{k+1} B_k + C_k'D_k)(D_k'D_k + B_k' X_{k+1} B_k)^{-1}(.)'

Filter (forward in time), for x_{k+1} = A_k x_k + B_k w_k, y_k = C_k x_k + D_k w_k:

    Y_{k+1} = A_k Y_k A_k' + B_k B_k'
              - (A_k Y_k C_k' + B_k D_k')(D_k D_k' + C_k Y_k C_k')^{-1}(.)'

Method (shared/MATH.md §3; Bittanti & Colaneri, "Periodic Systems", 2009,
ch. 13): each tick's Riccati map is written X -> H_k + At_k' X (I + G_k X)^{-1} At_k
(the cross term removed by a QR of D_k) and the h maps are composed into the
one-period map X_h -> X_0. That map is the condensed form of the DARE of
the lifted problem (Eq. 13 applied to the cost), obtained without forming
the lifted matrices, whose input dimension is h times larger. Its
stabilizing fixed point X_0 is found by structure-preserving doubling (Chu,
Fan, Lin & Wang 2004), and one backward pass of the recursion in Joseph form
(A + B F)' X (A + B F) + (C + D F)'(C + D F), symmetrized, gives every other
tick. The backward pass contracts errors along the closed loop, so no
iteration to convergence is needed, and the plain-recursion divergence of
MATH.md §3 cannot occur. :func:`lifted_control_dare` keeps the naive route
(scipy's DARE of the lifted problem at one phase) for cross-checks.

Numerically weak where the lift is: for long periods with strongly unstable
A_k the composed map, like Phi(h, 0), is badly conditioned and loses digits
(a periodic Schur method would not). Doubling converges quadratically but
needs about log2(log(eps)/log(rho)) steps for a closed-loop spectral radius
rho, so it gives up (and a SynthesisError is raised) when rho is within
1e-10 of 1. The ``residual`` of each result reports how well the backward
pass closes on X_0 after one period.

The measurement dimension may change from tick to tick (multi-rate sampling):
B, C and D are given as lists whose k-th entries may have different numbers
of columns (control) or rows (filter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from core.errors import InputError, SynthesisError
from core.periodic import _lift_blocks, _pbh_failures

__all__ = ["ControlRiccati", "FilterRiccati", "solve_control_riccati", "solve_filter_riccati", "lifted_control_dare"]


@dataclass(frozen=True)
class ControlRiccati:
    """Stabilizing periodic solution of the control Riccati equation.

    X: (h, n, n), X[k] = X_k. F[k]: (m_k, n), the optimal gain u_k = F_k x_k.
    H[k] = D_k'D_k + B_k' X_{k+1} B_k. residual: relative mismatch between X_0,
    the doubling fixed point of the one-period map, and X_0 after one backward
    pass of the recursion.
    closed_loop_radius: largest multiplier modulus of A_k + B_k F_k.
    """

    X: np.ndarray
    F: list[np.ndarray]
    H: list[np.ndarray]
    residual: float
    closed_loop_radius: float


@dataclass(frozen=True)
class FilterRiccati:
    """Stabilizing periodic solution of the filter Riccati equation.

    Y: (h, n, n), Y[k] = Y_k, the one-step prediction error covariance at
    tick k. L[k]: (n, p_k), the predictor gain (A_k Y_k C_k' + B_k D_k') W_k^{-1}.
    W[k] = D_k D_k' + C_k Y_k C_k'. closed_loop_radius: largest multiplier
    modulus of A_k - L_k C_k.
    """

    Y: np.ndarray
    L: list[np.ndarray]
    W: list[np.ndarray]
    residual: float
    closed_loop_radius: float


_CONTROL_TERMS = {
    "what": "control Riccati equation",
    "pair": "(A, B)",
    "stab": "stabilizable",
    "verb": "cannot be moved by the input",
    "rank": "D'D (the weight on the control input) is singular at tick {k}: rank {r} < {m} inputs",
    "rank_cond": "input weight full rank",
    "zero": "(A, B, C, D) has an invariant zero or unobservable mode on the unit circle",
}
_FILTER_TERMS = {
    "what": "filter Riccati equation",
    "pair": "(C, A)",
    "stab": "detectable",
    "verb": "is not seen by the measurements",
    "rank": "D D' (the noise on the sampled measurements) is singular at tick {k}: rank {r} < {m} measured channels",
    "rank_cond": "measurement noise full rank",
    "zero": "(A, B, C, D) has an invariant zero or uncontrollable noise mode on the unit circle",
}


def lifted_control_dare(A: Sequence[np.ndarray], B, C, D, phase: int = 0) -> np.ndarray:
    """X_phase from the DARE of the lifted LQ problem at ``phase`` (one DARE, Eq. 13).

    The lifted cost over one period is ||C_bar x + D_bar u_bar||^2, so X_phase
    solves A_bar'XA_bar - X - (A_bar'XB_bar + S)(R + B_bar'XB_bar)^{-1}(.)' + Q = 0
    with Q = C_bar'C_bar, S = C_bar'D_bar, R = D_bar'D_bar. This is the naive
    route when called at every phase; the tests and the benchmark use it as the
    independent reference (:func:`solve_control_riccati` does not call it). Raises numpy/scipy LinAlgError or ValueError when scipy finds no
    stabilizing solution.
    """
    h = len(A)
    idx = [(phase + i) % h for i in range(h)]
    Abar, Bbar, Cbar, Dbar = _lift_blocks([A[i] for i in idx], [B[i] for i in idx], [C[i] for i in idx], [D[i] for i in idx])
    X = sla.solve_discrete_are(Abar, Bbar, Cbar.T @ Cbar, Dbar.T @ Dbar, s=Cbar.T @ Dbar)
    return 0.5 * (X + X.T)


def _radius(Acl: Sequence[np.ndarray]) -> float:
    Phi = np.eye(Acl[0].shape[0])
    for M in Acl:
        Phi = M @ Phi
    return float(np.max(np.abs(np.linalg.eigvals(Phi)))) if Phi.size else 0.0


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
        if any(np.ndim(m) != 2 for m in M):
            k = next(k for k, m in enumerate(M) if np.ndim(m) != 2)
            raise InputError(f"Riccati: {name} at tick {k} must be a matrix, got shape {np.shape(M[k])}")
        if not math.isfinite(sum(float(np.sum(m)) for m in M)):  # cheap screen; overflow double-checks
            k = next((k for k, m in enumerate(M) if not np.all(np.isfinite(m))), None)
            if k is not None:
                raise InputError(f"Riccati: {name} at tick {k} holds a non-finite value")
    for k in range(h):
        if B[k].shape[0] != n or C[k].shape[1] != n or D[k].shape != (C[k].shape[0], B[k].shape[1]):
            raise InputError(
                f"Riccati: inconsistent shapes at tick {k}: A {A[k].shape}, B {B[k].shape}, C {C[k].shape}, D {D[k].shape}"
            )
    return h


def _condense(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray):
    """One tick of the Riccati map written as X -> H + At' X (I + G X)^{-1} At.

    With D = Q1 R1 (thin QR, R1 nonsingular): At = A - B R1^{-1} Q1' C,
    G = B (D'D)^{-1} B', H = C'(I - D (D'D)^{-1} D') C, the last formed as a
    Gram matrix of the projected C so that it stays positive semidefinite.
    """
    if B.shape[1] == 0:
        return A, np.zeros_like(A), C.T @ C
    Q1, R1 = np.linalg.qr(D)
    BR = sla.solve_triangular(R1, B.T, trans="T").T  # B R1^{-1}
    Cp = C - Q1 @ (Q1.T @ C)
    return A - BR @ (Q1.T @ C), BR @ BR.T, Cp.T @ Cp


def _compose(outer, inner):
    """Parameters of outer(inner(X)) for two maps of the form of :func:`_condense`.

    The doubling step of the structure-preserving doubling algorithm is the
    composition of a map with itself (Chu, Fan, Lin, Wang, Int. J. Control
    77(8), 2004); the same formula composes two different ticks.
    """
    A1, G1, H1 = outer
    A2, G2, H2 = inner
    W = np.eye(A1.shape[0]) + G1 @ H2
    WA = np.linalg.solve(W, A1)
    G = G2 + A2 @ np.linalg.solve(W, G1) @ A2.T
    return A2 @ WA, 0.5 * (G + G.T), H1 + 0.5 * (A1.T @ H2 @ WA + (A1.T @ H2 @ WA).T)


def _sda(A: np.ndarray, G: np.ndarray, H: np.ndarray, maxit: int = 40) -> np.ndarray | None:
    """Stabilizing solution of X = H + A' X (I + G X)^{-1} A by doubling, or None.

    Converges quadratically when the closed loop is stable: about
    log2(log(eps) / log(rho)) steps for closed-loop spectral radius rho, so 17
    steps even at rho = 0.9999. Returns None when it does not converge
    (unit-circle eigenvalues, or a loss of stabilizability). maxit = 40 covers
    rho up to 1 - 1e-10; past that many doublings round-off alone can drive
    A_k to zero for a unitary A, so more iterations would prove nothing.
    """
    with np.errstate(all="ignore"):  # a diverging iteration is detected below, not warned about
        return _sda_loop(A, G, H, maxit)


def _sda_loop(A: np.ndarray, G: np.ndarray, H: np.ndarray, maxit: int) -> np.ndarray | None:
    for _ in range(maxit):
        try:
            A, G, Hn = _compose((A, G, H), (A, G, H))
        except np.linalg.LinAlgError:  # I + G H singular: the iteration broke down
            return None
        if not np.all(np.isfinite(Hn)):
            return None
        # A_k -> 0 like rho^(2^k) exactly when the fixed point is stabilizing; a
        # settled H alone is not enough (H = 0 is a fixed point for a zero cost).
        settled = np.linalg.norm(Hn - H) <= 1e-15 * max(np.linalg.norm(Hn), 1e-300)
        H = Hn
        if settled and np.linalg.norm(A) <= 1e-8:
            return H
    return None


def _solve(A, B, C, D, terms) -> ControlRiccati:
    """Control Riccati equation with per-tick input sizes; ``terms`` words the errors.

    The h per-tick maps are composed into the one-period map X_h -> X_0 (the
    condensed lifted DARE, without forming the lifted matrices), X_0 is its
    stabilizing fixed point by doubling, and one backward Joseph-form pass
    gives every tick.
    """
    h = _check_inputs(A, B, C, D)
    n = A[0].shape[0]
    for k in range(h):
        m = D[k].shape[1]
        if m == 0:
            continue
        sv = np.linalg.svd(D[k], compute_uv=False)
        r = int(np.sum(sv > 1e-12 * max(sv[0], 1e-300))) if sv.size else 0
        if r < m:
            raise SynthesisError(f"{terms['what']}: " + terms["rank"].format(k=k, r=r, m=m), terms["rank_cond"])
    period = _condense(A[h - 1], B[h - 1], C[h - 1], D[h - 1])
    for k in range(h - 2, -1, -1):
        period = _compose(_condense(A[k], B[k], C[k], D[k]), period)
    Ac, Gc, Hc = period

    def diagnose(fallback: str) -> SynthesisError:
        # Named only on failure, so the success path pays nothing for it. PBH on the lifted pair
        # itself (Lemma III.1): the Gram matrix Gc would square B_bar's small singular values.
        Abar, Bbar, _, _ = _lift_blocks(A, B, [np.zeros((0, n))] * h, [np.zeros((0, b.shape[1])) for b in B])
        bad = _pbh_failures(Abar, Bbar, 1e-9)
        if bad:
            return SynthesisError(
                f"{terms['what']}: {terms['pair']} is not {terms['stab']}: multiplier {bad[0]:.6g} "
                f"(|.| = {abs(bad[0]):.6g}) {terms['verb']}",
                terms["stab"],
            )
        lam = [z for z in _pbh_failures(Ac.T, Hc, 1e-6) if abs(abs(z) - 1.0) < 1e-6]
        evidence = f" at z = {lam[0]:.6g}" if lam else ""
        return SynthesisError(f"{terms['what']}: {fallback}: {terms['zero']}{evidence}", "unit-circle zero")

    X0 = _sda(Ac, Gc, Hc)
    if X0 is None:
        raise diagnose("no stabilizing solution")

    X = np.empty((h, n, n))
    F: list[np.ndarray] = [np.empty(0)] * h
    H: list[np.ndarray] = [np.empty(0)] * h
    Xn = X0
    for k in range(h - 1, -1, -1):
        Ak, Bk, Ck, Dk = A[k], B[k], C[k], D[k]
        XB = Xn @ Bk
        Hk = Dk.T @ Dk + Bk.T @ XB
        Hk = 0.5 * (Hk + Hk.T)
        Fk = -np.linalg.solve(Hk, XB.T @ Ak + Dk.T @ Ck) if Bk.shape[1] else np.zeros((0, n))
        Acl, Ccl = Ak + Bk @ Fk, Ck + Dk @ Fk
        Xk = Acl.T @ Xn @ Acl + Ccl.T @ Ccl  # Joseph form: symmetric PSD by construction
        Xn = X[k] = 0.5 * (Xk + Xk.T)
        F[k], H[k] = Fk, Hk
    residual = float(np.linalg.norm(X[0] - X0) / max(np.linalg.norm(X0), 1e-300))
    radius = _radius([A[k] + B[k] @ F[k] for k in range(h)])
    if not radius < 1.0 - 1e-10:
        raise diagnose(f"no stabilizing solution (closed-loop multiplier modulus {radius:.6g} >= 1)")
    return ControlRiccati(X=X, F=F, H=H, residual=residual, closed_loop_radius=radius)


def solve_control_riccati(A, B, C, D) -> ControlRiccati:
    """Stabilizing periodic solution X_k of the control Riccati equation (module docstring).

    A: (h, n, n); B, C, D: (h, ., .) arrays or lists of per-tick matrices.
    Conditions checked, each raising :class:`SynthesisError` with its name:
    D_k'D_k nonsingular at every tick ("input weight full rank"), (A, B)
    stabilizable ("stabilizable", PBH on the lift, Lemma III.1), and no
    invariant zero of the lifted (A, B, C, D) on the unit circle
    ("unit-circle zero").
    """
    A = np.asarray(A, dtype=float)
    as_list = lambda M: [np.asarray(m, dtype=float) for m in M]  # noqa: E731
    return _solve(A, as_list(B), as_list(C), as_list(D), _CONTROL_TERMS)


def solve_filter_riccati(A, B, C, D) -> FilterRiccati:
    """Stabilizing periodic solution Y_k of the filter Riccati equation (module docstring).

    A: (h, n, n); B: noise input matrices; C[k], D[k]: the measurement rows
    used at tick k (their number may vary with k; unsampled channels must be
    removed by the caller: they would make W_k singular, shared/MATH.md §3).

    Solved as the control equation of the dual, time-reversed system: dual
    tick j holds (A'_{h-1-j}, C'_{h-1-j}, B'_{h-1-j}, D'_{h-1-j}), so that
    Y_k = X~_{(h-k) mod h} and L_k = -F~'_{h-1-k}. Conditions: D_k D_k'
    nonsingular, (C, A) detectable, no unit-circle zero.
    """
    A = np.asarray(A, dtype=float)
    h = A.shape[0] if A.ndim == 3 else 0
    Bl = [np.asarray(m, dtype=float) for m in B]
    Cl = [np.asarray(m, dtype=float) for m in C]
    Dl = [np.asarray(m, dtype=float) for m in D]
    _check_inputs(A, Bl, Cl, Dl)
    rev = [h - 1 - j for j in range(h)]
    dual = _solve(
        np.stack([A[i].T for i in rev]), [Cl[i].T for i in rev], [Bl[i].T for i in rev], [Dl[i].T for i in rev], _FILTER_TERMS
    )
    Y = np.stack([dual.X[(h - k) % h] for k in range(h)])
    L = [-dual.F[h - 1 - k].T for k in range(h)]
    W = [dual.H[h - 1 - k] for k in range(h)]
    return FilterRiccati(Y=Y, L=L, W=W, residual=dual.residual, closed_loop_radius=dual.closed_loop_radius)
