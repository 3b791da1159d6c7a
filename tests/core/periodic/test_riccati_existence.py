"""The stabilizing Riccati solution whenever one exists, its accuracy reported, the right diagnosis.

Every success is checked against the independent construction of
tests.support.references.lifted_dare_design (scipy's DARE of the lifted problem at
each phase, current-estimator gains, closed loop and norm by hand);
every refusal against an independent test of the condition it names.
"""

import json
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.linalg as sla

from core.errors import AccuracyWarning, InputError, SynthesisError
from core.multirate.structure import H2Weights, h2_plant
from core.periodic import riccati, riccati_doubling
from core.periodic.h2 import h2syn
from core.periodic.lti_h2 import lti_h2_controller
from core.periodic.plant import partition
from core.periodic.random_plants import random_h2_plant
from core.periodic.riccati import solve_control_riccati, solve_filter_riccati
from core.periodic.systems import PeriodicSS
from core.rotorcraft.design import DEFAULT_WEIGHTS, DesignConfig, linearize
from tests.support.references import _lift_at, lifted_dare_design


def assert_optimal(P, ny, nu, rel=1e-9):
    """h2syn's design is the lifted-DARE one: same norm (rel), stable, same X_k and Y_k at every phase."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        res = h2syn(P, ny, nu)
    norm, radius, X, Y = lifted_dare_design(P, ny, nu)
    assert radius < 1 and res.closed_loop.spectral_radius() < 1
    assert res.norm == pytest.approx(norm, rel=rel)
    np.testing.assert_allclose(res.control.X, X, rtol=1e-8, atol=1e-8 * np.abs(X).max())
    np.testing.assert_allclose(res.filter.Y, Y, rtol=1e-8, atol=1e-8 * np.abs(Y).max())
    assert res.residuals.control_max < riccati.REFINE_ABOVE and res.residuals.filter_max < riccati.REFINE_ABOVE
    assert res.residuals.warnings == ()
    return res


def sampling(h, ny):
    s = np.ones((h, ny))
    if h > 1:
        s[1:, 0] = 0  # channel 0 sampled once per period
    return s


def pbh_unit_circle(Abar, Bbar, Cbar, Dbar):
    """Smallest singular value of [A~ - z I; C~] over the unit-circle eigenvalues z of A~ (cross term removed)."""
    Dp = np.linalg.pinv(Dbar)
    At = Abar - Bbar @ Dp @ Cbar
    Ct = Cbar - Dbar @ Dp @ Cbar
    n = At.shape[0]
    out = [np.linalg.svd(np.vstack([At - z * np.eye(n), Ct]), compute_uv=False)[-1]
           for z in np.linalg.eigvals(At) if abs(abs(z) - 1) < 1e-6]
    return min(out, default=np.inf)


# -- classes that the doubling alone refused -------------------------------------------------
@pytest.mark.parametrize("seed,h", [(0, 1), (1, 2), (2, 3), (3, 5)])
def test_square_d12(seed, h):
    # nz = nu: D12 square and invertible, so C~ = (I - D12 D12^+) C1 = 0 and the doubling has no start
    P = random_h2_plant(np.random.default_rng(seed), h, n=5, nw=4, nu=2, nz=2, ny=3, sampled=sampling(h, 3))
    res = assert_optimal(P, 3, 2)
    assert res.residuals.methods[0] == "lifted DARE"


def test_unstable_mode_unseen_by_the_cost():
    P = random_h2_plant(np.random.default_rng(7), 2, n=4, nw=4, nu=2, nz=3, ny=3, sampled=sampling(2, 3))
    A, B, C = P.A.copy(), P.B.copy(), P.C.copy()
    A[:, 0, :] = 0
    A[:, :, 0] = 0
    A[:, 0, 0] = 1.5  # multiplier 2.25, decoupled from the rest
    C[:, :3, 0] = 0  # z does not see it (nz = 3 > nu = 2); B2 still reaches it
    P = PeriodicSS(A, B, C, P.D)
    res = assert_optimal(P, 3, 2)
    assert res.residuals.methods[0] == "lifted DARE"
    assert res.control.X[0, 0, 0] > 0  # stabilizing the unseen mode costs something


def test_h_equal_one_with_a_square_d21():
    P = random_h2_plant(np.random.default_rng(2), 1, n=4, nw=2, nu=2, nz=3, ny=2)
    res = assert_optimal(P, 2, 2)
    assert res.residuals.methods[1] == "lifted DARE"
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (M[0] for M in partition(P, 2, 2))
    ref = lti_h2_controller(A, B1, B2, C1, C2, D12, D21)  # scipy's DAREs on the LTI data
    K = res.controller
    for ours, theirs in zip((K.A[0], K.B[0], K.C[0], K.D[0]), ref):
        np.testing.assert_allclose(ours, theirs, rtol=1e-8, atol=1e-8 * np.abs(theirs).max())


def test_multirate_square_d21():
    # D21 square at the ticks where every channel is sampled, wide where channel 0 is not (the lifted
    # D21_bar is then wide: the doubling applies, and must agree with the lifted DAREs all the same)
    P = random_h2_plant(np.random.default_rng(11), 3, n=5, nw=3, nu=2, nz=4, ny=3, sampled=sampling(3, 3))
    assert_optimal(P, 3, 2)


# -- the helicopter's G_a with only the position weighted --------------------------------------
def ga_plant(yaw_weight):
    cfg = DesignConfig()  # V = 1 m/s, gamma = 0, t_sp = 0.4 s
    Ad, Bd, Cm, Cr, _ = linearize(cfg, 0.0)
    w = H2Weights(**{**DEFAULT_WEIGHTS.__dict__, "state": (0.0,) * 6 + (1.0,) * 3 + (0.0, 0.0, yaw_weight),
                     "integrator": 0.0})
    return h2_plant(Ad, Bd, Cm, Cr, cfg.schedule, w), cfg.schedule


def test_ga_with_only_the_position_weighted_names_the_crab_mode():
    # Flying the same ground track with a heading offset psi and the sideslip v_y = -V psi that cancels
    # its drift is an equilibrium family: a mode at z = 1 that the position cost does not see. The
    # stabilizing solution does not exist; the H2 infimum (about 5.384) is approached, not attained.
    P, sch = ga_plant(0.0)
    with pytest.raises(SynthesisError) as exc:
        h2syn(P, sch.n_outputs, sch.n_inputs)
    msg = str(exc.value)
    assert exc.value.condition == "unit-circle zero"
    assert "control Riccati equation" in msg and "mode z = 1+0j" in msg
    assert "states 11, 27, 1, 17" in msg  # psi, v_y and their differentiator copies
    # independent evidence: PBH on the lifted pair, and scipy's DARE of the lifted problem
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, sch.n_outputs, sch.n_inputs)
    lifted = _lift_at(list(A), list(B2), list(C1), list(D12), 0)
    assert pbh_unit_circle(*lifted) < 1e-10
    Ab, Bb, Cb, Db = lifted
    # scipy either refuses or returns a solution whose loop keeps a multiplier at the circle (measured: it
    # returns one with radius 1 - 2.5e-8); either way no stabilizing solution, and the check sits outside the try
    try:
        X = sla.solve_discrete_are(Ab, Bb, Cb.T @ Cb, Db.T @ Db, s=Cb.T @ Db)
    except np.linalg.LinAlgError:
        X = None
    if X is not None:
        F = -np.linalg.solve(Db.T @ Db + Bb.T @ X @ Bb, Bb.T @ X @ Ab + Db.T @ Cb)
        scipy_radius = np.max(np.abs(np.linalg.eigvals(Ab + Bb @ F)))
        assert scipy_radius > 1 - 1e-6, scipy_radius  # not really stabilizing
    # ... and the condition named is the only one that fails: (A, B2) is stabilizable
    assert np.all(np.abs(np.linalg.eigvals(Ab + Bb @ (-np.linalg.pinv(Bb) @ Ab))) < 1)  # B_bar full row rank
    # the position cost is positive, hence D12 full rank: nothing else to blame
    assert all(np.linalg.matrix_rank(D12[k]) == sch.n_inputs for k in range(P.h))


@pytest.mark.parametrize("yaw_weight", [1e-3])  # one point: 40 lifted DAREs of G_a take a few seconds
def test_ga_with_a_faint_yaw_weight_is_the_optimum(yaw_weight):
    P, sch = ga_plant(yaw_weight)
    res = assert_optimal(P, sch.n_outputs, sch.n_inputs)
    # The window from independent designs (scipy's lifted DAREs, tests.support.references) at a 10x weaker and a 10x
    # stronger yaw weight: a larger weight adds a nonnegative term to every controller's cost, so the optimum
    # cannot fall as the weight grows (measured 5.38427 and 5.39009, README 5.3843 and 5.3901)
    below, r_below, _, _ = lifted_dare_design(*ga_plant(yaw_weight / 10)[:1], sch.n_outputs, sch.n_inputs)
    above, r_above, _, _ = lifted_dare_design(*ga_plant(yaw_weight * 10)[:1], sch.n_outputs, sch.n_inputs)
    assert r_below < 1 and r_above < 1
    assert below < res.norm < above
    # approaching the infimum of the position-only problem from above: the steps shrink as the weight goes to 0
    assert res.norm - below < 0.2 * (above - res.norm)


# -- refinement and honest accuracy ------------------------------------------------------------
def well_conditioned_plant():
    """h = 1, both equations solved by doubling to round-off (residuals about 1e-16)."""
    return random_h2_plant(np.random.default_rng(5), 1, n=6, nw=5, nu=2, nz=3, ny=3), 3, 2


def filter_residual(P, ny, nu, Y):
    """||Y - Ric(Y)||_F / ||Y||_F of the h = 1 filter equation, written out."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (M[0] for M in partition(P, ny, nu))
    G = A @ Y @ C2.T + B1 @ D21.T
    rhs = A @ Y @ A.T + B1 @ B1.T - G @ np.linalg.solve(D21 @ D21.T + C2 @ Y @ C2.T, G.T)
    return np.linalg.norm(Y - rhs) / np.linalg.norm(Y)


