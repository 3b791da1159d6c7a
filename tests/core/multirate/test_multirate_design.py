"""The design pipeline: design_local, Lemma III.4 (zero-error regulation), table1_sweep.

The sampled-data loop is simulated here tick by tick from the continuous
plant's exact ZOH discretization, with the hold of Eq. 5 and the samplers
Gamma_k, independently of core.periodic.systems's interconnections. The steady state
is checked against the equilibrium solved directly from the continuous plant,
and closed-loop stability of a perturbed loop from its one-period map built
by simulating basis initial states.
"""

import control
import numpy as np
import pytest

from core.errors import SynthesisError
from core.multirate.local_design import design_local, table1_sweep
from core.multirate.sampling import Schedule
from core.multirate.structure import H2Weights, zoh
from core.periodic.systems import PeriodicSS, h2norm, lft
from core.rotorcraft.paper import paper_schedule

# 4 states, 2 inputs, 3 measured outputs, 2 regulated outputs (p2 is regulated but not measured)
A_C = np.array([[0, 1, 0, 0], [-2, -0.5, 1, 0], [0, 0, 0, 1], [1, 0, -3, -0.4]], dtype=float)
B_C = np.array([[0, 0], [1, 0], [0, 0], [0.3, 1]], dtype=float)
C_M = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
C_R = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0]])
TS = 0.1
# two rates: y_m[2] and y_r[1] every 3 ticks, input 1 every 2 ticks: h = 6
SCHED = Schedule(TS, (TS, TS, 3 * TS, TS, 3 * TS), (TS, 2 * TS), n_regulated=2)
WEIGHTS = H2Weights(state=1.0, integrator=0.0, input_rate=1.0, process_noise=1.0, integrator_noise=1.0,
                    measurement_noise_std=0.1, regulated_noise_std=0.1, increment_noise_std=1.0)


@pytest.fixture(scope="module")
def design():
    Ad, Bd = zoh(A_C, B_C, TS)
    return design_local(Ad, Bd, C_M, C_R, SCHED, WEIGHTS)


def _loop_step(K, Ad, Bd, k, x, xc, xi, r, d):
    """One tick of the sampled-data loop: sample, controller C(alpha_0), hold, plant (+ input disturbance)."""
    g, om = SCHED.gamma(k), SCHED.omega(k)
    ym = g[:3] * (C_M @ x)
    e = g[3:] * (C_R @ x - r)
    Ak, Bk, Ck, Dk = K.at(k)
    inp = np.concatenate([ym, e])
    u = Ck @ xc + Dk @ inp
    ut = (1 - om) * xi + om * u  # the hold: a channel keeps its last value between updates
    return Ad @ x + Bd @ (ut + d), Ak @ xc + Bk @ inp, ut


def _one_period_map(K, Ad, Bd):
    n, nc, m = 4, K.n, 2
    N = n + nc + m
    Phi = np.zeros((N, N))
    for j in range(N):
        z = np.zeros(N)
        z[j] = 1.0
        x, xc, xi = z[:n], z[n:n + nc], z[n + nc:]
        for k in range(SCHED.h):
            x, xc, xi = _loop_step(K, Ad, Bd, k, x, xc, xi, np.zeros(2), np.zeros(2))
        Phi[:, j] = np.concatenate([x, xc, xi])
    return Phi


def _simulate(K, Ad, Bd, r, d, N):
    x, xc, xi = np.zeros(4), np.zeros(K.n), np.zeros(2)
    err, held = np.zeros((N, 2)), np.zeros((N, 2))
    for k in range(N):
        err[k] = C_R @ x - r  # the regulated error at every tick, sampled or not
        x, xc, xi = _loop_step(K, Ad, Bd, k, x, xc, xi, r, d)
        held[k] = xi
    return err, held


