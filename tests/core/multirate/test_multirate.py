"""Schedules, ZOH, C_I, C_D, G_a, C(alpha_0) and the Theorem III.3 checks (paper Eq. 5-22).

Independent references: python-control's sample_system for the ZOH; plain
loops (cumulative sums, differences since the last sample) for C_I and C_D;
core.periodic.systems's series / append for G_a and C(alpha_0) (interconnection of
the blocks instead of the closed-form matrices); the lifted PBH tests of
core.periodic.systems for what Theorem III.3 promises about G_a.
"""

import control
import numpy as np
import pytest

from core.errors import InputError
from core.multirate.sampling import Schedule
from core.multirate.structure import H2Weights, augmented_plant, differentiator, h2_plant, integrator, local_controller, zoh
from core.multirate.theorem import theorem_iii3
from core.periodic.systems import PeriodicSS, is_detectable, is_stabilizable, series
from core.rotorcraft.paper import paper_schedule


# -- Schedule ------------------------------------------------------------------------
def test_paper_schedule_gives_the_papers_gammas():
    s = paper_schedule()
    assert s.h == 20 and s.n_measured == 12 and s.n_regulated == 4 and s.n_inputs == 4
    slow_m = np.r_[np.ones(3), np.ones(3), np.zeros(3), np.ones(3)]
    slow_r = np.r_[np.zeros(3), 1.0]
    for k in range(20):
        np.testing.assert_array_equal(s.gamma_m(k), np.ones(12) if k == 0 else slow_m)
        np.testing.assert_array_equal(s.gamma_r(k), np.ones(4) if k == 0 else slow_r)
        np.testing.assert_array_equal(s.omega(k), np.ones(4))
    np.testing.assert_array_equal(s.gamma(21), s.gamma(1))  # periodic in k
    assert paper_schedule(0.02).h == 1 and paper_schedule(0.1).h == 5 and paper_schedule(0.04).h == 2
    text = s.describe()
    assert "output x (measured): sampled ticks 0\n" in text and "output psi_e (regulated): sampled every tick" in text


def test_periods_and_offsets_give_the_pattern_and_lcm():
    s = Schedule(0.1, output_periods=(0.1, 0.3, 0.2), input_periods=(0.2, 0.1), output_offsets=(0, 1, 1), n_regulated=1)
    assert s.h == 6
    np.testing.assert_array_equal(np.flatnonzero(s.gamma_pattern[:, 1]), [1, 4])
    np.testing.assert_array_equal(np.flatnonzero(s.gamma_pattern[:, 2]), [1, 3, 5])
    np.testing.assert_array_equal(np.flatnonzero(s.omega_pattern[:, 0]), [0, 2, 4])
    np.testing.assert_array_equal(s.gamma_r(3), [1.0])
    assert "output y1 (measured): sampled ticks 1, 4" in s.describe()
    # 0.06 / 0.02 = 2.9999999999999996 in floating point: accepted as 3 ticks
    assert Schedule(0.02, (0.06,), (0.02,)).h == 3


@pytest.mark.parametrize(
    "kwargs,words",
    [
        (dict(output_periods=(0.02, 0.03), input_periods=(0.02,)), ["output", "y1", "0.03", "integer multiple"]),
        (dict(output_periods=(0.02,), input_periods=(0.0,)), ["input", "u0", "0.0", "positive"]),
        (dict(output_periods=(-0.04,), input_periods=(0.02,)), ["output", "y0", "-0.04", "positive"]),
        (dict(output_periods=(0.06,), input_periods=(0.02,), output_offsets=(3,)), ["output", "y0", "offset 3", "0 to 2"]),
        (dict(output_periods=(0.06,), input_periods=(0.04,), input_offsets=(-1,)), ["input", "u0", "offset -1", "0 to 1"]),
        (dict(output_periods=(0.02,), input_periods=(0.02,), output_names=("gps",), output_offsets=(0.5,)), ["gps", "0.5"]),
    ],
)
def test_bad_schedules_are_refused_with_the_channel_and_value(kwargs, words):
    with pytest.raises(InputError) as exc:
        Schedule(0.02, **kwargs)
    for w in words:
        assert w in str(exc.value)


