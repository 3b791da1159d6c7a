"""PeriodicSS: validation, lifting (Eq. 13), multipliers, PBH tests, H2 norm (Eq. 33), interconnections.

Every number is checked against a computation that does not share code with
the one under test: the lift against stepping the recursion by hand, the H2
norm against scipy's Stein solver on the lift and against impulse-response
energies, interconnections against simulating the connected parts.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from core.errors import InputError
from core.periodic.systems import (
    PeriodicSS,
    append,
    feedback,
    gramian,
    h2norm,
    is_detectable,
    is_stabilizable,
    lft,
    parallel,
    series,
)
from tests.support.references import lifted_h2


def rand_sys(rng, h=3, n=4, m=2, p=3, radius=0.9):
    A = rng.standard_normal((h, n, n))
    Phi = np.eye(n)
    for k in range(h):
        Phi = A[k] @ Phi
    A *= (radius / np.max(np.abs(np.linalg.eigvals(Phi)))) ** (1 / h)
    return PeriodicSS(A, rng.standard_normal((h, n, m)), rng.standard_normal((h, p, n)), rng.standard_normal((h, p, m)))


def step(sys, x, u, k):
    """One tick by hand, independent of PeriodicSS.simulate."""
    A, B, C, D = sys.A[k % sys.h], sys.B[k % sys.h], sys.C[k % sys.h], sys.D[k % sys.h]
    return A @ x + B @ u, C @ x + D @ u


# -- validation ---------------------------------------------------------------
def test_inconsistent_period_is_named():
    with pytest.raises(InputError, match="B has period 2 but A has period 3"):
        PeriodicSS(np.zeros((3, 2, 2)), np.zeros((2, 2, 1)), np.zeros((3, 1, 2)), np.zeros((3, 1, 1)))


def test_inconsistent_shape_is_named():
    with pytest.raises(InputError, match=r"C has shape \(1, 3\).*expected \(1, 2\)"):
        PeriodicSS(np.zeros((2, 2, 2)), np.zeros((2, 2, 1)), np.zeros((2, 1, 3)), np.zeros((2, 1, 1)))


def test_shape_changing_within_the_period_names_the_tick():
    with pytest.raises(InputError, match="B at tick 1 has shape"):
        PeriodicSS([np.eye(2)] * 2, [np.ones((2, 1)), np.ones((2, 2))], [np.ones((1, 2))] * 2, [np.ones((1, 1))] * 2)


def test_nan_names_matrix_and_tick():
    A = np.zeros((3, 2, 2))
    A[2, 1, 0] = np.nan
    with pytest.raises(InputError, match="A at tick 2 holds a non-finite value"):
        PeriodicSS(A, np.zeros((3, 2, 1)), np.zeros((3, 1, 2)), np.zeros((3, 1, 1)))


def test_zero_period_is_refused():
    with pytest.raises(InputError, match="h must be at least 1"):
        PeriodicSS([], [], [], [])
    with pytest.raises(InputError, match="h = 0"):
        PeriodicSS(np.zeros((0, 2, 2)), np.zeros((0, 2, 1)), np.zeros((0, 1, 2)), np.zeros((0, 1, 1)))


def test_plain_matrices_give_h_equal_one():
    s = PeriodicSS(np.eye(2) * 0.5, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    assert (s.h, s.n, s.ninputs, s.noutputs) == (1, 2, 1, 1)


# -- lifting ---------------------------------------------------------------------
@pytest.mark.parametrize("phase", [0, 1, 2, 4])
def test_lift_matches_stepping_the_recursion(phase):
    rng = np.random.default_rng(10 + phase)
    sys = rand_sys(rng, h=3, n=4, m=2, p=3, radius=1.3)
    Abar, Bbar, Cbar, Dbar = sys.lift(phase)
    x0 = rng.standard_normal(4)
    u = rng.standard_normal((3, 2))
    x, ys = x0, []
    for i in range(3):
        x, y = step(sys, x, u[i], phase + i)
        ys.append(y)
    np.testing.assert_allclose(Abar @ x0 + Bbar @ u.ravel(), x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(Cbar @ x0 + Dbar @ u.ravel(), np.concatenate(ys), rtol=1e-12, atol=1e-12)


def test_multipliers_do_not_depend_on_the_phase():
    sys = rand_sys(np.random.default_rng(3), h=4, n=5, radius=1.1)
    ref = np.sort_complex(sys.multipliers())
    for j in range(1, 4):
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(sys.lift(j)[0])), ref, rtol=1e-10, atol=1e-12)
    assert np.isclose(np.max(np.abs(ref)), 1.1)
    assert not sys.is_stable()
    assert rand_sys(np.random.default_rng(3), radius=0.9).is_stable()


def test_simulate_matches_hand_stepping():
    rng = np.random.default_rng(4)
    sys = rand_sys(rng, h=3)
    u = rng.standard_normal((7, 2))
    x0 = rng.standard_normal(4)
    xs, ys = sys.simulate(u, x0, k0=1)
    x = x0
    for i in range(7):
        x, y = step(sys, x, u[i], 1 + i)
        np.testing.assert_allclose(ys[i], y, rtol=1e-13)
    np.testing.assert_allclose(xs[-1], x, rtol=1e-13)


# -- structural properties ------------------------------------------------------------
def test_pbh_detects_an_uncontrollable_unstable_multiplier():
    # state 0 is unstable over the period and no input ever reaches it
    A = np.array([[[1.5, 0.0], [0.3, 0.5]], [[1.0, 0.0], [0.2, 0.4]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0]]])
    C = np.array([[[1.0, 1.0]], [[0.0, 1.0]]])
    sys = PeriodicSS(A, B, C, np.zeros((2, 1, 1)))
    assert not is_stabilizable(sys)
    assert is_detectable(sys)
    # the same mode, stable (0.5 * 1.0): stabilizable after all
    A2 = A.copy()
    A2[0, 0, 0] = 0.5
    assert is_stabilizable(PeriodicSS(A2, B, C, np.zeros((2, 1, 1))))


def test_pbh_detects_an_unobservable_unstable_multiplier():
    A = np.array([[[1.2, 0.0], [0.0, 0.5]]] * 2)
    C = np.array([[[0.0, 1.0]], [[0.0, 2.0]]])  # never sees state 0
    sys = PeriodicSS(A, np.ones((2, 2, 1)), C, np.zeros((2, 1, 1)))
    assert not is_detectable(sys)
    C2 = C.copy()
    C2[1, 0, 0] = 1.0  # sees it at tick 1 only: detectable through the period
    assert is_detectable(PeriodicSS(A, np.ones((2, 2, 1)), C2, np.zeros((2, 1, 1))))


# -- H2 norm --------------------------------------------------------------------------
def impulse_h2(sys, N=4000):
    """(1/h) sum over impulse times j and inputs i of the output energy, by simulation."""
    total = 0.0
    for j in range(sys.h):
        for i in range(sys.ninputs):
            x = np.zeros(sys.n)
            e = np.zeros(sys.ninputs)
            e[i] = 1.0
            x, y = step(sys, x, e, j)
            total += y @ y
            for k in range(j + 1, j + N):
                x, y = step(sys, x, np.zeros(sys.ninputs), k)
                total += y @ y
            assert np.linalg.norm(x) < 1e-12  # the tail is negligible
    return np.sqrt(total / sys.h)


@pytest.mark.parametrize("seed,h", [(0, 1), (1, 2), (2, 5)])
def test_h2norm_three_ways(seed, h):
    sys = rand_sys(np.random.default_rng(seed), h=h, n=4, m=2, p=3, radius=0.8)
    ours = h2norm(sys)
    assert ours == pytest.approx(lifted_h2(sys), rel=1e-8)
    assert ours == pytest.approx(impulse_h2(sys), rel=1e-8)


def test_h2norm_h1_is_the_lti_norm():
    rng = np.random.default_rng(7)
    s = rand_sys(rng, h=1)
    A, B, C, D = (M[0] for M in (s.A, s.B, s.C, s.D))
    P = sla.solve_discrete_lyapunov(A, B @ B.T)
    assert h2norm(s) == pytest.approx(np.sqrt(np.trace(C @ P @ C.T + D @ D.T)), rel=1e-10)
    # describing the same LTI system with period 4 changes nothing (Eq. 33 averages)
    assert h2norm(s.repeat(4)) == pytest.approx(h2norm(s), rel=1e-10)


def test_gramian_satisfies_the_periodic_lyapunov_equation():
    sys = rand_sys(np.random.default_rng(8), h=4, n=5, radius=0.97)
    P = gramian(sys)
    for k in range(4):
        rhs = sys.A[k] @ P[k] @ sys.A[k].T + sys.B[k] @ sys.B[k].T
        np.testing.assert_allclose(P[(k + 1) % 4], rhs, rtol=1e-10, atol=1e-10)


def test_h2norm_of_an_unstable_system_is_refused():
    with pytest.raises(InputError, match="not stable"):
        h2norm(rand_sys(np.random.default_rng(9), radius=1.01))


# -- interconnections --------------------------------------------------------------------
def test_series_and_parallel_match_simulation_with_different_periods():
    rng = np.random.default_rng(11)
    G1 = rand_sys(rng, h=2, n=3, m=2, p=2)
    G2 = rand_sys(rng, h=3, n=2, m=2, p=1)
    S = series(G1, G2)
    assert S.h == 6
    u = rng.standard_normal((12, 2))
    _, y1 = G1.simulate(u)
    _, y2 = G2.simulate(y1)
    np.testing.assert_allclose(S.simulate(u)[1], y2, rtol=1e-12, atol=1e-12)

    G3 = rand_sys(rng, h=3, n=2, m=2, p=2)
    Par = parallel(G1, G3)
    np.testing.assert_allclose(Par.simulate(u)[1], G1.simulate(u)[1] + G3.simulate(u)[1], rtol=1e-12, atol=1e-12)
    App = append(G1, G3)
    u2 = rng.standard_normal((12, 4))
    np.testing.assert_allclose(
        App.simulate(u2)[1], np.hstack([G1.simulate(u2[:, :2])[1], G3.simulate(u2[:, 2:])[1]]), rtol=1e-12, atol=1e-12
    )


def test_feedback_matches_a_simulated_loop():
    rng = np.random.default_rng(12)
    G = rand_sys(rng, h=2, n=3, m=2, p=2, radius=0.8)
    K = PeriodicSS(0.1 * rng.standard_normal((2, 2, 2)), rng.standard_normal((2, 2, 2)), rng.standard_normal((2, 2, 2)),
                   0.2 * rng.standard_normal((2, 2, 2)))
    T = feedback(G, K, sign=-1)
    r = rng.standard_normal((8, 2))
    xg, xk, ys = np.zeros(3), np.zeros(2), []
    for k in range(8):
        Ag, Bg, Cg, Dg = G.at(k)
        Ak, Bk, Ck, Dk = K.at(k)
        # u = r - (Ck xk + Dk y), y = Cg xg + Dg u: solve the algebraic loop
        u = np.linalg.solve(np.eye(2) + Dk @ Dg, r[k] - Ck @ xk - Dk @ Cg @ xg)
        y = Cg @ xg + Dg @ u
        ys.append(y)
        xg, xk = Ag @ xg + Bg @ u, Ak @ xk + Bk @ y
    np.testing.assert_allclose(T.simulate(r)[1], np.array(ys), rtol=1e-11, atol=1e-11)


def test_lft_matches_a_simulated_loop():
    rng = np.random.default_rng(13)
    h, nw, nu, nz, ny = 3, 2, 1, 2, 2
    P = rand_sys(rng, h=h, n=3, m=nw + nu, p=nz + ny, radius=0.9)
    K = rand_sys(rng, h=1, n=2, m=ny, p=nu, radius=0.5)
    T = lft(P, K, ny, nu)
    w = rng.standard_normal((9, nw))
    x, xk, zs = np.zeros(3), np.zeros(2), []
    for k in range(9):
        A, B, C, D = P.at(k)
        Ak, Bk, Ck, Dk = K.at(k)
        D22 = D[nz:, nw:]
        # y = C2 x + D21 w + D22 u, u = Ck xk + Dk y
        y = np.linalg.solve(np.eye(ny) - D22 @ Dk, C[nz:] @ x + D[nz:, :nw] @ w[k] + D22 @ Ck @ xk)
        u = Ck @ xk + Dk @ y
        zs.append(C[:nz] @ x + D[:nz] @ np.concatenate([w[k], u]))
        x, xk = A @ x + B @ np.concatenate([w[k], u]), Ak @ xk + Bk @ y
    np.testing.assert_allclose(T.simulate(w)[1], np.array(zs), rtol=1e-11, atol=1e-11)


def test_interconnection_size_errors_are_named():
    rng = np.random.default_rng(14)
    with pytest.raises(InputError, match="G1 has 3 outputs but G2 has 2 inputs"):
        series(rand_sys(rng, p=3), rand_sys(rng, m=2))
    with pytest.raises(InputError, match="K must map"):
        lft(rand_sys(rng, m=3, p=3), rand_sys(rng, m=2, p=2), 1, 1)


def test_the_system_owns_a_copy_and_refuses_complex_data():
    A = 0.5 * np.eye(2)
    s = PeriodicSS(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    A[0, 0] = 9.0
    assert s.A[0, 0, 0] == 0.5 and A.flags.writeable
    with pytest.raises(InputError, match="complex"):
        PeriodicSS(A.astype(complex), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