def _equilibrium_input(A, B, r, d):
    """u_0 with A x_0 + B (u_0 + d) = 0 and C_r x_0 = r (continuous plant, Lemma III.4's equilibrium)."""
    M = np.block([[A, B], [C_R, np.zeros((2, 2))]])
    sol = np.linalg.solve(M, np.concatenate([np.zeros(4), r]))
    return sol[4:] - d


@pytest.mark.parametrize(
    "perturb",
    ["nominal", "A+20%,B-20%", "A-20%,B+20%", "random 0", "random 1", "random 2"],
)
def test_lemma_iii4_zero_error_regulation_under_step_reference_and_input_disturbance(design, perturb):
    A, B = A_C.copy(), B_C.copy()
    if perturb == "A+20%,B-20%":
        A, B = 1.2 * A, 0.8 * B
    elif perturb == "A-20%,B+20%":
        A, B = 0.8 * A, 1.2 * B
    elif perturb.startswith("random"):
        rng = np.random.default_rng(int(perturb[-1]))
        A = A * (1 + rng.uniform(-0.2, 0.2, A.shape))
        B = B * (1 + rng.uniform(-0.2, 0.2, B.shape))
    Ad, Bd = zoh(A, B, TS)
    K = design.controller
    rho = np.max(np.abs(np.linalg.eigvals(_one_period_map(K, Ad, Bd))))
    assert rho < 0.97, f"the {perturb} loop should stay stable, largest multiplier {rho:.4f}"
    if perturb == "nominal":  # the hand-built loop agrees with the designed closed loop
        assert rho == pytest.approx(design.closed_loop.spectral_radius(), abs=1e-8)
    r, d = np.array([1.0, -0.5]), np.array([0.3, -0.2])
    periods = int(np.ceil(np.log(1e-14) / np.log(rho))) + 5
    N = SCHED.h * periods
    err, held = _simulate(K, Ad, Bd, r, d, N)
    assert np.abs(err[:SCHED.h]).max() > 0.1  # there was something to regulate
    assert np.abs(err[-3 * SCHED.h:]).max() < 1e-8
    # auto-trim: the held input converges to the equilibrium input of the (perturbed) plant
    np.testing.assert_allclose(held[-1], _equilibrium_input(A, B, r, d), atol=1e-8)


def test_design_local_returns_consistent_pieces(design):
    assert design.report.passed
    assert design.C_K.n == 4 + 2 + 3 and design.C_K.ninputs == 5 and design.C_K.noutputs == 2
    assert design.controller.n == design.C_K.n + 3 + 2 and design.controller.h == 6
    assert design.closed_loop.is_stable()
    Abar, Bbar, Cbar, Dbar = design.closed_loop.lift(0)
    import scipy.linalg as sla

    G = sla.solve_discrete_lyapunov(Abar, Bbar @ Bbar.T)
    assert design.norm == pytest.approx(np.sqrt(np.trace(Cbar @ G @ Cbar.T + Dbar @ Dbar.T) / 6), rel=1e-9)


def test_design_pipeline_refuses_when_a_theorem_condition_fails():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    Ad, Bd = zoh(A, np.array([[0.0], [1.0]]), TS)
    s = Schedule(TS, (TS, 2 * TS), (TS,), n_regulated=1)
    with pytest.raises(SynthesisError) as exc:
        design_local(Ad, Bd, [[1.0, 0.0]], [[0.0, 1.0]], s, H2Weights())  # zero at z = 1
    assert exc.value.condition == "zero at z = 1"
    assert "(iv) no transmission zero at z = 1: FAIL" in str(exc.value)
    assert "(i) stabilizable and detectable: pass" in str(exc.value)
    never = Schedule.from_patterns(TS, np.array([[1.0, 0.0], [1.0, 0.0]]), np.ones((2, 1)), n_regulated=1)
    with pytest.raises(SynthesisError) as exc:
        design_local(Ad, Bd, [[1.0, 0.0]], [[1.0, 0.0]], never, H2Weights())
    assert exc.value.condition == "sampled once per period" and "output y1 is never sampled" in str(exc.value)


