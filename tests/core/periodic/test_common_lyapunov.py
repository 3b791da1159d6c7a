"""core.periodic.common_lyapunov: the structure-exploiting barrier method for common Lyapunov certificates.

Independent checks:
- the barrier's gradient and Hessian (the symmetric Kronecker assembly)
  against central finite differences of the barrier itself;
- the svec symmetric Kronecker sum against its definition, tr(A K B K');
- a found certificate, re-checked here by generalized eigenvalues (scipy),
  per tick and for the monodromy matrices;
- the decisions against Clarabel through cvxpy: the per-tick certificate's
  rate against core.periodic.lmi.certify_family, and the lifted certificate's
  feasibility at a rate just above and just below the reported one against
  a cvxpy monodromy SDP written here;
- a proof of infeasibility against a cvxpy feasibility problem over the same
  scale range.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg as sla

from core.errors import InputError
from core.periodic import common_lyapunov as cl
from core.periodic.lmi import certify_family
from core.periodic.systems import PeriodicSS


def _family(seed, count=4, spread=0.02, h=3, n=5):
    """A stable random periodic system and count - 1 copies with entries perturbed by ``spread``."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((h, n, n)) / np.sqrt(n)
    A *= 0.8 / cl.contraction(cl.block_transitions(A[None], 1), np.eye(n)[None], h)  # monodromy norm 0.8^h
    B, C, D = np.ones((h, n, 1)), np.ones((h, 1, n)), np.zeros((h, 1, 1))
    return [PeriodicSS(A * (1 + spread * rng.standard_normal(A.shape)) if i else A, B, C, D) for i in range(count)]


def _constant(*mats):
    return [PeriodicSS.constant(M, np.ones((M.shape[0], 1)), np.ones((1, M.shape[0])), np.zeros((1, 1))) for M in mats]


def _rate_by_scipy(A, X, blocks):
    """max over systems and blocks of the generalized eigenvalues of (M' X_{j+1} M, X_j), to the 1/(2s)."""
    N, h, n, _ = A.shape
    s = h // blocks
    worst = 0.0
    for i in range(N):
        for j in range(blocks):
            M = np.linalg.multi_dot([A[i, k] for k in reversed(range(j * s, (j + 1) * s))] + [np.eye(n)])
            worst = max(worst, sla.eigh(M.T @ X[(j + 1) % blocks] @ M, X[j], eigvals_only=True)[-1])
    return worst ** (0.5 / s)


@pytest.mark.parametrize("J", [1, 2, 3])
def test_barrier_derivatives_match_finite_differences(J):
    rng = np.random.default_rng(J)
    N, n, c, t, tau, kappa = 3, 3, 0.9, -5.0, 2.0, 10.0
    Mt = 0.4 * rng.standard_normal((N, J, n, n))
    X = np.stack([3 * np.eye(n) + 0.1 * (lambda a: a + a.T)(rng.standard_normal((n, n))) for _ in range(J)])
    idx, eye = cl._svec_index(n), np.eye(n)

    def phi(X, t):
        G = cl._cones(Mt, X, c, t).reshape(-1, n, n)
        return -tau * t - sum(np.linalg.slogdet(S)[1].sum() for S in (G, X - eye, kappa * eye - X))

    def system(X, t):
        W = np.linalg.inv(cl._cones(Mt, X, c, t))
        return cl._newton_system(Mt, W, np.linalg.inv(X - eye), np.linalg.inv(kappa * eye - X), c, tau, idx)

    H, g = system(X, t)
    dim, e = g.size, 1e-5
    g_fd, H_fd = np.zeros(dim), np.zeros((dim, dim))
    for p in range(dim):
        z = np.zeros(dim)
        z[p] = e
        plus = (X + cl._smat_blocks(z[:-1], J, n, idx), t + z[-1])
        minus = (X - cl._smat_blocks(z[:-1], J, n, idx), t - z[-1])
        g_fd[p] = (phi(*plus) - phi(*minus)) / (2 * e)
        H_fd[:, p] = (system(*plus)[1] - system(*minus)[1]) / (2 * e)
    assert np.abs(g - g_fd).max() <= 1e-7 * np.abs(g).max()
    assert np.abs(H - H_fd).max() <= 1e-7 * np.abs(H).max()
    assert np.abs(H - H.T).max() <= 1e-14 * np.abs(H).max()


