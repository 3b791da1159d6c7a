"""Periodic Riccati solutions and h2syn, against independent computations.

- each X_k and Y_k against scipy's DARE of the lifted problem at phase k
  (the naive route: a different algorithm on different data);
- h = 1 against the textbook LTI H2 controller (core/periodic/lti_h2.py, straight
  from scipy.linalg.solve_discrete_are, no periodic machinery; its formulas
  are checked independently by the local-optimality test and tests/core/periodic/test_lmi.py);
- local optimality: random perturbations of the controller never lower the
  closed-loop norm; the norm against the lifted closed loop (scipy Stein).
"""

import numpy as np
import pytest
import scipy.linalg as sla

from core.errors import InputError, SynthesisError
from core.periodic.h2 import h2syn, partition
from core.periodic.lti_h2 import lti_h2_controller
from core.periodic.random_plants import paper_sized_plant, random_h2_plant
from core.periodic.riccati import lifted_control_dare, solve_control_riccati, solve_filter_riccati
from core.periodic.systems import PeriodicSS, h2norm, lft
from tests.support.references import lifted_h2


def multirate_plant(seed, h=3, n=4, nw=4, nu=2, nz=3, ny=3):
    rng = np.random.default_rng(seed)
    sampled = np.ones((h, ny))
    sampled[1:, 0] = 0  # channel 0 only at k = 0
    if h > 2:
        sampled[::2, 2] = 0  # channel 2 at odd ticks only
    return random_h2_plant(rng, h, n, nw, nu, nz, ny, sampled=sampled, radius=1.2), ny, nu


def lifted_filter_dare(P, nmeas, ncon, phase):
    """Y at ``phase`` from scipy's DARE on the lift of (A, B1, C2, D21), zero rows dropped."""
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    sub = PeriodicSS(P.A, P.B[:, :, :nw], P.C[:, nz:], P.D[:, nz:, :nw]).shift(phase)
    Abar, Bbar, Cbar, Dbar = sub.lift(0)
    keep = np.any(np.hstack([Cbar, Dbar]) != 0, axis=1)
    Cbar, Dbar = Cbar[keep], Dbar[keep]
    return sla.solve_discrete_are(Abar.T, Cbar.T, Bbar @ Bbar.T, Dbar @ Dbar.T, s=Bbar @ Dbar.T)


# -- Riccati -----------------------------------------------------------------------
@pytest.mark.parametrize("seed,h", [(0, 2), (1, 3), (2, 5)])
def test_every_tick_matches_the_lifted_dare_at_that_phase(seed, h):
    P, ny, nu = multirate_plant(seed, h=h)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, ny, nu)
    ctrl = solve_control_riccati(A, B2, C1, D12)
    s = [np.any(np.hstack([C2[k], D21[k]]) != 0, axis=1) for k in range(h)]
    filt = solve_filter_riccati(A, B1, [C2[k][s[k]] for k in range(h)], [D21[k][s[k]] for k in range(h)])
    for k in range(h):
        Xk = lifted_control_dare(A, B2, C1, D12, phase=k)
        np.testing.assert_allclose(ctrl.X[k], Xk, rtol=1e-8, atol=1e-8 * np.abs(Xk).max())
        Yk = lifted_filter_dare(P, ny, nu, k)
        np.testing.assert_allclose(filt.Y[k], Yk, rtol=1e-8, atol=1e-8 * np.abs(Yk).max())
    assert ctrl.residual < 1e-10 and filt.residual < 1e-10


def test_solution_satisfies_the_plain_recursion_and_is_stabilizing():
    P, ny, nu = multirate_plant(5, h=4)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, ny, nu)
    ctrl = solve_control_riccati(A, B2, C1, D12)
    for k in range(4):
        X1 = ctrl.X[(k + 1) % 4]
        G = A[k].T @ X1 @ B2[k] + C1[k].T @ D12[k]
        rhs = A[k].T @ X1 @ A[k] + C1[k].T @ C1[k] - G @ np.linalg.solve(D12[k].T @ D12[k] + B2[k].T @ X1 @ B2[k], G.T)
        np.testing.assert_allclose(ctrl.X[k], rhs, rtol=1e-9, atol=1e-9 * np.abs(rhs).max())
    Phi = np.eye(4)
    for k in range(4):
        Phi = (A[k] + B2[k] @ ctrl.F[k]) @ Phi
    assert np.max(np.abs(np.linalg.eigvals(Phi))) < 1