def _paper_sized_continuous_plant(seed=0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((12, 12)) * 0.5
    B = rng.standard_normal((12, 4))
    Cm = np.eye(12)
    Cr = np.zeros((4, 12))
    Cr[[0, 1, 2, 3], [6, 7, 8, 11]] = 1.0  # p_e and psi_e
    return A, B, Cm, Cr


def test_paper_sized_design():
    A, B, Cm, Cr = _paper_sized_continuous_plant()
    s = paper_schedule(0.4)
    Ad, Bd = zoh(A, B, s.base_period)
    d = design_local(Ad, Bd, Cm, Cr, s, H2Weights(increment_noise_std=1.0))
    assert d.plant.n == 28 and d.C_K.n == 28 and d.C_K.ninputs == 16
    assert d.controller.n == 28 + 12 + 4 and d.controller.ninputs == 16 and d.controller.noutputs == 4
    assert d.controller.h == 20 and d.closed_loop.is_stable() and np.isfinite(d.norm)


def test_table1_sweep_single_rate_point_matches_python_control_and_is_locally_optimal():
    def schedule_for(T):
        return Schedule(TS, (TS, TS, T, TS, T), (TS, TS), n_regulated=2)

    res = table1_sweep(A_C, B_C, C_M, C_R, WEIGHTS, periods=(0.1, 0.2, 0.3, 0.25), schedule_for=schedule_for)
    np.testing.assert_array_equal(res.h, [1, 2, 3, 0])
    assert np.all(np.isfinite(res.norms[:3])) and np.isnan(res.norms[3])
    assert res.errors[:3] == (None, None, None) and "integer multiple" in res.errors[3]

    # h = 1: the closed loop by python-control's LFT and norm, from the same plant and controller
    Ad, Bd = zoh(A_C, B_C, TS)
    d = design_local(Ad, Bd, C_M, C_R, schedule_for(0.1), WEIGHTS)
    P, K = d.plant, d.C_K
    Pss = control.ss(P.A[0], P.B[0], P.C[0], P.D[0], TS)
    Kss = control.ss(K.A[0], K.B[0], K.C[0], K.D[0], TS)
    cl = Pss.lft(Kss, nu=2, ny=5)
    assert res.norms[0] == pytest.approx(control.norm(cl, 2), rel=1e-8)

    # local optimality of the sweep's h = 1 design: small perturbations of every controller matrix (steps of
    # 1e-4 and 1e-3 along 6 random directions; every perturbed loop must stay stable, radius about 0.93) never do
    # better, and the loss grows with the square of the step, as at a stationary point (measured: x97 to x112
    # for the 10x step; a first-order term would give about x10). Measured loss at 1e-4: 2.5e-6 to 2.8e-5.
    rng = np.random.default_rng(5)
    for _ in range(6):
        dirs = [rng.standard_normal(M.shape) for M in (K.A, K.B, K.C, K.D)]
        loss = []
        for step in (1e-4, 1e-3):
            Kp = PeriodicSS(*(M + step * dM for M, dM in zip((K.A, K.B, K.C, K.D), dirs)))
            clp = lft(P, Kp, 5, 2)
            assert clp.is_stable(), (step, clp.spectral_radius())
            loss.append(h2norm(clp) / res.norms[0] - 1)
        assert loss[0] > 1e-7 and 50 < loss[1] / loss[0] < 200, loss


def test_table1_sweep_on_the_paper_schedule():
    A, B, Cm, Cr = _paper_sized_continuous_plant()
    res = table1_sweep(A, B, Cm, Cr, H2Weights(increment_noise_std=1.0), periods=(0.02, 0.1, 0.4),
                       schedule_for=paper_schedule)
    np.testing.assert_array_equal(res.h, [1, 5, 20])
    assert all(e is None for e in res.errors) and np.all(np.isfinite(res.norms))