def test_bad_base_period_and_patterns_are_refused():
    for bad in (0.0, -0.02, float("nan")):
        with pytest.raises(InputError, match="base_period"):
            Schedule(bad, (0.02,), (0.02,))
    with pytest.raises(InputError, match="0 or 1"):
        Schedule.from_patterns(0.02, np.array([[1, 0.5]]), np.array([[1]]))
    with pytest.raises(InputError, match="period"):
        Schedule.from_patterns(0.02, np.ones((2, 1)), np.ones((3, 1)))


# -- weights ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "field,value",
    [
        ("state", [1.0, -0.1]),
        ("integrator", float("nan")),
        ("input_rate", 0.0),
        ("input_rate", [1.0, 0.0]),
        ("process_noise", float("inf")),
        ("integrator_noise", 0.0),
        ("measurement_noise_std", [0.1, -1.0]),
        ("regulated_noise_std", 0.0),
        ("increment_noise_std", -1.0),
    ],
)
def test_bad_weights_are_refused_by_name(field, value):
    with pytest.raises(InputError) as exc:
        H2Weights(**{field: value})
    assert field in str(exc.value)


def test_weight_of_the_wrong_length_is_refused_when_the_plant_is_built():
    s = Schedule(0.1, (0.1, 0.1), (0.1,), n_regulated=1)
    Ad, Bd = np.array([[0.9]]), np.array([[0.1]])
    with pytest.raises(InputError, match=r"state has 3 entries, the plant needs 1"):
        h2_plant(Ad, Bd, [[1.0]], [[1.0]], s, H2Weights(state=[1, 2, 3]))


