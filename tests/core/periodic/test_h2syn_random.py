"""h2syn on random plants, 200 per class, against the lifted DAREs solved independently.

The reference is tests.support.references.lifted_dare_design: scipy's
solve_discrete_are of the lifted (time-invariant) problem (Eq. 13 applied to
the cost and, dually, to the noise), the gains by the current-estimator
formulas and the closed loop with its norm (Eq. 33) by hand; none of
core.periodic.riccati's code (condensation, period map, doubling, Joseph-form pass)
runs in it. For periods h <= 5 every phase has its own lifted DARE; for
the paper-sized plants (h = 20) phase 0 only, the other X_k and Y_k by the
plain recursions of Eq. 32 written out in the reference (40 DAREs with a
pencil of order 136 to 262 would take seconds per plant). Where scipy's
reordering fails at some phase ("the problem is very ill-conditioned", seen
on square_d12-32 at phase 3 while h2syn solved it with residual 3e-14), the
reference starts at the first phase where it does not (:func:`reference`).

Classes (each plant's seed is its own ``numpy.random.default_rng(seed)``,
so a failure names a reproducible plant, e.g. ``square_d12-17``):

- ``square_d12``: D12 square, so the cost with the cross term removed is 0
  and the doubling of the control equation cannot start (the fallback)
  unless A~ is stable; small sizes (h <= 5, n <= 6, up to 3 controls, so
  also more controls than states), which represent the class as well as
  large ones, and one seed in ten at the paper's sizes
  (core.periodic.random_plants.square_d12_plant, the plant the benchmark times).
- ``unseen``: a decoupled state with an unstable multiplier that the cost
  does not see (control), that the noise does not excite (filter), or both:
  a stabilizing solution exists, the doubling cannot find it. One plant in
  five has that multiplier on the unit circle instead (none exists:
  "unit-circle zero") and one in five has it out of the inputs' reach too
  (none exists: "stabilizable").
- ``near_singular_d21``: one sampled row of D21 within a relative distance
  10^-15 .. 10^-5 of the span of the others at one tick. Below 1e-13 the
  test's own SVD calls D21 rank deficient and h2syn must refuse it
  ("measurement noise full rank"); above 1e-11 it must solve it; in
  between either, but a refusal only as SynthesisError.
- ``paper_sized``: core.periodic.random_plants.paper_sized_plant (28 states, h = 20,
  the paper's sampling; the generator benchmarks/bench_h2syn.py times).

Where a solution exists: X_k and Y_k within RTOL = 1e-7 of the reference
(max entry difference over max entry, or over the largest squared entry of
C1, resp. B1, where the solution is about 0: more controls than states with
D12 square), the H2 norm within RTOL relative, the closed loop stable, and
the norm h2syn reports (from the Riccati solutions, core.periodic.h2.optimal_norm)
within GRAMIAN_RTOL = 1e-10 of the Gramian norm of the closed loop it built, or,
where that float64 Gramian is itself further off, within EXACT_RTOL = 1e-12 of
the Gramian computed in 40 digits (tests/support/references.exact_h2norm).
AccuracyWarnings are not errors here: the comparison decides. Where none exists: exactly SynthesisError with the
expected ``condition``. Any other exception fails the plant.

Measured runtime of this file: 802 tests in 57 s (58.8 s wall, 50.9 s CPU)
and, in a second run, 68 s (70.2 s wall, 55.5 s CPU) with
``PYTHONPATH=. nice -n 10 python3 -m pytest -q tests/core/periodic/test_h2syn_random.py``
on 2 cores at load average 4.6-6.0 from other jobs (21 Dec 2026); the 200
paper-sized plants take most of it (about 0.3 s each, the reference's
two lifted DAREs included), so all four classes keep 200 plants and the
paper-sized ones their 28 states.
"""

import warnings

import numpy as np
import pytest

from core.errors import AccuracyWarning, SynthesisError
from core.periodic.h2 import h2syn
from core.periodic.random_plants import paper_sized_plant, random_h2_plant, square_d12_plant
from core.periodic.systems import PeriodicSS, h2norm
from tests.support.references import exact_h2norm, lifted_dare_design

pytestmark = pytest.mark.slow  # 800 random plants: 35 to 70 s in all (each well under a second)

N = 200
#: relative tolerance on X_k, Y_k (max entry difference / max entry) and on the H2 norm
RTOL = 1e-7
#: relative tolerance of h2syn's norm against the Gramian of its own closed loop
GRAMIAN_RTOL = 1e-10
#: the norm against the closed loop's Gramian computed in 40 digits, where the float64 one is off by more than GRAMIAN_RTOL
EXACT_RTOL = 1e-12