def test_refinement_lowers_the_residual_and_a_bad_result_is_never_silent(monkeypatch):
    # A known error, not round-off: the doubling's solution scaled by 1 + 1e-3 before the sweep, on a plant the
    # doubling solves to 1e-16; measured residuals then 6.7e-5 (control) and 9.4e-5 (filter), 4.4e-4 written out
    P, ny, nu = well_conditioned_plant()
    exact = assert_optimal(P, ny, nu)
    assert exact.residuals.methods == ("doubling", "doubling")
    sda, newton = riccati_doubling._sda, riccati.MAX_NEWTON
    monkeypatch.setattr(riccati_doubling, "_sda", lambda *a, **k: (lambda X: None if X is None else X * (1 + 1e-3))(sda(*a, **k)))
    monkeypatch.setattr(riccati, "MAX_NEWTON", 0)

    def no_lifted_start(*args):  # else the lifted-DARE start, tried when the doubling's residual stays large, repairs it
        raise np.linalg.LinAlgError("lifted start disabled by the test")

    monkeypatch.setattr(riccati, "_start_lifted", no_lifted_start)
    with pytest.warns(AccuracyWarning) as record:
        raw = h2syn(P, ny, nu)
    texts = [str(w.message) for w in record]
    assert len(raw.residuals.warnings) == 2 and sorted(texts) == sorted(raw.residuals.warnings)
    assert raw.residuals.control_max > 1e-6 and raw.residuals.filter_max > 1e-6  # 1e10 above round-off
    for what, worst in (("control", raw.residuals.control_max), ("filter", raw.residuals.filter_max)):
        assert any(t.startswith(f"{what} Riccati equation: relative residual {worst:.2e} at tick 0 exceeds 1e-08")
                   for t in texts), texts
    # the reported residual is real: written out here, normalized by ||Y|| alone, it is at least as large
    assert filter_residual(P, ny, nu, raw.filter.Y[0]) >= raw.residuals.filter_max
    assert raw.norm > exact.norm * (1 + 1e-9)  # the unrefined controller is measurably worse (measured 6.4e-8)
    monkeypatch.setattr(riccati, "MAX_NEWTON", newton)  # the same damaged start, refined
    res = assert_optimal(P, ny, nu)  # no warning, residuals below 1e-10, the lifted-DARE optimum to 1e-9
    assert min(res.residuals.newton_steps) >= 1
    assert filter_residual(P, ny, nu, res.filter.Y[0]) < 1e-10