# -- ZOH -------------------------------------------------------------------------------------
def test_zoh_matches_python_control_sample_system():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((5, 5))
    A[:, 0] = 0.0  # a pure integrator: A singular, as for the rotorcraft's positions
    B = rng.standard_normal((5, 2))
    Ad, Bd = zoh(A, B, 0.05)
    ref = control.sample_system(control.ss(A, B, np.eye(5), np.zeros((5, 2))), 0.05, method="zoh")
    np.testing.assert_allclose(Ad, ref.A, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(Bd, ref.B, rtol=1e-12, atol=1e-13)
    with pytest.raises(InputError, match="t_s"):
        zoh(A, B, 0.0)


# -- C_I and C_D -------------------------------------------------------------------------------
def test_single_rate_blocks_are_plain_integrators_and_first_differences():
    s = Schedule(0.02, (0.02,) * 3, (0.02,) * 2, n_regulated=1)
    assert s.h == 1
    CI, CD = integrator(s), differentiator(s)
    np.testing.assert_array_equal(CI.A[0], np.eye(2))
    np.testing.assert_array_equal(CI.D[0], np.eye(2))  # non-strictly proper: 1 / (1 - z^-1)
    np.testing.assert_array_equal(CD.A[0], np.zeros((2, 2)))  # x^D_{k+1} = y_k
    u = np.random.default_rng(0).standard_normal((30, 2))
    _, yI = CI.simulate(u)
    np.testing.assert_allclose(yI, np.cumsum(u, axis=0), atol=1e-12)
    _, yD = CD.simulate(u)
    np.testing.assert_allclose(yD, np.diff(np.vstack([np.zeros((1, 2)), u]), axis=0), atol=1e-12)


def test_multirate_blocks_act_only_at_their_ticks():
    # measured channel 0 every tick, channel 1 every 3 ticks from tick 1; input 1 every 2 ticks
    s = Schedule(0.1, (0.1, 0.3, 0.1), (0.1, 0.2), output_offsets=(0, 1, 0), n_regulated=1)
    rng = np.random.default_rng(1)
    N = 25
    y = rng.standard_normal((N, 2))
    _, yD = differentiator(s).simulate(y)
    last = np.zeros(2)
    for k in range(N):
        for i, sampled in enumerate(s.gamma_m(k)):
            if sampled:
                assert abs(yD[k, i] - (y[k, i] - last[i])) < 1e-12
                last[i] = y[k, i]
            else:
                assert yD[k, i] == 0.0
    u = rng.standard_normal((N, 2))
    _, yI = integrator(s).simulate(u)
    acc = np.zeros(2)
    for k in range(N):
        acc += s.omega(k) * u[k]
        np.testing.assert_allclose(yI[k], acc, atol=1e-12)


# -- G_a (Eq. 17) -------------------------------------------------------------------------------
def _random_plant(rng, n, m, pm, pr):
    return (rng.standard_normal((n, n)) / np.sqrt(n), rng.standard_normal((n, m)),
            rng.standard_normal((pm, n)), rng.standard_normal((pr, n)))


def test_paper_sizes_give_28_states_and_16_measurements():
    s = paper_schedule()
    Ad, Bd, Cdm, Cdr = _random_plant(np.random.default_rng(0), 12, 4, 12, 4)
    Ga = augmented_plant(Ad, Bd, Cdm, Cdr, s)
    assert (Ga.h, Ga.n, Ga.noutputs, Ga.ninputs) == (20, 28, 16, 8)
    P = h2_plant(Ad, Bd, Cdm, Cdr, s, H2Weights())
    # w = [w_x 12; w_I 4; v_m 12; v_r 4; v_D 12], z = [x 12; x^I 4; y^C 4]
    assert (P.n, P.ninputs, P.noutputs) == (28, 44 + 4, 20 + 16)


def test_augmented_plant_is_the_series_of_omega_i_g_d_and_gamma_d():
    s = Schedule(0.1, (0.1, 0.3, 0.1, 0.2), (0.1, 0.2), output_offsets=(0, 1, 0, 1), n_regulated=2)
    n, m, pm, pr = 4, 2, 2, 2
    Ad, Bd, Cdm, Cdr = _random_plant(np.random.default_rng(2), n, m, pm, pr)
    Ga = augmented_plant(Ad, Bd, Cdm, Cdr, s)
    h = s.h
    Gm = np.stack([np.diag(s.gamma_m(k)) for k in range(h)])
    Gr = np.stack([np.diag(s.gamma_r(k)) for k in range(h)])
    Gd = PeriodicSS(Ad, Bd, np.vstack([Cdm, Cdr]), np.zeros((pm + pr, m)))
    # Gamma_D: [y~_m; e~] -> [y^D; Gamma_r e~], state x^D
    Z = np.zeros((h, pm, pr))
    GammaD = PeriodicSS(
        np.eye(pm) - Gm,
        np.concatenate([Gm, Z], axis=2),
        np.concatenate([-Gm, np.zeros((h, pr, pm))], axis=1),
        np.concatenate([np.concatenate([Gm, Z], axis=2), np.concatenate([np.swapaxes(Z, 1, 2), Gr], axis=2)], axis=1),
    )
    ref = series(series(integrator(s), Gd), GammaD)  # state [x^I; x; x^D]
    perm = np.r_[m:m + n, 0:m, m + n:m + n + pm]  # -> [x; x^I; x^D]
    np.testing.assert_allclose(Ga.A, ref.A[:, perm][:, :, perm], atol=1e-14)
    np.testing.assert_allclose(Ga.B[:, :, :m], ref.B[:, perm], atol=1e-14)
    np.testing.assert_allclose(Ga.C, ref.C[:, :, perm], atol=1e-14)
    np.testing.assert_allclose(Ga.D[:, :, :m], ref.D, atol=1e-14)
    # the reference enters only the regulated rows, as -Gamma_rk r~
    np.testing.assert_array_equal(Ga.B[:, :, m:], 0.0)
    np.testing.assert_array_equal(Ga.D[:, :pm, m:], 0.0)
    np.testing.assert_array_equal(Ga.D[:, pm:, m:], -Gr)


def test_measurement_noise_enters_before_the_differentiator():
    s = Schedule(0.1, (0.1, 0.3, 0.1), (0.1,), n_regulated=1)  # channel 1 sampled at ticks 0, 3, ...
    n, m, pm, pr = 2, 1, 2, 1
    Ad, Bd, Cdm, Cdr = _random_plant(np.random.default_rng(4), n, m, pm, pr)
    W = H2Weights(state=[2.0, 3.0], integrator=5.0, input_rate=7.0, process_noise=[0.5, 0.0],
                  integrator_noise=0.25, measurement_noise_std=[0.1, 0.2], regulated_noise_std=0.3,
                  increment_noise_std=[0.04, 0.05])
    P = h2_plant(Ad, Bd, Cdm, Cdr, s, W)
    nw, nz = n + m + 2 * pm + pr, n + 2 * m
    assert (P.ninputs, P.noutputs) == (nw + m, nz + pm + pr)
    jm = n + m  # column of v_m[0]

    def response(col, k0, N=7):
        u = np.zeros((N, P.ninputs))
        u[0, col] = 1.0
        x, y = P.simulate(u, k0=k0)
        return x, y

    # v_m[1] at a sampled tick: the noise shows in y^D[1] and is stored in x^D[1]
    x, y = response(jm + 1, k0=0)
    assert y[0, nz + 1] == pytest.approx(0.2) and x[1, n + m + 1] == pytest.approx(0.2)
    assert np.all(x[1, :n + m] == 0)
    # three ticks later (next sample of channel 1), the stored noise is subtracted again
    assert y[3, nz + 1] == pytest.approx(Cdm[1] @ x[3, :n] - 0.2)
    # the same noise at an unsampled tick does nothing
    x, y = response(jm + 1, k0=1)
    assert np.all(x == 0) and np.all(y == 0)
    # v_r: only the regulated row, at once; v_D[1]: only y^D[1], never the state
    x, y = response(jm + pm, k0=0)
    assert y[0, nz + pm] == pytest.approx(0.3) and np.all(x == 0)
    x, y = response(jm + pm + pr + 1, k0=3)
    assert y[0, nz + 1] == pytest.approx(0.05) and np.all(x == 0) and np.count_nonzero(y) == 1
    # w_x[0] and w_I enter the plant and integrator states
    x, _ = response(0, k0=0)
    np.testing.assert_allclose(x[1, :n], [0.5, 0.0])
    x, _ = response(n, k0=0)
    np.testing.assert_allclose(x[1, n:n + m], [0.25])
    # z = [diag(state) x; diag(integrator) x^I; diag(input_rate) y^C]
    u = np.zeros((2, P.ninputs))
    u[0, nw] = 1.0
    x, y = P.simulate(u)
    assert y[0, nz - 1] == pytest.approx(7.0) and np.all(y[0, :nz - 1] == 0)
    np.testing.assert_allclose(y[1, :n], [2.0, 3.0] * x[1, :n])
    np.testing.assert_allclose(y[1, n:n + m], 5.0 * x[1, n:n + m])
    np.testing.assert_array_equal(P.D[:, :nz, :nw], 0.0)  # D11 = 0
    np.testing.assert_array_equal(P.D[:, nz:, nw:], 0.0)  # D22 = 0


# -- C(alpha_0) (Eq. 22) -------------------------------------------------------------------------------
@pytest.mark.parametrize("hK", [1, 6])
def test_closed_form_local_controller_equals_the_interconnection(hK):
    s = Schedule(0.1, (0.1, 0.3, 0.1, 0.2, 0.1), (0.1, 0.2), output_offsets=(0, 1, 0, 1, 0), n_regulated=2)
    pm, pr, m, nK = 3, 2, 2, 5
    rng = np.random.default_rng(7)
    CK = PeriodicSS(rng.standard_normal((hK, nK, nK)), rng.standard_normal((hK, nK, pm + pr)),
                    rng.standard_normal((hK, m, nK)), rng.standard_normal((hK, m, pm + pr)))
    Cc = local_controller(CK, s)
    h = s.h
    Gm = np.stack([np.diag(s.gamma_m(k)) for k in range(h)])
    # C_D on y_m, identity on e: [y_m; e] -> [y^D; e], state x^D
    front = PeriodicSS(
        np.eye(pm) - Gm,
        np.concatenate([Gm, np.zeros((h, pm, pr))], axis=2),
        np.concatenate([-Gm, np.zeros((h, pr, pm))], axis=1),
        np.stack([np.block([[Gm[k], np.zeros((pm, pr))], [np.zeros((pr, pm)), np.eye(pr)]]) for k in range(h)]),
    )
    ref = series(series(front, CK), integrator(s))  # state [x^D; x^K; x^I]
    perm = np.r_[pm:pm + nK, 0:pm, pm + nK:pm + nK + m]  # -> [x^K; x^D; x^I]
    assert Cc.h == ref.h == 6 and Cc.n == nK + pm + m
    np.testing.assert_allclose(Cc.A, ref.A[:, perm][:, :, perm], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Cc.B, ref.B[:, perm], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Cc.C, ref.C[:, :, perm], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Cc.D, ref.D, rtol=0, atol=1e-12)


def test_local_controller_refuses_a_controller_of_the_wrong_size():
    s = Schedule(0.1, (0.1, 0.1), (0.1,), n_regulated=1)
    with pytest.raises(InputError, match="must map 2 inputs"):
        local_controller(PeriodicSS(np.eye(1), np.ones((1, 3)), np.ones((1, 1)), np.ones((1, 3))), s)


# -- Theorem III.3 --------------------------------------------------------------------------------------
def _good_plant(ts=0.1):
    A = np.array([[0, 1, 0, 0], [-2, -0.5, 1, 0], [0, 0, 0, 1], [1, 0, -3, -0.4]])
    B = np.array([[0, 0], [1, 0], [0, 0], [0.3, 1]])
    Cm = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    Cr = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0]])
    Ad, Bd = zoh(A, B, ts)
    return Ad, Bd, Cm, Cr