def _sampling(rng, h, ny):
    """Every channel sampled at tick 0; from tick 1 on, each channel at random (multi-rate)."""
    s = np.ones((h, ny))
    if h > 1:
        s[1:] = rng.random((h - 1, ny)) < 0.6
    return s


def _small(rng, **fixed):
    """Sizes of a small random plant: h 1..5, n 2..6, the rest 1..3 (nw >= ny, so D21 can have full row rank)."""
    size = dict(h=int(rng.integers(1, 6)), n=int(rng.integers(2, 7)), nu=int(rng.integers(1, 4)), ny=int(rng.integers(1, 4)))
    size.update(fixed)
    size["nz"] = size["nu"] + int(rng.integers(1, 4))
    size["nw"] = size["ny"] + int(rng.integers(0, 3))
    return size


# -- the classes: (plant, nmeas, ncon, expected condition or None) ---------------------------------
def square_d12(seed):
    rng = np.random.default_rng(seed)
    if seed % 10 == 0:  # one in ten at the paper's sizes: the plant whose fallback benchmarks/bench_h2syn.py times
        return square_d12_plant(rng), 16, 4, None
    sz = _small(rng)
    sz["nz"] = sz["nu"]
    P = random_h2_plant(rng, sz["h"], sz["n"], sz["nw"], sz["nu"], sz["nz"], sz["ny"],
                        sampled=_sampling(rng, sz["h"], sz["ny"]), radius=float(rng.uniform(0.5, 2.0)))
    return P, sz["ny"], sz["nu"], None


def unseen(seed):
    rng = np.random.default_rng(seed)
    sz = _small(rng, n=int(rng.integers(3, 7)))
    h, ny, nu, nz, nw = sz["h"], sz["ny"], sz["nu"], sz["nz"], sz["nw"]
    P = random_h2_plant(rng, h, sz["n"], nw, nu, nz, ny, sampled=_sampling(rng, h, ny), radius=float(rng.uniform(0.5, 1.5)))
    A, B, C = P.A.copy(), P.B.copy(), P.C.copy()
    a = rng.uniform(0.5, 2.0, h) * rng.choice([-1.0, 1.0], h)
    variant = seed % 5  # 0 cost, 1 noise, 2 both; 3 on the unit circle; 4 out of reach too
    growth = 1.0 if variant == 3 else float(rng.uniform(1.05, 3.0))
    a *= (growth / np.prod(np.abs(a))) ** (1.0 / h)  # multiplier prod(a) of modulus ``growth``
    A[:, 0, :] = 0.0
    A[:, :, 0] = 0.0
    A[:, 0, 0] = a
    if variant in (0, 2, 3, 4):
        C[:, :nz, 0] = 0.0  # the cost does not see state 0
    if variant in (1, 2):
        B[:, 0, :nw] = 0.0  # the noise does not excite it
    if variant == 4:
        B[:, 0, nw:] = 0.0  # nor can the input move it
    expected = {3: "unit-circle zero", 4: "stabilizable"}.get(variant)
    return PeriodicSS(A, B, C, P.D), ny, nu, expected


def near_singular_d21(seed):
    rng = np.random.default_rng(seed)
    sz = _small(rng, ny=int(rng.integers(2, 4)))
    h, ny, nu, nz, nw = sz["h"], sz["ny"], sz["nu"], sz["nz"], sz["nw"]
    sampled = _sampling(rng, h, ny)
    k = int(rng.integers(0, h))
    sampled[k, :2] = 1.0  # at least two sampled rows at tick k
    P = random_h2_plant(rng, h, sz["n"], nw, nu, nz, ny, sampled=sampled, radius=float(rng.uniform(0.5, 1.5)))
    D = P.D.copy()
    rows = np.flatnonzero(sampled[k]) + nz
    D21 = D[k, rows, :nw]
    last = rng.standard_normal(len(rows) - 1) @ D21[:-1]  # in the span of the other rows
    sigma = 10.0 ** rng.uniform(-15, -5)
    noise = rng.standard_normal(nw)
    D21[-1] = last + sigma * np.linalg.norm(last) * noise / np.linalg.norm(noise)
    D[k, rows, :nw] = D21
    # the test's own rank decision, by the smallest singular value relative to the largest
    sv = np.linalg.svd(D21, compute_uv=False)
    rel = sv[-1] / sv[0]
    expected = "measurement noise full rank" if rel < 1e-13 else (None if rel > 1e-11 else "either")
    return PeriodicSS(P.A, P.B, P.C, D), ny, nu, expected


def paper_sized(seed):
    return paper_sized_plant(np.random.default_rng(seed)), 16, 4, None


CLASSES = {"square_d12": square_d12, "unseen": unseen, "near_singular_d21": near_singular_d21,
           "paper_sized": paper_sized}


