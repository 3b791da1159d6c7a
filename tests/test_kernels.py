"""The compiled kernels of the Riccati fast path (core.periodic.kernels) against numpy evaluations of their formulas.

Each kernel gets random data with per-tick sizes (as the multi-rate filter's dual has) and padding
filled with NaN, so that a kernel reading outside a tick's sizes fails the comparison; the
references are written here with numpy.linalg and scipy, independently of the kernels' loops.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from core.periodic import kernels

H, N, MMAX, PMAX = 5, 6, 3, 7


def _data(seed: int):
    """Padded A, B, C, D (padding NaN), sizes m, p, and the per-tick matrices as a list."""
    rng = np.random.default_rng(seed)
    m = rng.integers(1, MMAX + 1, H)
    m[1] = 0  # a tick with no input (a filter tick with nothing sampled)
    p = np.array([int(rng.integers(mk + 1, PMAX + 1)) for mk in m])
    A = rng.standard_normal((H, N, N)) / np.sqrt(N)
    B, C, D = (np.full(s, np.nan) for s in ((H, N, MMAX), (H, PMAX, N), (H, PMAX, MMAX)))
    ticks = []
    for k in range(H):
        Bk, Ck, Dk = rng.standard_normal((N, m[k])), rng.standard_normal((p[k], N)), rng.standard_normal((p[k], m[k]))
        B[k, :, :m[k]], C[k, :p[k]], D[k, :p[k], :m[k]] = Bk, Ck, Dk
        ticks.append((A[k], Bk, Ck, Dk))
    return A, B, C, D, m.astype(np.int64), p.astype(np.int64), ticks


def _products(ticks, pad_like):
    """DD = D'D, DC = D'C, CC = C'C per tick, padded with NaN."""
    h = len(ticks)
    DD, DC, CC = np.full((h, MMAX, MMAX), np.nan), np.full((h, MMAX, N), np.nan), np.empty((h, N, N))
    for k, (_A, _B, C, D) in enumerate(ticks):
        mk = D.shape[1]
        DD[k, :mk, :mk], DC[k, :mk], CC[k] = D.T @ D, D.T @ C, C.T @ C
    return DD, DC, CC


def _ric(A, B, C, D, X):
    """The optimal gain and the Riccati right-hand side A'XA + C'C - G H^-1 G' at one tick, by numpy."""
    Hk = D.T @ D + B.T @ X @ B
    G = A.T @ X @ B + C.T @ D
    F = -np.linalg.solve(Hk, G.T) if B.shape[1] else np.zeros((0, A.shape[0]))
    return F, Hk, A.T @ X @ A + C.T @ C + G @ F


def test_joseph_sweep_is_the_backward_recursion():
    A, B, C, D, m, p, ticks = _data(0)
    DD, DC, _ = _products(ticks, B)
    X0 = np.eye(N)
    X = np.empty((H, N, N))
    assert kernels.joseph_sweep(A, B, C, D, DD, DC, m, p, X0, X) == 0
    Xn = X0
    for k in range(H - 1, -1, -1):
        Ak, Bk, Ck, Dk = ticks[k]
        F, _Hk, plain = _ric(Ak, Bk, Ck, Dk, Xn)
        Acl, Ccl = Ak + Bk @ F, Ck + Dk @ F
        joseph = Acl.T @ Xn @ Acl + Ccl.T @ Ccl
        np.testing.assert_allclose(X[k], joseph, rtol=1e-12, atol=1e-12 * np.abs(joseph).max())
        np.testing.assert_allclose(X[k], plain, rtol=1e-10, atol=1e-10 * np.abs(plain).max())  # the same, other formula
        assert np.array_equal(X[k], X[k].T)
        Xn = joseph


def test_joseph_sweep_reports_the_tick_whose_factor_is_not_positive_definite():
    A, B, C, D, m, p, ticks = _data(1)
    DD, DC, _ = _products(ticks, B)
    X = np.empty((H, N, N))
    assert kernels.joseph_sweep(A, B, C, D, DD, DC, m, p, -1e6 * np.eye(N), X) == H  # 1 + tick h-1, the first one


def test_period_map_composes_the_tick_maps():
    rng = np.random.default_rng(2)
    A, B, C, D, m, p, ticks = _data(2)
    Ht = np.stack([c.T @ c for (_a, _b, c, _d) in ticks])
    A_, G_, H_ = np.empty((N, N)), np.empty((N, N)), np.empty((N, N))
    assert kernels.period_map(A, B, Ht, m, A_, G_, H_) == 0
    for _ in range(3):
        R = rng.standard_normal((N, N))
        X = R @ R.T
        Y = X
        for k in range(H - 1, -1, -1):  # map_0(map_1(... map_{h-1}(X)))
            Bk = ticks[k][1]
            Y = Ht[k] + A[k].T @ Y @ np.linalg.solve(np.eye(N) + Bk @ Bk.T @ Y, A[k])
        once = H_ + A_.T @ X @ np.linalg.solve(np.eye(N) + G_ @ X, A_)
        np.testing.assert_allclose(once, Y, rtol=1e-10, atol=1e-10 * np.abs(Y).max())
    assert np.array_equal(G_, G_.T) and np.array_equal(H_, H_.T)


def test_doubling_solves_the_lti_dare_and_refuses_an_unstabilizable_one():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((N, N)) / np.sqrt(N) * 1.3
    B = rng.standard_normal((N, 2))
    Q = np.diag(rng.uniform(0.5, 2.0, N))
    R = np.diag([1.0, 3.0])
    Xref = sla.solve_discrete_are(A, B, Q, R)
    Ak, G, Hk = A.copy(), B @ np.linalg.solve(R, B.T), Q.copy()
    G = 0.5 * (G + G.T)
    steps = kernels.doubling(Ak, G, Hk, 40)
    assert 0 < steps < 40
    np.testing.assert_allclose(Hk, Xref, rtol=1e-11, atol=1e-11 * np.abs(Xref).max())
    # an unstable mode that no input reaches: no stabilizing solution, A does not go to zero
    assert kernels.doubling(2.0 * np.eye(N), np.zeros((N, N)), np.eye(N), 40) == 0