def _two_rate_schedule(ts=0.1):
    return Schedule(ts, (ts, ts, 3 * ts, ts, 3 * ts), (ts, 2 * ts), n_regulated=2)


def _ga_is_stabilizable_and_detectable(Ad, Bd, Cdm, Cdr, s):
    Ga = augmented_plant(Ad, Bd, Cdm, Cdr, s)
    Gu = PeriodicSS(Ga.A, Ga.B[:, :, :Bd.shape[1]], Ga.C, Ga.D[:, :, :Bd.shape[1]])
    return is_stabilizable(Gu), is_detectable(Gu)


def test_theorem_passes_on_a_good_plant_and_g_a_is_then_stabilizable_and_detectable():
    Ad, Bd, Cm, Cr = _good_plant()
    s = _two_rate_schedule()
    rep = theorem_iii3(Ad, Bd, Cm, Cr, s)
    assert rep.passed and len(rep.conditions) == 4
    assert [c.name[:4] for c in rep.conditions] == ["(i) ", "(ii)", "(iii", "(iv)"]
    assert _ga_is_stabilizable_and_detectable(Ad, Bd, Cm, Cr, s) == (True, True)


def test_theorem_at_many_points_is_each_point_alone():
    """theorem_iii3s (a design family's grid, its LAPACK calls stacked) on points of two sizes, some with
    an unstable mode the input cannot reach or the output does not see (built so, known here), in one
    call: each report is the point's alone, and the built failures are the ones found."""
    from core.multirate.theorem import theorem_iii3s

    s = _two_rate_schedule()
    rng = np.random.default_rng(11)
    points, broken = [], []
    for k in range(9):
        n = 3 if k % 2 else 4
        A = rng.normal(size=(n, n)) * 0.3
        B = rng.normal(size=(n, 2))
        Cm, Cr = rng.normal(size=(3, n)), rng.normal(size=(2, n))
        if k % 3 == 0:  # mode 0 at 1.3, decoupled: the input does not reach it (k = 0, 6) or no output sees it (k = 3)
            A[0, :], A[:, 0], A[0, 0] = 0.0, 0.0, 1.3
            if k == 3:
                Cm[:, 0] = Cr[:, 0] = 0.0
            else:
                B[0] = 0.0
        points.append((A, B, Cm, Cr))
        broken.append(k % 3 == 0)
    reports = theorem_iii3s(points, s)
    assert [str(r) for r in reports] == [str(theorem_iii3(*p, s)) for p in points]
    assert [not r["i"].passed for r in reports] == broken
    assert "not stabilizable" in reports[0]["i"].evidence and "not detectable" in reports[3]["i"].evidence
    assert "1.3" in reports[6]["i"].evidence


