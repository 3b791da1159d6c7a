"""Repeated ticks in the Riccati fast path: runs found bit for bit, composed by repeated squaring.

The paper's G_a repeats ticks 1 to h-1 (the slow channels are sampled at tick 0 only), and
core.periodic.riccati condenses each run once and composes it as one power of its map. Checked
against the tick maps applied one at a time (numpy.linalg.solve, no composition) and, for the
whole synthesis, against the lifted DAREs of tests/support/references.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from core.periodic import riccati
from core.periodic.h2 import h2syn
from core.periodic.systems import PeriodicSS
from tests.support.references import lifted_dare_design


def _repeating_plant(seed: int, h: int = 9):
    """A random h2syn plant (4 states, 2 controls, 3 measurements) whose ticks 1..h-1 are one tick repeated."""
    rng = np.random.default_rng(seed)
    n, nw, nu, nz, ny = 4, 3, 2, 3, 3

    def tick():
        return (rng.standard_normal((n, n)) / np.sqrt(n), rng.standard_normal((n, nw + nu)),
                rng.standard_normal((nz + ny, n)), rng.standard_normal((nz + ny, nw + nu)))

    first, rest = tick(), tick()
    mats = [first] + [rest] * (h - 1)
    A, B, C, D = (np.stack([m[i] for m in mats]) for i in range(4))
    D[:, :nz, :nw] = 0.0  # D11 = 0
    D[:, nz:, nw:] = 0.0  # D22 = 0
    C[1:, nz + 2] = 0.0  # the last measurement sampled at tick 0 only
    D[1:, nz + 2] = 0.0
    return PeriodicSS(A, B, C, D), ny, nu


def _solver_data(P, ny, nu):
    A, B, C, D = P.A, P.B[:, :, -nu:], P.C[:, :-ny], P.D[:, :-ny, -nu:]
    Bl, Cl, Dl = list(B), list(C), list(D)
    padded = riccati._padded([(A, Bl, Cl, Dl)])
    return padded


def test_runs_of_equal_ticks_are_found_and_only_those():
    P, ny, nu = _repeating_plant(0)
    padded = _solver_data(P, ny, nu)
    assert riccati._distinct(padded).tolist() == [0] + [1] * (P.h - 1)
    A = P.A.copy()
    A[5, 0, 0] += 1e-15 * max(1.0, abs(A[5, 0, 0]))  # one tick off by round-off is a different tick
    B, C, D = P.B[:, :, -nu:], P.C[:, :-ny], P.D[:, :-ny, -nu:]
    Bl, Cl, Dl = list(B), list(C), list(D)
    rep = riccati._distinct(riccati._padded([(A, Bl, Cl, Dl)]))
    assert rep.tolist() == [0, 1, 1, 1, 1, 5, 6, 6, 6]


@pytest.mark.parametrize("h", [2, 5, 7, 9, 12, 20, 33])
def test_the_period_map_of_a_run_is_the_ticks_applied_one_by_one(h):
    rng = np.random.default_rng(h)
    P, ny, nu = _repeating_plant(h, h=h)
    padded = _solver_data(P, ny, nu)
    rep = riccati._distinct(padded)
    At, Bt, Ht, m = (M[0] if M.ndim == 4 else M for M in riccati._condense(padded, rep))
    A, G, H = (M[0] for M in riccati._period_map(riccati._condense(padded, rep), rep))
    for _ in range(3):
        R = rng.standard_normal((P.n, P.n))
        X = R @ R.T
        Y = X
        for k in range(h - 1, -1, -1):  # X_0 = map_0(map_1(... map_{h-1}(X_h)))
            Bk = Bt[k, :, :m[k]]
            Y = Ht[k] + At[k].T @ Y @ np.linalg.solve(np.eye(P.n) + Bk @ Bk.T @ Y, At[k])
        once = H + A.T @ X @ np.linalg.solve(np.eye(P.n) + G @ X, A)
        np.testing.assert_allclose(once, Y, rtol=1e-10, atol=1e-10 * np.abs(Y).max())


@pytest.mark.parametrize("seed", range(4))
def test_h2syn_of_a_repeating_plant_matches_the_lifted_dares(seed):
    P, ny, nu = _repeating_plant(10 + seed, h=12)
    res = h2syn(P, ny, nu)
    assert res.control.method == "doubling" and res.filter.method == "doubling"
    norm, _radius, X, Y = lifted_dare_design(P, ny, nu)
    assert res.norm == pytest.approx(norm, rel=1e-9)
    np.testing.assert_allclose(res.control.X, X, rtol=1e-8, atol=1e-9 * np.abs(X).max())
    np.testing.assert_allclose(res.filter.Y, Y, rtol=1e-8, atol=1e-9 * np.abs(Y).max())