@pytest.mark.parametrize("J", [1, 2, 3, 4, 7])
@pytest.mark.parametrize("spread", [0.0, 8.0])
def test_block_cyclic_newton_solve_equals_the_dense_solve(J, spread, monkeypatch):
    rng = np.random.default_rng(J)
    m = 6

    def spd():  # eigenvalues spread over 10^spread
        Q = np.linalg.qr(rng.standard_normal((m, m)))[0]
        return (Q * np.logspace(0, spread, m)) @ Q.T + 3 * m * np.eye(m)

    D = np.stack([spd() for _ in range(J)])
    E = 0.3 * rng.standard_normal((J, m, m)) if J > 1 else np.zeros((1, m, m))  # J = 1: folded into D
    col, htt = 0.2 * rng.standard_normal(J * m), 10.0
    H = cl._dense(D, E, col, htt)
    r = rng.standard_normal(J * m + 1)
    want = np.linalg.solve(H, r)
    monkeypatch.setattr(cl, "MAX_DENSE", 0)  # force the block route
    got = cl._newton_step(D, E, col, htt, r)
    assert np.abs(H @ got - r).max() <= 1e-12 * np.abs(H).max() * np.abs(got).max()  # backward error
    if spread == 0:
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


@pytest.mark.parametrize("J", [2, 4])
def test_block_route_and_dense_route_reach_the_same_certificate(J, monkeypatch):
    fam = _family(15, h=4)
    dense = cl.common_certificate(fam, blocks=J, tol=1e-3)
    monkeypatch.setattr(cl, "MAX_DENSE", 0)
    blocks = cl.common_certificate(fam, blocks=J, tol=1e-3)
    assert dense.found and blocks.found
    assert blocks.rho == pytest.approx(dense.rho, rel=1e-8)
    assert [r.solvable for r in blocks.solves] == [r.solvable for r in dense.solves]


def test_symmetric_kronecker_sum_is_the_trace_form():
    rng = np.random.default_rng(4)
    n, N = 4, 3
    K = rng.standard_normal((N, n, n))
    w = np.array([1.0, -0.5, 2.0])
    idx = cl._svec_index(n)
    S = cl._skron(K, w, idx)
    for _ in range(5):
        A = (lambda a: a + a.T)(rng.standard_normal((n, n)))
        B = (lambda a: a + a.T)(rng.standard_normal((n, n)))
        want = sum(wi * np.trace(A @ Ki @ B @ Ki.T) for wi, Ki in zip(w, K))
        assert cl._svec(A, idx) @ S @ cl._svec(B, idx) == pytest.approx(want, rel=1e-12)


def test_block_transitions_are_the_products_over_each_block():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((2, 6, 3, 3))
    M = cl.block_transitions(A, 2)
    assert np.allclose(M[1, 0], A[1, 2] @ A[1, 1] @ A[1, 0], rtol=1e-14)
    assert np.allclose(M[0, 1], A[0, 5] @ A[0, 4] @ A[0, 3], rtol=1e-14)
    with pytest.raises(InputError, match="J = 4 must divide the period h = 6"):
        cl.block_transitions(A, 4)


def test_per_tick_certificate_agrees_with_clarabel_and_checks_out():
    fam = _family(15)
    A = np.stack([s.A for s in fam])
    h = fam[0].h
    ours = cl.common_certificate(fam, blocks=h, tol=1e-4)
    ref = certify_family(fam, tol=1e-4)
    assert ours.found and ref.found
    assert ours.rho == pytest.approx(ref.rho, abs=2e-4)
    assert _rate_by_scipy(A, ours.P, h) == pytest.approx(ours.rho, rel=1e-9)
    assert ours.lower_bound <= ours.rho < 1
    # the bracket is proven on both sides: infeasibility (multipliers) just below the rate found,
    # re-checked by Clarabel over the same scale range
    assert ours.excluded_below is not None and ours.rho - ours.excluded_below <= 2e-4
    M, Y = cl.block_transitions(A, h), ours.solves[0].Y
    assert _clarabel_status(M, (ours.excluded_below * (1 - 1e-3)) ** 2, Y, ours.kappa) == "infeasible"
    # a per-tick certificate is also a lifted one (chaining the inequalities over the period)
    assert _rate_by_scipy(A, ours.P[:1], 1) <= ours.rho * (1 + 1e-9)