def test_condition_i_fails_on_an_uncontrollable_unstable_mode():
    ts = 0.1
    A = np.diag([0.5, -1.0])
    Ad, Bd = zoh(A, np.array([[0.0], [1.0]]), ts)
    s = Schedule(ts, (ts, ts), (ts,), n_regulated=1)
    rep = theorem_iii3(Ad, Bd, [[1.0, 0.0]], [[0.0, 1.0]], s)
    c = rep["i"]
    assert not c.passed and f"{np.exp(0.5 * ts):.6g}" in c.evidence and "stabilizable" in c.evidence
    assert [x.passed for x in rep.conditions[1:]] == [True, True, True]


@pytest.mark.parametrize("which", ["output", "input"])
def test_condition_ii_fails_when_a_channel_is_never_used(which):
    Ad, Bd, Cm, Cr = _good_plant()
    gamma, omega = np.ones((4, 5)), np.ones((4, 2))
    gamma[1:, 2] = 0
    if which == "output":
        gamma[:, 4] = 0  # regulated y_r[1] never sampled
    else:
        omega[:, 1] = 0  # input 1 never updated
    s = Schedule.from_patterns(0.1, gamma, omega, n_regulated=2, output_names=list("abcde"), input_names=["u0", "thrust"])
    rep = theorem_iii3(Ad, Bd, Cm, Cr, s)
    c = rep["ii"]
    assert not c.passed
    assert ("output e is never sampled" if which == "output" else "input thrust is never updated") in c.evidence
    assert rep["i"].passed and rep["iii"].passed and rep["iv"].passed
    assert _ga_is_stabilizable_and_detectable(Ad, Bd, Cm, Cr, s) != (True, True)
    gamma[:, 4] = 1
    omega[:, 1] = 1
    assert theorem_iii3(Ad, Bd, Cm, Cr, Schedule.from_patterns(0.1, gamma, omega, n_regulated=2)).passed


