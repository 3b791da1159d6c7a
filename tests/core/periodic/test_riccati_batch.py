"""Plants solved together (core.periodic.h2.h2syns, core.periodic.riccati's batches) against each alone.

The fast path runs on arrays stacked over the problems of a batch; each problem alone is a
batch of one, and tests/core/periodic/test_h2*.py check those against the lifted DAREs. Here: a batch gives
every plant the result it gets alone (to round-off), keeps the order, gives a plant without a
solution its own error, survives a factorization that fails inside the batch, and a design
family designed in batches equals its grid points designed one by one.
"""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import SynthesisError
from core.periodic import riccati, riccati_doubling
from core.periodic.h2 import h2syn, h2syns
from core.periodic.random_plants import paper_sized_plant, random_h2_plant, square_d12_plant
from core.periodic.systems import PeriodicSS

#: relative agreement of a plant solved in a batch with the same plant alone
RTOL = 1e-12


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def assert_same(batched, alone) -> None:
    K, R = batched.controller, alone.controller
    for name in ("A", "B", "C", "D"):
        assert _rel(getattr(K, name), getattr(R, name)) <= RTOL, name
    assert _rel(batched.control.X, alone.control.X) <= RTOL
    assert _rel(batched.filter.Y, alone.filter.Y) <= RTOL
    assert batched.norm == pytest.approx(alone.norm, rel=RTOL)
    assert batched.residuals.methods == alone.residuals.methods


@pytest.fixture
def batch_sizes(monkeypatch):
    """The number of problems of each batch the fast path ran."""
    seen: list[int] = []
    real = riccati_doubling._fast_batch

    def recording(padded, *args):
        seen.append(padded.A.shape[0])
        return real(padded, *args)

    monkeypatch.setattr(riccati_doubling, "_fast_batch", recording)
    return seen


def _unstabilizable(P: PeriodicSS, nw: int) -> PeriodicSS:
    """P with a multiplier 2 in state 0 that neither the noise nor the input reaches (same sizes as P)."""
    A, B = P.A.copy(), P.B.copy()
    A[:, 0, :] = 0.0
    A[:, :, 0] = 0.0
    A[:, 0, 0] = 2.0 ** (1.0 / P.h)
    B[:, 0, :] = 0.0
    return PeriodicSS(A, B, P.C, P.D)


def test_paper_sized_plants_in_one_batch_equal_each_alone(batch_sizes):
    plants = [paper_sized_plant(np.random.default_rng(seed)) for seed in range(5)]
    together = h2syns(plants, 16, 4)
    assert batch_sizes == [5, 5]  # the control and the filter equations, each one batch of all five
    for P, res in zip(plants, together):
        assert_same(res, h2syn(P, 16, 4))


def test_a_batch_keeps_the_order_and_gives_each_failure_its_own_error(batch_sizes):
    rng = np.random.default_rng(7)
    sizes = dict(h=4, n=5, nw=4, nu=2, nz=3, ny=2)
    good = [random_h2_plant(rng, **sizes) for _ in range(3)]
    bad = _unstabilizable(good[1], sizes["nw"])
    small = h2syns([good[0], bad, good[1], good[2]], 2, 2)
    with pytest.raises(SynthesisError) as alone:
        h2syn(bad, 2, 2)
    assert isinstance(small[1], SynthesisError) and str(small[1]) == str(alone.value)
    assert small[1].condition == alone.value.condition == "stabilizable"
    for i, P in ((0, good[0]), (2, good[1]), (3, good[2])):
        assert_same(small[i], h2syn(P, 2, 2))
    assert 3 in batch_sizes  # the three good plants' control equation ran as one batch
    square = square_d12_plant(np.random.default_rng(3))  # other sizes than the next: its own batch
    fallback = h2syns([square, paper_sized_plant(np.random.default_rng(1))], 16, 4)
    assert fallback[0].residuals.methods[0] == "lifted DARE"
    assert_same(fallback[0], h2syn(square, 16, 4))
    assert_same(fallback[1], h2syn(paper_sized_plant(np.random.default_rng(1)), 16, 4))


@pytest.mark.parametrize("step, sizes", [
    ("_compose_tick", [3, 1, 1, 1, 3]),  # in the period map: the batch fails, then each plant alone
    ("_lu_solve", [3, 3]),  # in the doubling (these plants have no runs of equal ticks): each plant's doubling alone
])
def test_a_factorization_failing_inside_a_batch_sends_each_problem_through_alone(monkeypatch, batch_sizes, step, sizes):
    plants = [paper_sized_plant(np.random.default_rng(seed)) for seed in (11, 12, 13)]
    alone = [h2syn(P, 16, 4) for P in plants]
    real, calls = getattr(riccati_doubling, step), []

    def failing_first(*args):
        calls.append(len(args[0][0]) if step == "_compose_tick" else len(args[0]))
        if len(calls) == 1:
            raise np.linalg.LinAlgError("injected failure in the batch")
        return real(*args)

    monkeypatch.setattr(riccati_doubling, step, failing_first)
    batch_sizes.clear()
    together = h2syns(plants, 16, 4)
    assert calls[0] == 3 and batch_sizes == sizes
    for res, ref in zip(together, alone):
        assert res.residuals.methods == ("doubling", "doubling")  # alone, the fast path worked
        assert_same(res, ref)


def test_plants_whose_doubling_converges_at_different_steps_equal_each_alone():
    # spectral radii from 0.3 to 3: the doubling needs from a few to many steps
    rng = np.random.default_rng(21)
    plants = [random_h2_plant(rng, 6, 6, 5, 2, 4, 3, radius=r) for r in (0.3, 1.0, 3.0, 1.5)]
    for P, res in zip(plants, h2syns(plants, 3, 2)):
        assert_same(res, h2syn(P, 3, 2))


def test_the_family_designed_in_batches_equals_its_grid_points_designed_one_by_one(monkeypatch):
    from core.multirate.local_design import design_local
    from core.rotorcraft.design import DesignConfig, design_family, linearize

    cfg = DesignConfig(speed=1.0, alpha_grid_deg=(-10.0, 0.0, 5.0, 10.0, 20.0))
    whole = design_family(cfg, cache=False)
    monkeypatch.setattr(riccati, "BATCH_TICKS", 2 * cfg.schedule.h)  # two grid points a batch
    steps: list[str] = []
    chunked = design_family(cfg, cache=False, progress=lambda f, s: steps.append(s))
    assert sum("designed" in s for s in steps) == 3  # batches of 2, 2 and 1
    for a, K1, K2 in zip(cfg.alphas, whole.controllers, chunked.controllers):
        Ad, Bd, Cm, Cr, _tr = linearize(cfg, float(a))
        K = design_local(Ad, Bd, Cm, Cr, cfg.schedule, cfg.weights).C_K
        for name in ("A", "B", "C", "D"):
            assert _rel(getattr(K1, name), getattr(K, name)) <= RTOL
            assert _rel(getattr(K2, name), getattr(K, name)) <= RTOL
    np.testing.assert_allclose(whole.norms, chunked.norms, rtol=RTOL)