def test_slow_closed_loop_converges():
    # a near-integrator with a tiny state weight: the optimal closed loop is slow (multiplier ~ 0.99)
    A = np.array([[[1.0, 0.02], [0.0, 1.0]]])
    B = np.array([[[0.0], [0.02]]])
    C = np.array([[[1e-2, 0.0], [0.0, 0.0]]])
    D = np.array([[[0.0], [1.0]]])
    ctrl = solve_control_riccati(A, B, C, D)
    X = sla.solve_discrete_are(A[0], B[0], C[0].T @ C[0], D[0].T @ D[0])
    np.testing.assert_allclose(ctrl.X[0], X, rtol=1e-9)
    assert 0.98 < ctrl.closed_loop_radius < 1


def test_unstabilizable_is_named():
    A = np.array([[[1.5, 0.0], [0.0, 0.5]]] * 2)
    B = np.array([[[0.0], [1.0]]] * 2)
    C = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]] * 2)
    D = np.array([[[0.0], [0.0], [1.0]]] * 2)
    with pytest.raises(SynthesisError, match=r"not stabilizable: multiplier 2\.25") as exc:
        solve_control_riccati(A, B, C, D)
    assert exc.value.condition == "stabilizable"


def test_singular_input_weight_is_named():
    A = np.array([[[0.5]], [[0.5]]])
    B = np.array([[[1.0]], [[1.0]]])
    D = np.array([[[1.0]], [[0.0]]])
    with pytest.raises(SynthesisError, match="singular at tick 1") as exc:
        solve_control_riccati(A, B, np.ones((2, 1, 1)), D)
    assert exc.value.condition == "input weight full rank"