def _oscillator(zeta, h, ts=0.1):
    """An oscillator whose ZOH eigenvalue satisfies lambda^h = 1 (omega t_s h = 2 pi) when zeta = 0."""
    w = 2 * np.pi / (h * ts)
    A = np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])
    Ad, Bd = zoh(A, np.array([[0.0], [1.0]]), ts)
    return Ad, Bd, np.array([[0.0, 1.0]]), np.array([[1.0, 0.0]])


@pytest.mark.parametrize("zeta", [0.0, 1e-12])
def test_condition_iii_fails_on_an_oscillator_with_lambda_h_equal_one(zeta):
    Ad, Bd, Cm, Cr = _oscillator(zeta, h=4)
    lam = np.linalg.eigvals(Ad)
    np.testing.assert_allclose(lam**4, [1, 1], atol=1e-9)  # the crafted plant is as intended
    s = Schedule(0.1, (0.4, 0.4), (0.1,), n_regulated=1)  # both outputs every 4 ticks: h = 4
    rep = theorem_iii3(Ad, Bd, Cm, Cr, s)
    assert not rep["iii"].passed and "4-th power" in rep["iii"].evidence
    assert rep["i"].passed and rep["ii"].passed and rep["iv"].passed
    if zeta == 0.0:  # what the condition protects: the lift of G_a loses a PBH rank
        assert _ga_is_stabilizable_and_detectable(Ad, Bd, Cm, Cr, s) != (True, True)
    # with h = 3 the same plant is fine: lambda^3 = -i, i
    good = Schedule(0.1, (0.3, 0.3), (0.1,), n_regulated=1)
    assert theorem_iii3(Ad, Bd, Cm, Cr, good).passed
    if zeta == 0.0:
        assert _ga_is_stabilizable_and_detectable(Ad, Bd, Cm, Cr, good) == (True, True)