def test_without_bisection_the_first_certificate_is_reported_and_checks_out():
    fam = _family(15)
    A = np.stack([s.A for s in fam])
    h = fam[0].h
    first = cl.common_certificate(fam, blocks=h, bisect=False)
    full = cl.common_certificate(fam, blocks=h, tol=1e-4)
    assert first.found and len(first.solves) == 1 and "not bisected" in first.message
    assert first.excluded_below is None
    assert _rate_by_scipy(A, first.P, h) == pytest.approx(first.rho, rel=1e-9)
    assert full.rho <= first.rho < 1


def _clarabel_status(M, c, Y, kappa):
    """Clarabel on (1) over the scale range: X_j with Y_j <= X_j <= kappa Y_j and c X_j - M_ij' X_{j+1} M_ij >= 0.

    M: (N, J, n, n). Returns cvxpy's status: "optimal" (a solution exists) or "infeasible".
    The inequalities on M are strict by 1e-7 tr(Y)/n, so that a boundary case does not count as a solution.
    """
    N, J, n, _ = M.shape
    X = [cp.Variable((n, n), symmetric=True) for _ in range(J)]
    eps = 1e-7 * np.trace(Y[0]) / n
    cons = [X[j] >> Y[j] for j in range(J)] + [kappa * Y[j] - X[j] >> 0 for j in range(J)]
    cons += [c * X[j] - M[i, j].T @ X[(j + 1) % J] @ M[i, j] >> eps * np.eye(n) for i in range(N) for j in range(J)]
    prob = cp.Problem(cp.Minimize(0), cons)
    prob.solve(solver=cp.CLARABEL)
    return prob.status


def test_lifted_certificate_decisions_agree_with_clarabel():
    fam = _family(15)
    A = np.stack([s.A for s in fam])
    h = fam[0].h
    cert = cl.common_certificate(fam, blocks=1, tol=1e-4)
    assert cert.found and cert.blocks == 1 and "lifted" in cert.message
    assert _rate_by_scipy(A, cert.P, 1) == pytest.approx(cert.rho, rel=1e-9)
    M, Y = cl.block_transitions(A, 1), cert.solves[0].Y
    assert _clarabel_status(M, (cert.rho * (1 + 2e-3)) ** (2 * h), Y, cert.kappa) == "optimal"
    assert cert.excluded_below is not None
    assert _clarabel_status(M, (cert.excluded_below * (1 - 1e-3)) ** (2 * h), Y, cert.kappa) == "infeasible"


def test_a_family_with_no_common_certificate_gets_a_checked_proof():
    # each member is stable (multipliers 0.1) but A1 A2 has spectral radius > 1, so no common X exists
    A1 = np.array([[0.1, 3.0], [0.0, 0.1]])
    fam = _constant(A1, A1.T)
    cert = cl.common_certificate(fam, blocks=1)
    assert not cert.found and cert.P is None and cert.rho is None
    assert "no common" in cert.message and "multipliers prove" in cert.message and "stable" in cert.message
    proof = cert.solves[0]
    assert proof.solvable is False and proof.bound < 0
    M = cl.block_transitions(np.stack([s.A for s in fam]), 1)
    assert _clarabel_status(M, 1.0, proof.Y, proof.kappa) == "infeasible"


def test_an_unstable_member_is_named_and_bad_input_is_refused():
    cert = cl.common_certificate(_constant(np.diag([0.5, 0.9]), np.diag([0.5, 1.2])))
    assert not cert.found and "system 1" in cert.message and "1.2" in cert.message
    fam = _family(15)
    with pytest.raises(InputError, match="blocks = 2 must divide the period h = 3"):
        cl.common_certificate(fam, blocks=2)
    with pytest.raises(InputError, match="empty"):
        cl.common_certificate([])
    with pytest.raises(InputError, match="system 1 has n = 3"):
        cl.common_certificate(_constant(0.5 * np.eye(2), 0.5 * np.eye(3)))
    with pytest.raises(InputError, match="unknowns"):
        cl.phase1(np.zeros((1, 40, 50, 50)), 0.9, 1)