def check(cls: str, seed: int):
    """h2syn on plant ``cls``-``seed`` against the reference; returns h2syn's result or its SynthesisError."""
    P, ny, nu, expected = CLASSES[cls](seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # the accuracy is checked below, against the reference
        try:
            res = h2syn(P, ny, nu)
        except SynthesisError as exc:
            assert type(exc) is SynthesisError
            assert expected is not None, f"{cls}-{seed}: refused a plant with a stabilizing solution: {exc}"
            if expected != "either":
                assert exc.condition == expected, f"{cls}-{seed}: {exc.condition!r}, expected {expected!r}: {exc}"
            return exc
    assert expected in (None, "either"), f"{cls}-{seed}: solved, but {expected!r} fails"
    j, (norm, radius, X, Y) = reference(P, ny, nu)
    Xs, Ys = np.roll(res.control.X, -j, axis=0), np.roll(res.filter.Y, -j, axis=0)
    assert radius < 1 and res.closed_loop.spectral_radius() < 1, f"{cls}-{seed}"
    # relative to the solution, or to the weight it is built from where the solution is ~0 (nu >= n, square D12)
    nz, nw = P.noutputs - ny, P.ninputs - nu
    ex = np.abs(Xs - X).max() / max(np.abs(X).max(), np.abs(P.C[:, :nz]).max() ** 2)
    ey = np.abs(Ys - Y).max() / max(np.abs(Y).max(), np.abs(P.B[:, :, :nw]).max() ** 2)
    en = abs(res.norm - norm) / norm
    assert max(ex, ey, en) <= RTOL, f"{cls}-{seed}: X {ex:.1e}, Y {ey:.1e}, norm {en:.1e} (methods {res.residuals.methods})"
    # the norm from the Riccati solutions (core.periodic.h2.optimal_norm) against the Gramian of the closed loop it built:
    # the float64 Gramian (core.periodic.systems.h2norm) to GRAMIAN_RTOL, or, where that Gramian itself loses digits,
    # the 40-digit one (tests/support/references.exact_h2norm) to EXACT_RTOL. On unseen-132 (Y ~ 4e4) h2norm is 1.3e-10 off the
    # 40-digit value and the Riccati formula 4e-14.
    gram = h2norm(res.closed_loop)
    if abs(res.norm - gram) > GRAMIAN_RTOL * gram:
        exact = exact_h2norm(res.closed_loop)
        assert abs(res.norm - exact) <= EXACT_RTOL * exact, (
            f"{cls}-{seed}: norm {res.norm!r}, closed-loop Gramian {gram!r}, in 40 digits {exact!r}")
    return res


def reference(P, ny, nu):
    """(j, lifted_dare_design of P shifted to start at tick j): every phase's DARE for short periods, phase j's
    and the recursions for long ones or when scipy's reordering fails at some phase (j the first phase it does not)."""
    if P.h <= 5:
        try:
            return 0, lifted_dare_design(P, ny, nu)
        except (ValueError, np.linalg.LinAlgError):  # scipy: "Reordering of (A, B) failed" at some phase
            pass
    for j in range(P.h):
        try:
            return j, lifted_dare_design(P.shift(j), ny, nu, every_phase=False)
        except (ValueError, np.linalg.LinAlgError):
            continue
    raise AssertionError("scipy's DARE of the lift fails at every phase")  # never seen: the test's own failure


@pytest.mark.parametrize("seed", range(N))
@pytest.mark.parametrize("cls", list(CLASSES))
def test_h2syn_matches_the_lifted_dares_or_names_the_failed_condition(cls, seed):
    check(cls, seed)


def test_the_classes_exercise_the_fallback_and_the_refusals():
    """The generators do what the classes claim: the fallback runs, and each refusal occurs."""
    res = check("square_d12", 0)
    assert res.control.method == "lifted DARE"
    assert check("unseen", 0).control.method == "lifted DARE"
    assert check("unseen", 1).filter.method == "lifted DARE"
    assert check("unseen", 3).condition == "unit-circle zero"
    assert check("unseen", 4).condition == "stabilizable"
    conditions = {getattr(check("near_singular_d21", s), "condition", None) for s in range(20)}
    assert {"measurement noise full rank", None} <= conditions
    assert res.control.X.shape == (20, 28, 28)  # seed 0: the paper-sized square-D12 plant


def test_near_singular_d21_128_doubling_inaccurate_takes_the_fallback():
    """Found by this file: D21 at tick 1 of this plant has relative singular value 1.6e-11; the filter's
    doubling returned a stabilizing Y with residual 0.13 that Newton could not repair (norm 71.9 against
    the lifted DAREs' 13.06). The lifted-DARE start is now tried too and kept."""
    res = check("near_singular_d21", 128)
    assert res.filter.method == "lifted DARE" and res.filter.residual < 1e-10