def test_unit_circle_mode_unseen_by_the_cost_is_named():
    # a marginally stable oscillator the cost does not see: no stabilizing solution exists
    th = 0.3
    A = np.array([[[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]])
    B = np.array([[[0.0], [1.0]]])
    C = np.zeros((1, 1, 2))
    D = np.ones((1, 1, 1))
    with pytest.raises(SynthesisError, match="no stabilizing solution") as exc:
        solve_control_riccati(A, B, C, D)
    assert exc.value.condition == "unit-circle zero"


# -- h2syn ---------------------------------------------------------------------------
def test_h_equal_one_equals_the_lti_solution():
    rng = np.random.default_rng(21)
    P = random_h2_plant(rng, 1, n=5, nw=4, nu=2, nz=4, ny=3)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (M[0] for M in partition(P, 3, 2))
    AK, BK, CK, DK = lti_h2_controller(A, B1, B2, C1, C2, D12, D21)
    res = h2syn(P, 3, 2)
    K = res.controller
    for ours, ref in ((K.A[0], AK), (K.B[0], BK), (K.C[0], CK), (K.D[0], DK)):
        np.testing.assert_allclose(ours, ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max())
    # closed loop by hand: x+ = A x + B1 w + B2 u, u = CK xk + DK y, y = C2 x + D21 w
    Acl = np.block([[A + B2 @ DK @ C2, B2 @ CK], [BK @ C2, AK]])
    Bcl = np.vstack([B1 + B2 @ DK @ D21, BK @ D21])
    Ccl = np.hstack([C1 + D12 @ DK @ C2, D12 @ CK])
    Dcl = D12 @ DK @ D21
    Pg = sla.solve_discrete_lyapunov(Acl, Bcl @ Bcl.T)
    ref_norm = np.sqrt(np.trace(Ccl @ Pg @ Ccl.T + Dcl @ Dcl.T))
    assert res.norm == pytest.approx(ref_norm, rel=1e-8)


@pytest.mark.parametrize("seed,h", [(31, 2), (32, 3), (33, 4)])
def test_multirate_design_is_stable_locally_optimal_and_its_norm_is_the_lifted_h2(seed, h):
    P, ny, nu = multirate_plant(seed, h=h)
    res = h2syn(P, ny, nu)
    assert res.closed_loop.spectral_radius() < 1
    assert res.norm == pytest.approx(lifted_h2(res.closed_loop), rel=1e-8)
    rng = np.random.default_rng(seed + 100)
    K = res.controller
    stable = 0
    for _ in range(50):
        eps = 1e-3 * rng.standard_normal(4)
        K2 = PeriodicSS(*(M + e * np.abs(M).max() * rng.standard_normal(M.shape) for M, e in zip((K.A, K.B, K.C, K.D), eps)))
        cl2 = lft(P, K2, ny, nu)
        if cl2.is_stable():
            stable += 1
            assert h2norm(cl2) >= res.norm * (1 - 1e-12)
    assert stable >= 45  # the perturbations are small: nearly all keep the loop stable and were compared


def test_unsampled_channels_get_zero_gain_columns():
    P, ny, nu = multirate_plant(41, h=3)
    res = h2syn(P, ny, nu)
    for k in range(1, 3):
        assert not res.sampled[k, 0]
        assert np.all(res.controller.B[k][:, 0] == 0) and np.all(res.controller.D[k][:, 0] == 0)
    assert np.any(res.controller.B[0][:, 0] != 0)


def test_paper_sized_plant_synthesizes():
    P = paper_sized_plant(np.random.default_rng(0))
    res = h2syn(P, 16, 4)
    assert res.controller.n == 28 and res.controller.h == 20
    assert res.closed_loop.spectral_radius() < 1
    assert res.control.residual < 1e-9 and res.filter.residual < 1e-9
    assert res.norm == pytest.approx(lifted_h2(res.closed_loop), rel=1e-8)


# -- h2syn errors ------------------------------------------------------------------------
def plant_with_an_isolated_unstable_mode(seed):
    """A multi-rate plant whose state 0 is decoupled, with multiplier 1.3^2 per period."""
    P, ny, nu = multirate_plant(seed, h=2)
    A = P.A.copy()
    A[:, 0, :] = 0
    A[:, :, 0] = 0
    A[:, 0, 0] = 1.3
    return P, A, ny, nu


def test_not_stabilizable_plant_is_named():
    P, A, ny, nu = plant_with_an_isolated_unstable_mode(51)
    B = P.B.copy()
    B[:, 0, :] = 0  # nothing reaches state 0
    with pytest.raises(SynthesisError, match=r"\(A, B2\) is not stabilizable") as exc:
        h2syn(PeriodicSS(A, B, P.C, P.D), ny, nu)
    assert exc.value.condition == "stabilizable"


def test_not_detectable_plant_is_named():
    P, A, ny, nu = plant_with_an_isolated_unstable_mode(52)
    C = P.C.copy()
    C[:, 3:, 0] = 0  # no measurement sees state 0
    with pytest.raises(SynthesisError, match=r"\(C2, A\) is not detectable") as exc:
        h2syn(PeriodicSS(A, P.B, C, P.D), ny, nu)
    assert exc.value.condition == "detectable"


def test_feedthroughs_and_sizes_are_refused():
    P, ny, nu = multirate_plant(53, h=2)
    D = P.D.copy()
    D[1, 0, 0] = 0.5
    with pytest.raises(InputError, match="requires D11 = 0, but D11 at tick 1"):
        h2syn(PeriodicSS(P.A, P.B, P.C, D), ny, nu)
    D = P.D.copy()
    D[0, -1, -1] = 0.5
    with pytest.raises(InputError, match="requires D22 = 0"):
        h2syn(PeriodicSS(P.A, P.B, P.C, D), ny, nu)
    with pytest.raises(InputError, match="nmeas = 6 is out of range"):
        h2syn(P, 6, nu)
    with pytest.raises(InputError, match="ncon = 0 is out of range"):
        h2syn(P, ny, 0)
    with pytest.raises(InputError, match="must be a PeriodicSS"):
        h2syn(np.eye(3), 1, 1)


def test_weakly_actuated_or_heavily_weighted_plants_are_not_called_unstabilizable():
    # the stabilizability test must not depend on the weights (PBH on the lifted pair itself)
    A, C = np.array([[[2.0]]]), np.array([[[1.0], [0.0]]])
    for B, D in ((1e-5, 1.0), (1.0, 1e5)):
        res = solve_control_riccati(A, np.array([[[B]]]), C, np.array([[[0.0], [D]]]))
        # scalar DARE X = 4X - 4X^2 b^2/(d^2 + b^2 X) + 1 in closed form: y = rho X solves
        # y^2 - (3 + rho) y - rho = 0 with rho = b^2/d^2 (scipy's DARE loses 2e-6 here)
        rho = B * B / (D * D)
        y = ((3 + rho) + np.sqrt((3 + rho) ** 2 + 4 * rho)) / 2
        assert res.X[0, 0, 0] == pytest.approx(y / rho, rel=1e-12)
    # the filter likewise with a weak measurement
    filt = solve_filter_riccati(A, np.array([[[1.0, 0.0]]]), [np.array([[1e-5]])], [np.array([[0.0, 1.0]])])
    assert filt.closed_loop_radius < 1


def test_riccati_inputs_are_checked():
    A = np.array([[[0.5]]])
    with pytest.raises(InputError, match="D at tick 0 holds a non-finite value"):
        solve_control_riccati(A, np.ones((1, 1, 1)), np.ones((1, 1, 1)), np.full((1, 1, 1), np.nan))
    with pytest.raises(InputError, match="B has period 2 but A has period 1"):
        solve_control_riccati(A, np.ones((2, 1)), np.ones((1, 1, 1)), np.ones((1, 1, 1)))


def test_non_integer_sizes_are_named():
    P, ny, nu = multirate_plant(54, h=2)
    with pytest.raises(InputError, match="nmeas = 2.0 must be an integer"):
        h2syn(P, 2.0, nu)
    with pytest.raises(InputError, match="ncon = '2' must be an integer"):
        h2syn(P, ny, "2")


def test_a_condensed_tick_that_is_not_positive_definite_takes_the_fallback_not_a_raw_error():
    """The benchmark's square-D12 plant (paper sizes, D12 square, C~ = 0): the period map's Cholesky
    factor fails there, which once let a raw LinAlgError out of h2syn; it takes the lifted-DARE fallback
    and agrees with the lifted DAREs of tests/support/references.py (the bench's figure: 3.8e-12)."""
    from core.periodic.random_plants import square_d12_plant
    from tests.support.references import lifted_dare_design

    P = square_d12_plant(np.random.default_rng(0))
    res = h2syn(P, 16, 4)
    assert res.control.method == "lifted DARE"
    _norm, _radius, X, Y = lifted_dare_design(P, 16, 4)
    assert np.abs(res.control.X - np.stack(X)).max() <= 1e-10 * np.abs(np.stack(X)).max()
    assert np.abs(res.filter.Y - np.stack(Y)).max() <= 1e-10 * np.abs(np.stack(Y)).max()


@pytest.mark.parametrize("step", ["_condense", "_compose_tick", "_compose", "_sweep", "_evaluate"])
def test_a_linalg_failure_at_any_step_of_the_fast_path_takes_the_fallback(monkeypatch, step):
    """The condensation, the period map's Cholesky factors, the doubling's LU, the backward pass and the
    gains: a LinAlgError from the first call of each (the control equation's fast path) takes the
    lifted-DARE start, and the design is still the lifted DAREs' one."""
    from core.periodic import riccati_doubling  # the fast path's steps, where it calls them
    from tests.support.references import lifted_dare_design

    real, calls = getattr(riccati_doubling, step), []

    def failing_once(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise np.linalg.LinAlgError(f"injected failure of {step}")
        return real(*args, **kwargs)

    monkeypatch.setattr(riccati_doubling, step, failing_once)
    P, ny, nu = multirate_plant(61, h=3)
    res = h2syn(P, ny, nu)
    assert calls and res.control.method == "lifted DARE" and res.filter.method == "doubling"
    norm, _radius, X, Y = lifted_dare_design(P, ny, nu)
    assert res.norm == pytest.approx(norm, rel=1e-9)
    np.testing.assert_allclose(res.control.X, X, rtol=1e-8, atol=1e-8 * np.abs(X).max())