def test_condition_iii_fails_on_distinct_unstable_eigenvalues_with_equal_powers():
    ts = 0.1
    Ad = np.diag([1.5, -1.5])
    Bd = np.array([[1.0], [1.0]])
    Cm, Cr = np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]])
    two = Schedule(ts, (0.2, 0.2), (ts,), n_regulated=1)
    rep = theorem_iii3(Ad, Bd, Cm, Cr, two)
    assert not rep["iii"].passed and "1.5" in rep["iii"].evidence and "2.25" in rep["iii"].evidence
    assert theorem_iii3(Ad, Bd, Cm, Cr, Schedule(ts, (0.3, 0.3), (ts,), n_regulated=1))["iii"].passed


def test_condition_iii_allows_the_plants_own_integrators():
    # double integrator (eigenvalue 1 twice, like a position): not a pathological pair
    Ad, Bd = zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), 0.1)
    s = Schedule(0.1, (0.4, 0.1), (0.1,), n_regulated=1)
    rep = theorem_iii3(Ad, Bd, [[0.0, 1.0]], [[1.0, 0.0]], s)
    assert rep.passed
    assert _ga_is_stabilizable_and_detectable(Ad, Bd, [[0.0, 1.0]], [[1.0, 0.0]], s) == (True, True)


def test_condition_iv_fails_on_a_plant_with_a_zero_at_z_one():
    ts = 0.1
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    Ad, Bd = zoh(A, np.array([[0.0], [1.0]]), ts)
    s = Schedule(ts, (ts, 2 * ts), (ts,), n_regulated=1)
    # regulated output = velocity: s / (s^2 + 3 s + 2), DC gain 0, kept by the ZOH: G_d(1) = 0
    rep = theorem_iii3(Ad, Bd, [[1.0, 0.0]], [[0.0, 1.0]], s)
    c = rep["iv"]
    assert not c.passed and "rank 2" in c.evidence and "z = 1" in c.evidence
    assert rep["i"].passed and rep["ii"].passed and rep["iii"].passed
    assert _ga_is_stabilizable_and_detectable(Ad, Bd, [[1.0, 0.0]], [[0.0, 1.0]], s) != (True, True)
    assert theorem_iii3(Ad, Bd, [[1.0, 0.0]], [[1.0, 0.0]], s).passed  # position: DC gain 1/2


def test_condition_iv_names_a_size_mismatch():
    Ad, Bd, Cm, Cr = _good_plant()
    s = Schedule(0.1, (0.1,) * 4, (0.1, 0.1), n_regulated=1)
    c = theorem_iii3(Ad, Bd, Cm, Cr[:1], s)["iv"]
    assert not c.passed and "regulated outputs (1) must equal the number of inputs (2)" in c.evidence


def test_plant_sizes_are_checked_against_the_schedule():
    Ad, Bd, Cm, Cr = _good_plant()
    with pytest.raises(InputError, match=r"C_dm has shape \(3, 4\), expected \(2, 4\)"):
        theorem_iii3(Ad, Bd, Cm, Cr, Schedule(0.1, (0.1,) * 4, (0.1, 0.1), n_regulated=2))