def test_plain_residuals_evaluate_the_equation():
    rng = np.random.default_rng(4)
    A, B, C, D, m, p, ticks = _data(4)
    DD, DC, CC = _products(ticks, B)
    R0 = rng.standard_normal((H, N, N))
    X = R0 @ np.swapaxes(R0, 1, 2)
    F, Hs = np.full((H, MMAX, N), np.nan), np.full((H, MMAX, MMAX), np.nan)
    Acl, R, res = np.empty((H, N, N)), np.empty((H, N, N)), np.empty(H)
    assert kernels.plain_residuals(A, B, C, D, DD, DC, CC, m, p, X, F, Hs, Acl, R, res) == 0
    for k in range(H):
        Ak, Bk, Ck, Dk = ticks[k]
        Xn = X[(k + 1) % H]
        Fk, Hk, rhs = _ric(Ak, Bk, Ck, Dk, Xn)
        mk = m[k]
        np.testing.assert_allclose(F[k, :mk], Fk, rtol=1e-11, atol=1e-11 * max(np.abs(Fk).max(initial=0), 1))
        np.testing.assert_allclose(Hs[k, :mk, :mk], Hk, rtol=1e-13)
        np.testing.assert_allclose(Acl[k], Ak + Bk @ Fk, rtol=1e-11, atol=1e-11)
        Rk = rhs - X[k]
        np.testing.assert_allclose(R[k], Rk, rtol=1e-10, atol=1e-10 * np.abs(rhs).max())
        fro = np.linalg.norm
        scale = fro(X[k]) + fro(Ak.T @ Xn @ Ak) + fro(Ck.T @ Ck) + fro(Ak.T @ Xn @ Ak + Ck.T @ Ck - rhs)
        assert res[k] == pytest.approx(fro(Rk) / scale, rel=1e-6)


def test_plain_residuals_report_a_singular_tick():
    A, B, C, D, m, p, ticks = _data(5)
    DD, DC, CC = _products(ticks, B)
    DD[:] = 0.0  # H = B'XB with X = 0: singular at every tick with inputs
    F, Hs = np.zeros((H, MMAX, N)), np.zeros((H, MMAX, MMAX))
    Acl, R, res = np.empty((H, N, N)), np.empty((H, N, N)), np.empty(H)
    first = 1 + int(np.flatnonzero(m > 0)[0])
    assert kernels.plain_residuals(A, B, C, D, DD, DC, CC, m, p, np.zeros((H, N, N)), F, Hs, Acl, R, res) == first


def test_condense_removes_the_cross_term_and_copies_repeated_ticks():
    A, B, C, D, m, p, ticks = _data(6)
    rep = np.array([0, 1, 2, 3, 3], dtype=np.int64)  # tick 4 declared equal to tick 3: copied, not recomputed
    At, Bt, Ht = np.empty((H, N, N)), np.empty((H, N, MMAX)), np.empty((H, N, N))
    assert kernels.condense(A, B, C, D, m, p, rep, At, Bt, Ht) == 0
    for k in range(H):
        Ak, Bk, Ck, Dk = ticks[rep[k]]
        mk = Bk.shape[1]
        if mk:
            Dp = np.linalg.pinv(Dk)
            At_ref, G_ref = Ak - Bk @ Dp @ Ck, Bk @ np.linalg.solve(Dk.T @ Dk, Bk.T)
            H_ref = Ck.T @ (np.eye(Dk.shape[0]) - Dk @ Dp) @ Ck
        else:
            At_ref, G_ref, H_ref = Ak, np.zeros((N, N)), Ck.T @ Ck
        np.testing.assert_allclose(At[k], At_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(Bt[k, :, :mk] @ Bt[k, :, :mk].T, G_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(Ht[k], H_ref, rtol=1e-10, atol=1e-10)
        assert np.all(Bt[k, :, mk:] == 0.0)
        assert np.linalg.eigvalsh(0.5 * (Ht[k] + Ht[k].T)).min() >= -1e-12 * np.abs(Ht[k]).max()
    # a D with a zero column has no R1^{-1}: reported by tick
    k = int(np.flatnonzero(m > 0)[-1])
    D[k, :p[k], 0] = 0.0
    assert kernels.condense(A, B, C, D, m, p, np.arange(H, dtype=np.int64), At, Bt, Ht) == 1 + k


def test_lu_solve_is_gaussian_elimination_and_refuses_a_singular_matrix():
    rng = np.random.default_rng(7)
    W, R = rng.standard_normal((N, N)), rng.standard_normal((N, 4))
    ref = np.linalg.solve(W, R)
    Wc, Rc = W.copy(), R.copy()
    assert kernels._lu_solve(Wc, Rc, N, 4)
    np.testing.assert_allclose(Rc, ref, rtol=1e-11, atol=1e-12)
    W[:, 2] = W[:, 0]  # exactly singular after elimination? rank deficiency made exact with a zero row
    W[3] = 0.0
    assert not kernels._lu_solve(W.copy(), R.copy(), N, 4)


def test_monodromy_is_the_product_over_the_period():
    rng = np.random.default_rng(8)
    Acl = rng.standard_normal((H, N, N))
    Phi = np.empty((N, N))
    kernels.monodromy(Acl, Phi)
    ref = np.eye(N)
    for k in range(H):
        ref = Acl[k] @ ref
    np.testing.assert_allclose(Phi, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