def test_residuals_per_tick_are_reported_and_serializable():
    P = random_h2_plant(np.random.default_rng(5), 4, n=5, nw=4, nu=2, nz=3, ny=3, sampled=sampling(4, 3))
    res = h2syn(P, 3, 2)
    r = res.residuals
    assert r.control.shape == (4,) and r.filter.shape == (4,)
    assert r.control_max == r.control.max() and r.filter_max == r.filter.max() < 1e-12
    # the control residual of tick k, written out independently, is at round-off too
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, 3, 2)
    for k in range(4):
        X1 = res.control.X[(k + 1) % 4]
        G = A[k].T @ X1 @ B2[k] + C1[k].T @ D12[k]
        rhs = A[k].T @ X1 @ A[k] + C1[k].T @ C1[k] - G @ np.linalg.solve(D12[k].T @ D12[k] + B2[k].T @ X1 @ B2[k], G.T)
        assert np.linalg.norm(res.control.X[k] - rhs) <= 1e-12 * np.linalg.norm(rhs)
    d = json.loads(json.dumps(r.as_dict()))
    assert len(d["control"]) == 4 and d["methods"] == {"control": "doubling", "filter": "doubling"}


# -- the right diagnosis -------------------------------------------------------------------------
def test_truly_unstabilizable_plant_with_a_square_d12_is_called_unstabilizable():
    # square D12 sends the doubling to the fallback; the uncontrollable multiplier 1.3^2 must be the one blamed
    P = random_h2_plant(np.random.default_rng(9), 2, n=4, nw=4, nu=2, nz=2, ny=3)
    A, B = P.A.copy(), P.B.copy()
    A[:, 0, :] = 0
    A[:, :, 0] = 0
    A[:, 0, 0] = 1.3
    B[:, 0, :] = 0
    P = PeriodicSS(A, B, P.C, P.D)
    with pytest.raises(SynthesisError, match=r"\(A, B2\) is not stabilizable: multiplier 1\.69\+0j ") as exc:
        h2syn(P, 3, 2)
    assert exc.value.condition == "stabilizable"
    Abar, Bbar, _, _ = P.lift(0)
    Bbar = Bbar[:, [j for j in range(Bbar.shape[1]) if j % 6 >= 4]]  # the control columns of each tick
    assert np.linalg.matrix_rank(np.hstack([Abar - 1.69 * np.eye(4), Bbar])) < 4


