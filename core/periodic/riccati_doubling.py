"""The fast path of core.periodic.riccati: the one-period map of the control Riccati equation, composed
tick by tick, and its stabilizing fixed point by structure-preserving doubling, batched over problems.

Each tick's Riccati map (control form, core.periodic.riccati_batch) is written

    X -> H_k + At_k' X (I + G_k X)^{-1} At_k,   G_k = Bt_k Bt_k' (rank m_k),

with the cross term removed by a thin QR D_k = Q_1 R_1 (:func:`_condense`): At_k = A_k - B_k R_1^{-1} Q_1' C_k,
Bt_k = B_k R_1^{-1}, H_k = C_k'(I - D_k (D_k'D_k)^{-1} D_k') C_k, formed as a Gram matrix so that it stays
positive semidefinite. Two maps of this form compose to one (:func:`_compose`): with W = I + G_1 H_2,

    A = A_2 W^{-1} A_1,   G = G_2 + A_2 W^{-1} G_1 A_2',   H = H_1 + A_1' H_2 W^{-1} A_1,

and for a tick's factored G_1 = B_1 B_1' through Woodbury, one m_k x m_k Cholesky of S = I + B_1' H_2 B_1
instead of an LU of W (:func:`_compose_tick`). The h maps composed from the last tick to the first give
the map X_h -> X_0 (:func:`_period_map`), the condensed form of the lifted DARE (Eq. 13 applied to the
cost) without the lifted matrices; a run of at least _POWER_RUN bit-equal ticks (the paper's G_a repeats
ticks 1 to h-1; core.periodic.riccati_batch._distinct) is composed once as a power of its map by repeated
squaring (:func:`_power`). Doubling (:func:`_sda`; Chu, Fan, Lin & Wang, Int. J. Control 77(8), 2004) is
the composition of the period map with itself: A_j -> 0 like rho^(2^j) for closed-loop radius rho, and H_j
converges to the stabilizing X_0, quadratically. Then one backward pass gives every other tick.

Batches: every step runs on arrays stacked over the problems (N, h, ., .); each problem's doubling stops
at its own convergence; a factorization that fails in a batch sends each problem through the path alone
(:func:`_fast_path`), so each problem's result equals its result alone to round-off.

Numerically weak: doubling starts from H = C~'C~, so it needs (C~, A~) detectable, more than the existence
conditions: it fails when D_k is square (C~ = 0), when an unstable mode is unseen by the cost, or when the
closed loop is within 1e-10 of the unit circle (40 doublings); for long periods with strongly unstable A_k
the composed map is badly conditioned or overflows, like Phi(h, 0). Each of these only makes the fast path
give None: it never decides that a solution does not exist (core.periodic.riccati then takes the
lifted-DARE start, core.periodic.riccati_diagnosis).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from core.periodic.riccati_batch import _T, _distinct, _evaluate, _Evaluation, _Padded, _radii, _run_groups, _sweep, _sym, _take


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
        A1, B1, H1 = _period_map((At[0], Bt[0], Ht[0], m), rep)
        return A1[None], B1[None], H1[None]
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
    assert period is not None  # h >= 1 ticks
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
    live = np.arange(len(H))  # the problems still iterating (read only for a batch)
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
    lifted-DARE start (item 2 of core.periodic.riccati's docstring): the fast path only ever decides that it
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