def test_schedules_compare_by_their_patterns():
    assert paper_schedule(0.4) == paper_schedule() and paper_schedule(0.4) != paper_schedule(0.2)
    assert len({paper_schedule(0.4), paper_schedule(), paper_schedule(0.2)}) == 2
    g = np.ones((2, 2))
    g2 = g.copy()
    g2[1, 1] = 0
    assert Schedule.from_patterns(0.1, g, np.ones((2, 1))) != Schedule.from_patterns(0.1, g2, np.ones((2, 1)))


def test_condition_iii_a_unit_circle_eigenvalue_colliding_with_the_integrators():
    # a real eigenvalue -1 (no partner in A_d): (-1)^2 = 1 is the integrators' eigenvalue
    Ad = np.diag([-1.0, 0.5])
    Bd = np.array([[1.0], [1.0]])
    Cm, Cr = np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]])
    two = Schedule(0.1, (0.2, 0.2), (0.1,), n_regulated=1)
    rep = theorem_iii3(Ad, Bd, Cm, Cr, two)
    assert not rep["iii"].passed and "integrators' eigenvalue is 1" in rep["iii"].evidence
    assert _ga_is_stabilizable_and_detectable(Ad, Bd, Cm, Cr, two) != (True, True)
    three = Schedule(0.1, (0.3, 0.3), (0.1,), n_regulated=1)
    assert theorem_iii3(Ad, Bd, Cm, Cr, three).passed
    assert _ga_is_stabilizable_and_detectable(Ad, Bd, Cm, Cr, three) == (True, True)


def test_single_rate_local_controller_is_the_velocity_implementation():
    # Sec. IV.B with Gamma = Omega = I: x^D+ = y_m, x^I+ = u, u = x^I + C^K x^K + D^K_1 (y_m - x^D) + D^K_2 e
    s = Schedule(0.02, (0.02,) * 4, (0.02,) * 2, n_regulated=1)
    pm, pr, m, nK = 3, 1, 2, 3
    rng = np.random.default_rng(11)
    AK, BK, CK, DK = (rng.standard_normal(sh) for sh in ((nK, nK), (nK, pm + pr), (m, nK), (m, pm + pr)))
    Cc = local_controller(PeriodicSS(AK, BK, CK, DK), s)
    B1, B2, D1, D2 = BK[:, :pm], BK[:, pm:], DK[:, :pm], DK[:, pm:]
    xK, xD, xI = np.zeros(nK), np.zeros(pm), np.zeros(m)
    xc = np.zeros(Cc.n)
    for _ in range(12):
        ym, e = rng.standard_normal(pm), rng.standard_normal(pr)
        dy = ym - xD
        u = xI + CK @ xK + D1 @ dy + D2 @ e
        xK, xD, xI = AK @ xK + B1 @ dy + B2 @ e, ym, u
        A, B, C, D = Cc.at(0)
        inp = np.r_[ym, e]
        uc = C @ xc + D @ inp
        xc = A @ xc + B @ inp
        np.testing.assert_allclose(uc, u, atol=1e-12)
        np.testing.assert_allclose(xc, np.r_[xK, xD, xI], atol=1e-12)


def test_a_pattern_period_beyond_the_bound_is_refused_by_name():
    from core.multirate.sampling import MAX_PERIOD_TICKS

    # co-prime periods of 9973 and 10007 ticks: h = 99,799,811 (5.6 GB of patterns before the bound)
    with pytest.raises(InputError, match=r"h = lcm = 99799811 ticks; the limit is 10000"):
        Schedule(0.001, output_periods=(9.973, 10.007), input_periods=(0.001,))
    assert Schedule(0.01, output_periods=(0.01 * 100, 0.01 * 99), input_periods=(0.01,)).h == 9900
    with pytest.raises(InputError, match="the limit is 10000"):
        Schedule.from_patterns(0.01, np.ones((MAX_PERIOD_TICKS + 1, 1)), np.ones((MAX_PERIOD_TICKS + 1, 1)))