def test_unit_circle_mode_unseen_by_the_cost_is_named_with_its_evidence():
    th = 0.3
    A = np.array([[[np.cos(th), -np.sin(th), 0.0], [np.sin(th), np.cos(th), 0.0], [0.0, 0.0, 2.0]]])
    B = np.array([[[0.0], [1.0], [1.0]]])
    C = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]])  # sees only the unstable state 2
    D = np.array([[[0.0], [1.0]]])
    with pytest.raises(SynthesisError) as exc:
        solve_control_riccati(A, B, C, D)
    msg = str(exc.value)
    assert exc.value.condition == "unit-circle zero"
    assert "mode z = 0.955336+0.29552j (|z| = 1.000000000)" in msg and "states 1, 0" in msg
    assert "stabilizable" not in msg  # (A, B) is stabilizable: independent PBH below
    for z in np.linalg.eigvals(A[0]):
        assert np.linalg.matrix_rank(np.hstack([A[0] - z * np.eye(3), B[0]])) == 3
    assert pbh_unit_circle(A[0], B[0], C[0], D[0]) < 1e-12


def test_unit_circle_mode_the_noise_does_not_excite_is_named_for_the_filter():
    th = 0.7
    A = np.array([[[np.cos(th), -np.sin(th), 0.0], [np.sin(th), np.cos(th), 0.0], [0.0, 0.0, 0.5]]])
    B = np.array([[[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]])  # the noise reaches only state 2
    C = [np.array([[1.0, 0.0, 1.0]])]
    D = [np.array([[0.0, 1.0]])]
    with pytest.raises(SynthesisError, match=r"filter Riccati equation: no stabilizing solution: the noise does not "
                       r"excite the mode z = 0\.764842[+-]0\.644218j") as exc:
        solve_filter_riccati(A, B, C, D)
    assert exc.value.condition == "unit-circle zero"
    # independent: the mode is uncontrollable from the noise and observable from the measurement
    for z in np.linalg.eigvals(A[0]):
        if abs(abs(z) - 1) < 1e-9:
            assert np.linalg.matrix_rank(np.hstack([A[0] - z * np.eye(3), B[0]])) < 3
            assert np.linalg.matrix_rank(np.vstack([A[0] - z * np.eye(3), C[0]])) == 3


# -- input checks and module layout ---------------------------------------------------------------
@pytest.mark.parametrize("nmeas,ncon,match", [
    (True, 2, "nmeas = True must be an integer count, not a bool"),
    (3, np.True_, "ncon = np.True_ must be an integer count, not a bool|ncon = True must be an integer count"),
    (2.5, 2, "nmeas = 2.5 must be an integer"),
    (-1, 2, "nmeas = -1 is out of range"),
    (3, 6, "ncon = 6 is out of range"),
])
def test_bad_sizes_are_refused_by_name(nmeas, ncon, match):
    P = random_h2_plant(np.random.default_rng(1), 2, n=3, nw=4, nu=2, nz=2, ny=3)
    for method in ("riccati", "lmi"):
        with pytest.raises(InputError, match=match):
            h2syn(P, nmeas, ncon, method=method)


def test_h2_and_lmi_do_not_import_each_other():
    code = ("import sys, core.periodic.lmi; "
            "assert 'core.periodic.h2' not in sys.modules, 'core.periodic.lmi imported core.periodic.h2'; "
            "import core.periodic.plant; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=".")
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
    src = open("core/periodic/lmi.py").read()
    assert not re.search(r"^\s*(from core\.h2 import|import core\.h2\b)", src, re.M)
