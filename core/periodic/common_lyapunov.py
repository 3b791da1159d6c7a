"""Common periodic Lyapunov certificates for large families: a structure-exploiting barrier method.

The problem (Bittanti & Colaneri, "Periodic Systems", Springer 2009, ch. 3;
the family form of de Souza & Trofino, IJC 73(8), 2000). Systems i = 1..N
share the period h; split the period into J blocks of s = h / J ticks and let

    M_ij = A^(i)_{(j+1)s-1} ... A^(i)_{js+1} A^(i)_{js}

be the transition of system i over block j. A common certificate at the
per-tick rate rho is X_0 .. X_{J-1} > 0 (X_J = X_0) with

    rho^(2s) X_j - M_ij' X_{j+1} M_ij > 0        for all i, j.            (1)

J = h is the per-tick periodic Lyapunov inequality (core.periodic.lmi.certify_family's
form); J = 1 is the lifted one, a single X_0 common to the N monodromy
matrices. (1) for J blocks implies (1) for every divisor of J: chaining the
inequalities over the blocks of a coarser split gives them there too. So J =
1 is the weakest form. (The proofs of infeasibility below hold within a scale
range around a J-dependent Y, so they do not carry over from one J to another.)

Method. For fixed rho, in working coordinates x = T_j z with T_j' Y_j T_j =
I (Y_j the mean over the systems of their own periodic Lyapunov matrices:
the raw states, integrators, differentiators and controller states, differ
in scale by orders of magnitude), the phase-I problem

    maximize t   subject to   G_ij = rho^(2s) X_j - M_ij' X_{j+1} M_ij - t I >= 0,
                              I <= X_j <= kappa I,                                   (3)

has t > 0 exactly when (1) has a solution with Y_j <= X_j <= kappa Y_j in the
original coordinates. X_j >= I fixes the scale of the homogeneous problem;
the upper bound makes the feasible set bounded, so that (3) has an optimum
and multipliers: without it, singular solutions of the non-strict
inequalities (a subspace invariant under all the M_ij) let the barrier run
off to infinity even when (1) has no solution. (3) is solved by the barrier
method (Boyd & Vandenberghe, "Convex Optimization", 2004, Sec. 11.3):
Newton steps with a backtracking line search on

    phi(X, t) = -tau t - sum_ij log det G_ij - sum_j log det (X_j - I) - sum_j log det (kappa I - X_j),

tau multiplied by ``TAU_FACTOR`` after each centring. Two outcomes, each with
its own proof, re-checked on the original data by eigenvalues, not taken from
the iteration:

- an iterate with t > 0: X satisfies (1); :func:`contraction` recomputes the
  rate it proves, max_ij lambda_max(X_j^{-1} M_ij' X_{j+1} M_ij)^(1/(2s));
- multipliers Z_ij = G_ij^{-1} >= 0 (tried at every step) whose bound on the
  optimum of (3) is negative (:func:`alternative_bound`, weak duality): then
  no X with Y_j <= X_j <= kappa Y_j satisfies (1) at this rho. At a centre
  the bound is within theta / tau of the optimum, theta = (N + 2) J n.

So "none exists" always means within the scale range kappa (``KAPPA`` =
1e3). On the helicopter's family (21 loops of 56 states, h = 20, J = 1),
certificates are found within 1e-4 of the rates proven impossible at
kappa = 1e3; at kappa = 1e4 the proofs near the boundary take three times
the Newton steps, at 1e6 none completes in 150 steps.

Where it is fast: the Newton system. In svec coordinates (off-diagonal entries
scaled by sqrt 2, so that svec(A)' svec(B) = tr(A B)) the Hessian of
-log det G_ij couples X_j and X_{j+1} through symmetric Kronecker products
K (x)_s K with K one of W, M W M', W M' (W = G_ij^{-1}). The sum over the N
systems of K_i (x)_s K_i is one matrix product, U' U with U the N x n^2
matrix of the vec(K_i), gathered into the n(n+1)/2 square svec block. The
Hessian is block-cyclic tridiagonal (X_j meets only X_{j-1} and X_{j+1}) with
a border (t); above ``MAX_DENSE`` unknowns it is factorized block by block,
X_0 .. X_{J-2} eliminated in order so that fill appears only in the last
block row. A general SDP solver (Clarabel through cvxpy) treats each cone's
scaling as a dense block of the KKT system and each M' X M as a dense linear
map, which at the helicopter's size (21 systems of 56 states, h = 20) does
not fit in memory even for J = 1 (benchmarks/bench_certificate.py).

Where it is weak: the Newton system's blocks take 2 J (n(n+1)/2)^2 doubles
(J = 1: 20 MB at n = 56; J = h = 20: 0.8 GB, 3.4 GB at the peak of a solve)
and their factorization about J (8/3) (n(n+1)/2)^3 flops (J = 20: 9 s per
Newton step, 28 steps to the helicopter's first certificate); see
``MAX_UNKNOWNS``. Near the optimal rho
(the boundary between the two outcomes) the barrier's Hessian reaches
condition numbers of 1e15 and more, the Newton steps lose accuracy and
their number grows; a solve that reaches ``max_newton`` decides nothing, and
the bisection stops there and says so.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg as sla

from core.errors import InputError
from core.periodic.systems import PeriodicSS

__all__ = [
    "KAPPA",
    "MAX_UNKNOWNS",
    "Certificate",
    "common_certificate",
    "family_arrays",
    "unstable_member",
    "Phase1Result",
    "block_transitions",
    "contraction",
    "alternative_bound",
    "phase1",
]

#: The scale range Y_j <= X_j <= KAPPA Y_j searched by :func:`phase1` (its Newton systems' condition grows as KAPPA^2).
KAPPA = 1e3
#: The largest number of unknowns J n(n+1)/2 of the Newton system: its blocks take 2 J (n(n+1)/2)^2 doubles
#: (J = h = 20, n = 56: 0.8 GB; with its factors and work arrays that solve peaked at 3.4 GB), its factorization
#: about J (8/3) (n(n+1)/2)^3 flops (2e11 there, 9 s a Newton step).
MAX_UNKNOWNS = 40_000
#: Up to this many unknowns the Newton system is factorized whole (dense Cholesky); above, block by block.
MAX_DENSE = 4_000
_SQRT2 = np.sqrt(2.0)
#: The barrier weight tau grows by this factor after each centring that did not prove (2).
TAU_FACTOR = 10.0


@dataclass(frozen=True)
class Phase1Result:
    """Result of :func:`phase1` at one rho.

    target: the rho asked for. solvable: True when X satisfies (1) (checked by :func:`contraction`);
    False when Z proves that no X_j with Y_j <= X_j <= kappa Y_j satisfies
    (1) (checked by :func:`alternative_bound`); None when neither was reached
    within the iteration limit. X: (J, n, n) or None; Z: (N, J, n, n) or
    None; Y: (J, n, n), the members' mean Lyapunov matrices that fix the
    coordinates and the scale (module docstring); all in the original
    coordinates. rho: the per-tick rate X proves (<= the rho asked for), or
    None. bound: the upper bound on t that Z proves (< 0), or None.
    newton_steps, seconds: the cost.
    """

    target: float
    solvable: bool | None
    X: np.ndarray | None
    Z: np.ndarray | None
    Y: np.ndarray
    rho: float | None
    bound: float | None
    kappa: float
    newton_steps: int
    seconds: float


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`common_certificate` and of core.periodic.lmi.certify_family.

    found: True when X_j > 0 common to all systems were found with
    M_ij' X_{j+1} M_ij <= rho^(2s) X_j for every system and block, rho < 1.
    rho: the per-tick contraction rate verified a posteriori from the X_j
    returned (:func:`contraction`); rate = rho^h, the guaranteed decrease of
    the X-norm over one period (every frozen system's multipliers satisfy
    |lambda| <= rate); margin = 1 - rate (> 0 when found). None of these are
    set when nothing was found. lower_bound: max over the systems of
    (spectral radius)^(1/h): no common certificate can have a smaller rho.
    excluded_below: a larger such bound when one was proven by multipliers
    (:func:`alternative_bound`, within the scale range of ``kappa``), else
    None. P: (J, n, n) or None. blocks: J, the Lyapunov matrices per period
    (h: one per tick; 1: the lifted, one per period). message: in words.
    solves: one record per feasibility problem of the bisection
    (core.periodic.lmi.SolveInfo or :class:`Phase1Result`).
    """

    found: bool
    rho: float | None
    rate: float | None
    margin: float | None
    lower_bound: float
    P: np.ndarray | None
    message: str
    solves: list = field(default_factory=list)
    blocks: int | None = None
    excluded_below: float | None = None
    kappa: float | None = None


def family_arrays(systems, who: str) -> tuple[np.ndarray, np.ndarray]:
    """The (N, h, n, n) stack of the systems' A_k and their spectral radii, after checking the list."""
    systems = list(systems)
    if not systems:
        raise InputError(f"{who}: the list of closed-loop systems is empty")
    for i, s in enumerate(systems):
        if not isinstance(s, PeriodicSS):
            raise InputError(f"{who}: system {i} is a {type(s).__name__}, not a PeriodicSS")
        if (s.n, s.h) != (systems[0].n, systems[0].h):
            raise InputError(
                f"{who}: system {i} has n = {s.n}, h = {s.h}; system 0 has n = {systems[0].n}, h = {systems[0].h}"
            )
    return np.stack([np.asarray(s.A, dtype=float) for s in systems]), np.array([s.spectral_radius() for s in systems])


def unstable_member(radii: np.ndarray, h: int, rho_max: float) -> str | None:
    """The message for a family with a member that is not stable at rho_max, else None."""
    worst = int(np.argmax(radii))
    if radii[worst] ** (1.0 / h) < rho_max:
        return None
    return f"no common certificate: system {worst} is itself not stable (largest multiplier modulus {radii[worst]:.6g} >= 1)"


def _kind(J: int, h: int) -> str:
    if J == h:
        return "one Lyapunov matrix per tick"
    if J == 1:
        return "lifted: one Lyapunov matrix per period"
    return f"{J} Lyapunov matrices per period"


def _within(kappa: float) -> str:
    return f"within a factor {kappa:g} of the members' mean Lyapunov matrix"


def common_certificate(
    systems,
    blocks: int = 1,
    tol: float = 1e-4,
    rho_max: float = 1.0 - 1e-9,
    kappa: float = KAPPA,
    max_newton: int = 300,
    bisect: bool = True,
) -> Certificate:
    """Common Lyapunov certificate (1) for a family, the smallest rho by bisection, with proofs both ways.

    systems: PeriodicSS with the same n and h (the frozen-alpha closed loops).
    blocks: J, a divisor of h (1: the lifted certificate, h: per tick; the
    Newton system has J n(n+1)/2 unknowns, see ``MAX_UNKNOWNS``). The
    bisection runs on the per-tick rate between the spectral lower bound and
    rho_max, to ``tol``; at each rho :func:`phase1` either finds X (the
    upper end moves to the rate X proves) or proves with multipliers that no
    X with Y_j <= X_j <= kappa Y_j exists (the lower end moves, reported as
    ``excluded_below``), or runs out of Newton steps (the bisection stops
    there and says so). bisect=False stops after the first solve, at
    rho_max: the rate reported is then the one the first X found proves
    (one solve instead of about ten, for large J).
    """
    A, radii = family_arrays(systems, "common_certificate")
    if not 0 < tol < 1 or not 0 < rho_max <= 1:
        raise InputError(f"common_certificate: need 0 < tol < 1 and 0 < rho_max <= 1, got tol = {tol}, rho_max = {rho_max}")
    N, h, n, _ = A.shape
    if blocks < 1 or h % blocks:
        raise InputError(f"common_certificate: blocks = {blocks} must divide the period h = {h}")
    J, s = blocks, h // blocks
    lower = float(radii.max() ** (1.0 / h))
    worst = int(np.argmax(radii))
    none: dict[str, Any] = dict(found=False, rho=None, rate=None, margin=None, lower_bound=lower, P=None, blocks=J, kappa=kappa)
    msg = unstable_member(radii, h, rho_max)
    if msg:
        return Certificate(message=msg, **none)
    M = block_transitions(A, J)
    solves: list[Phase1Result] = []
    first = phase1(M, rho_max, s, kappa=kappa, max_newton=max_newton)
    solves.append(first)
    what = f"{N} systems ({_kind(J, h)})"
    # within phase1's 1e-9 acceptance of rho_max = 1, but not a proof
    if first.solvable and first.rho is not None and first.rho >= 1:
        first = solves[-1] = dataclasses.replace(first, solvable=None, X=None, rho=None)
    if not first.solvable:
        why = (f"multipliers prove that none exists at rho = {rho_max:g} {_within(kappa)}" if first.solvable is False
               else f"undecided after {first.newton_steps} Newton steps at rho = {rho_max:g}")
        return Certificate(
            message=(f"no common Lyapunov certificate found for the {what}: {why} (every one is stable: "
                     f"largest multiplier modulus {radii[worst]:.6g}, system {worst})"),
            solves=solves, excluded_below=rho_max if first.solvable is False else None, **none,
        )
    assert first.rho is not None  # solvable: phase1 set the rate it proves
    best, hi, lo, proven, stalled = first, first.rho, lower, None, False
    while bisect and hi - lo > tol:
        mid = 0.5 * (lo + hi)
        r = phase1(M, mid, s, kappa=kappa, max_newton=max_newton, X_start=best.X)
        solves.append(r)
        if r.solvable:
            assert r.rho is not None and best.rho is not None  # both solvable: each has its rate
            if r.rho < best.rho:
                best = r
            hi = min(r.rho, mid)
        elif r.solvable is False:
            lo = proven = mid
        else:
            stalled = True
            break
    rate = best.rho**h
    tail = (f"; undecided at rho = {mid:.6g} after {r.newton_steps} Newton steps, where the bisection stopped" if stalled
            else "" if bisect else f"; the first certificate found at rho = {rho_max:g}, not bisected")
    excl = (f"; none exists with rho < {proven:.6g} {_within(kappa)} (proven by multipliers)" if proven else "")
    return Certificate(
        found=True, rho=best.rho, rate=rate, margin=1.0 - rate, lower_bound=lower, P=best.X, blocks=J, kappa=kappa,
        excluded_below=proven, solves=solves,
        message=(f"common Lyapunov certificate for {what}: per-tick contraction rho = {best.rho:.6g}, per period "
                 f"{rate:.6g} (decay margin {1.0 - rate:.6g}){excl}{tail}; no certificate can beat rho = {lower:.6g}, "
                 f"the worst system's multiplier {radii[worst]:.6g} ^ (1/{h})"),
    )


def block_transitions(A: np.ndarray, J: int) -> np.ndarray:
    """M[i, j] = A[i, (j+1)s-1] @ ... @ A[i, js], s = h / J, from A of shape (N, h, n, n)."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 4 or A.shape[2] != A.shape[3]:
        raise InputError(f"block_transitions: A must have shape (N, h, n, n), got {A.shape}")
    N, h, n, _ = A.shape
    if J < 1 or h % J:
        raise InputError(f"block_transitions: the number of blocks J = {J} must divide the period h = {h}")
    s = h // J
    M = np.broadcast_to(np.eye(n), (N, J, n, n)).copy()
    for j in range(J):
        for k in range(j * s, (j + 1) * s):
            M[:, j] = A[:, k] @ M[:, j]
    return M


def contraction(M: np.ndarray, X: np.ndarray, s: int) -> float:
    """The per-tick rate X proves for (1): max_ij lambda_max(X_j^{-1} M_ij' X_{j+1} M_ij)^(1/(2s)).

    Computed from the data by Cholesky factors and symmetric eigenvalues;
    inf when some X_j is not positive definite.
    """
    N, J, n, _ = M.shape
    worst = 0.0
    for j in range(J):
        try:
            L = np.linalg.cholesky(_sym(X[j]))
        except np.linalg.LinAlgError:
            return np.inf
        Q = np.swapaxes(M[:, j], 1, 2) @ X[(j + 1) % J] @ M[:, j]  # (N, n, n)
        Q = np.linalg.solve(L, Q)
        Q = np.linalg.solve(L, np.swapaxes(Q, 1, 2))
        worst = max(worst, float(np.linalg.eigvalsh(_sym(Q))[:, -1].max()))
    return float(max(worst, 0.0) ** (0.5 / s))


def alternative_bound(M: np.ndarray, Y: np.ndarray, Z: np.ndarray, rho: float, s: int, kappa: float) -> float:
    """The bound on t in (3) that multipliers Z prove; < 0 rules out (1) for Y_j <= X_j <= kappa Y_j.

    For any X_j in [Y_j, kappa Y_j] and t with rho^(2s) X_j - M_ij' X_{j+1}
    M_ij >= t Y_j, and any Z_ij >= 0 scaled to sum_ij tr(Z_ij Y_j) = 1:

        t <= -sum_j tr(X_j R_j) <= sum_j (kappa tr R~_j^- - tr R~_j^+),

    R_j = sum_i M_{i,j-1} Z_{i,j-1} M_{i,j-1}' - rho^(2s) sum_i Z_ij, R~_j =
    L_j' R_j L_j with Y_j = L_j L_j', split into its positive and negative
    parts by eigenvalues. Z is first projected onto the PSD cone (its
    negative eigenvalues, round-off after a change of coordinates, set to
    zero: the bound holds for any Z >= 0) and rescaled. The value returned
    is raised by a round-off allowance, 1e-12 times the size of the terms
    summed, so that a negative value is a proof and not an accident of
    rounding.
    """
    N, J, n, _ = M.shape
    ev, V = np.linalg.eigh(_sym(np.asarray(Z, dtype=float)).reshape(N * J, n, n))
    Zs = ((V * np.maximum(ev, 0.0)[:, None, :]) @ np.swapaxes(V, 1, 2)).reshape(N, J, n, n)
    Zs = Zs / (Zs * Y[None]).sum()  # sum_ij tr(Z_ij Y_j) = 1
    c = rho ** (2 * s)
    bound = size = 0.0
    for j in range(J):
        jp = (j - 1) % J
        R = (M[:, jp] @ Zs[:, jp] @ np.swapaxes(M[:, jp], 1, 2)).sum(axis=0) - c * Zs[:, j].sum(axis=0)
        L = np.linalg.cholesky(_sym(Y[j]))
        ev = np.linalg.eigvalsh(_sym(L.T @ R @ L))
        neg, pos = -ev[ev < 0].sum(), ev[ev > 0].sum()
        bound += kappa * neg - pos
        size += kappa * neg + pos
    return float(bound + 1e-12 * size)


def phase1(
    M: np.ndarray,
    rho: float,
    s: int,
    kappa: float = KAPPA,
    max_newton: int = 300,
    X_start: np.ndarray | None = None,
) -> Phase1Result:
    """Decide whether (1) has a solution at the per-tick rate ``rho``, with a checked proof either way.

    M: (N, J, n, n) block transitions (:func:`block_transitions`), s = h / J.
    kappa: the scale range Y_j <= X_j <= kappa Y_j searched (see the module
    docstring). X_start: (J, n, n), an optional starting X in the original
    coordinates (e.g. the X of a solve at a larger rho); it is used when it
    lies inside that range, else the start is X_j = 2 Y_j.
    """
    t0 = time.perf_counter()
    M = np.asarray(M, dtype=float)
    N, J, n, _ = M.shape
    m = n * (n + 1) // 2
    if J * m > MAX_UNKNOWNS:
        raise InputError(
            f"phase1: {J} blocks of {n} states make {J * m} unknowns; the Newton system allows {MAX_UNKNOWNS}"
        )
    if not rho > 0:
        raise InputError(f"phase1: rho must be positive, got {rho}")
    if not kappa > 2:
        raise InputError(f"phase1: kappa must exceed 2, got {kappa}")
    c = rho ** (2 * s)
    T, Ti = _coordinates(M)  # x = T_j z on block j
    Y = _sym(np.swapaxes(Ti, 1, 2) @ Ti)
    Mt = Ti[np.r_[1:J, 0]][None] @ M @ T[None]  # T_{j+1}^{-1} M_ij T_j
    eye = np.eye(n)
    X = np.broadcast_to(2.0 * eye, (J, n, n)).copy()
    if X_start is not None:
        Xs = _sym(np.swapaxes(T, 1, 2) @ np.asarray(X_start, dtype=float) @ T)
        ev = np.linalg.eigvalsh(Xs)
        if ev[:, 0].min() > 1 and ev[:, -1].max() < kappa:
            X = Xs
    t = float(np.linalg.eigvalsh(_cones(Mt, X, c, 0.0))[:, :, 0].min()) - 1.0
    theta = (N + 2) * J * n  # the barrier parameter: the gap at a centre is theta / tau
    tau = theta / max(1.0, abs(t))
    idx = _svec_index(n)
    eye_J = np.broadcast_to(eye, (J, n, n))

    def phi(X, t):
        """The barrier plus -tau t; +inf outside the interior (a Cholesky factor fails there)."""
        try:
            logdet = sum(
                np.log(np.diagonal(np.linalg.cholesky(S), axis1=-2, axis2=-1)).sum()
                for S in (_cones(Mt, X, c, t), X - eye, kappa * eye - X)
            )
        except np.linalg.LinAlgError:
            return np.inf
        return -tau * t - 2.0 * logdet

    def done(solvable, steps, Xw=None, Zw=None):
        X_o = Z_o = rate = bound = None
        if Xw is not None:
            X_o = _sym(np.swapaxes(Ti, 1, 2) @ Xw @ Ti)
            rate = contraction(M, X_o, s)
        if Zw is not None:
            Z_o = _sym(T[None] @ Zw @ np.swapaxes(T, 1, 2)[None])
            bound = alternative_bound(M, Y, Z_o, rho, s, kappa)
        return Phase1Result(rho, solvable, X_o, Z_o, Y, rate, bound, kappa, steps, time.perf_counter() - t0)

    f = phi(X, t)
    for step in range(1, max_newton + 1):
        W = np.linalg.inv(_cones(Mt, X, c, t))  # (N, J, n, n)
        D, E, col, htt, g = _newton_blocks(Mt, W, np.linalg.inv(X - eye), np.linalg.inv(kappa * eye - X), c, tau, idx)
        dz = _newton_step(D, E, col, htt, -g)
        lam2 = max(float(-g @ dz), 0.0)  # squared Newton decrement
        # Z = G^{-1} is tried as the multipliers of (3) at every step: near a centre of phi it
        # proves t < 0 once tau is large enough, and a point off the centre can only weaken the bound
        if alternative_bound(Mt, eye_J, W, rho, s, kappa) < 0:
            out = done(False, step, Zw=W)
            if out.bound < 0:
                return out
        if lam2 < 1e-8:  # centred, nothing proven: tau grows
            tau *= TAU_FACTOR
            f = phi(X, t)
            continue
        dX = _smat_blocks(dz[:-1], J, n, idx)
        alpha = 1.0  # backtracking (Armijo) line search; phi is +inf outside, so iterates stay inside
        while True:
            f_new = phi(X + alpha * dX, t + alpha * dz[-1])
            if f_new <= f - 0.25 * alpha * lam2 or alpha < 1e-10:
                break
            alpha *= 0.5
        if not f_new <= f - 0.25 * alpha * lam2:
            break  # no decrease along the Newton direction: round-off has taken over, undecided
        X, t, f = X + alpha * dX, t + alpha * dz[-1], f_new
        if t > 0:
            out = done(True, step, Xw=X)
            if out.rho <= rho * (1 + 1e-9):
                return out
    return Phase1Result(rho, None, None, None, Y, None, None, kappa, step, time.perf_counter() - t0)


# -- the pieces ------------------------------------------------------------------------------------
def _sym(A):
    return 0.5 * (A + np.swapaxes(A, -1, -2))


def _coordinates(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T_j with T_j' Y_j T_j = I, Y_j the mean over the systems of their own periodic Lyapunov matrices.

    Y^(i) solves Y_j = M_ij' Y_{j+1} M_ij + I (a discrete Lyapunov equation on
    the lifted system, then J - 1 backward steps); a member that is not
    stable gets the identity instead (its Lyapunov equation has no positive solution).
    """
    N, J, n, _ = M.shape
    Y = np.zeros((J, n, n))
    for i in range(N):
        Phi = np.eye(n)
        for j in range(J):
            Phi = M[i, j] @ Phi
        if np.abs(np.linalg.eigvals(Phi)).max() >= 1:
            Y += np.eye(n)
            continue
        # Y_0 = Phi' Y_0 Phi + S, S the identities carried back over one period
        S = np.zeros((n, n))
        for j in range(J - 1, -1, -1):
            S = M[i, j].T @ S @ M[i, j] + np.eye(n)
        Yi = np.empty((J, n, n))
        Yi[0] = nxt = sla.solve_discrete_lyapunov(Phi.T, S)
        for j in range(J - 1, 0, -1):
            nxt = M[i, j].T @ nxt @ M[i, j] + np.eye(n)
            Yi[j] = nxt
        Y += Yi
    T = np.stack([np.linalg.inv(np.linalg.cholesky(_sym(Yj))).T for Yj in Y / N])
    return T, np.linalg.inv(T)


def _cones(Mt, X, c, t):
    """G_ij = c X_j - M_ij' X_{j+1} M_ij - t I, shape (N, J, n, n)."""
    J, n = X.shape[0], X.shape[1]
    Xn = X[np.r_[1:J, 0]]
    G = c * X[None] - np.swapaxes(Mt, 2, 3) @ Xn[None] @ Mt - t * np.eye(n)
    return _sym(G)


@lru_cache(maxsize=4)
def _svec_index(n: int):
    """Upper-triangle rows (a, b), a <= b, the svec weights, and the gather indices of :func:`_skron`."""
    a, b = np.triu_indices(n)
    w = np.where(a == b, 1.0, _SQRT2)
    n2 = n * n
    # flat positions in the n^2 x n^2 matrix G of (a c),(b d) and of (a d),(b c), rows p = (a, b), columns q = (c, d)
    f1 = ((a[:, None] * n + a[None, :]) * n2 + (b[:, None] * n + b[None, :])).astype(np.intp)
    f2 = ((a[:, None] * n + b[None, :]) * n2 + (b[:, None] * n + a[None, :])).astype(np.intp)
    scale = np.outer(w, w) / 2.0
    return a, b, w, f1, f2, scale


def _svec(S, idx):
    a, b, w = idx[0], idx[1], idx[2]
    return S[..., a, b] * w


def _smat_blocks(v, J, n, idx):
    a, b, w = idx[0], idx[1], idx[2]
    out = np.zeros((J, n, n))
    vv = v.reshape(J, -1) / w
    out[:, a, b] = vv
    out[:, b, a] = vv
    return out


def _skron(K, weight, idx):
    """sum_i weight_i K_i (x)_s K_i in svec coordinates: svec(A)' S svec(B) = sum_i weight_i tr(A K_i B K_i').

    K: (N, n, n), weight: (N,). S[p, q] = w_p w_q / 2 sum_i weight_i (K_ac K_bd +
    K_ad K_bc) for p = (a, b), q = (c, d); the sum over i is one matrix product
    U' diag(weight) U, then one gather of the svec entries.
    """
    N, n, _ = K.shape
    U = K.reshape(N, n * n)
    G = (U.T @ (weight[:, None] * U)).ravel()  # G[(a c), (b d)] = sum_i weight_i K_i[a, c] K_i[b, d]
    f1, f2, scale = idx[3], idx[4], idx[5]
    return (np.take(G, f1) + np.take(G, f2)) * scale


def _newton_blocks(Mt, W, V, U, c, tau, idx):
    """The Newton system of phi in blocks; V = (X - I)^{-1}, U = (kappa I - X)^{-1}.

    In the unknowns (svec X_0, ..., svec X_{J-1}, t) the Hessian is
    block-cyclic tridiagonal with a border: D[j] is block (j, j), E[j] block
    (j, j+1 mod J) (its mirror the transpose), col the t column (without
    its last entry htt), g the gradient. The Hessian of -log det G_ij in the
    direction (dX_j, dX_{j+1}) is tr(W dG W dG) with dG = c dX_j - M' dX_{j+1}
    M, so D[j] gets (c W) (x)_s (c W), D[j+1] gets (M W M') (x)_s (M W M'),
    and E[j] gets -c K (x)_s K with K = W M'. Each block's terms are summed by
    one :func:`_skron`. With J = 1, E[0] + E[0]' is folded into D[0] (E = 0).
    """
    N, J, n, _ = Mt.shape
    m = n * (n + 1) // 2
    D, E = np.zeros((J, m, m)), np.zeros((J, m, m))
    col, g = np.zeros(J * m), np.zeros(J * m + 1)
    htt = 0.0
    diag: list[list[tuple[np.ndarray, float]]] = [[] for _ in range(J)]
    Mtt = np.swapaxes(Mt, 2, 3)
    for j in range(J):
        jn = (j + 1) % J
        Wj, Mj, MjT = W[:, j], Mt[:, j], Mtt[:, j]
        bj, bn = slice(j * m, (j + 1) * m), slice(jn * m, (jn + 1) * m)
        MWM = Mj @ Wj @ MjT
        K = Wj @ MjT
        diag[j] += [(c * Wj, 1.0), (np.stack([V[j], U[j]]), 1.0)]  # with X_j - I >= 0, kappa I - X_j >= 0
        diag[jn].append((MWM, 1.0))
        if J == 1:
            diag[j] += [(K, -c), (np.swapaxes(K, 1, 2), -c)]  # S(K)' = S(K')
        else:
            E[j] = _skron(K, np.full(N, -c), idx)
        W2 = Wj @ Wj
        col[bj] += -c * _svec(W2.sum(axis=0), idx)
        col[bn] += _svec((Mj @ W2 @ MjT).sum(axis=0), idx)
        g[bj] += -c * _svec(Wj.sum(axis=0), idx) + _svec(U[j] - V[j], idx)
        g[bn] += _svec(MWM.sum(axis=0), idx)
        htt += float((Wj * Wj).sum())  # sum_i tr(W_ij^2), W symmetric
        g[-1] += float(np.trace(Wj, axis1=1, axis2=2).sum())
    for j, parts in enumerate(diag):
        K = np.concatenate([k for k, _ in parts])
        weight = np.concatenate([np.full(k.shape[0], w) for k, w in parts])
        D[j] = _skron(K, weight, idx)
    g[-1] -= tau
    return D, E, col, htt, g


def _dense(D, E, col, htt):
    """The full (J m + 1) square Hessian from its blocks."""
    J, m, _ = D.shape
    H = np.zeros((J * m + 1, J * m + 1))
    for j in range(J):
        jn = (j + 1) % J
        bj, bn = slice(j * m, (j + 1) * m), slice(jn * m, (jn + 1) * m)
        H[bj, bj] += D[j]
        H[bj, bn] += E[j]
        H[bn, bj] += E[j].T
    H[:-1, -1] = H[-1, :-1] = col
    H[-1, -1] = htt
    return H


def _newton_system(Mt, W, V, U, c, tau, idx):
    """The dense Hessian and the gradient of phi (see :func:`_newton_blocks`)."""
    D, E, col, htt, g = _newton_blocks(Mt, W, V, U, c, tau, idx)
    return _dense(D, E, col, htt), g


def _newton_step(D, E, col, htt, r):
    """Solve the bordered block-cyclic Newton system for r: dense when small, else by blocks.

    Both after the Jacobi scaling of :func:`_solve_spd`. The block route
    (J >= 3) eliminates X_0 .. X_{J-2} in order, so fill appears only in the
    last block row; the border t is eliminated by its Schur complement.
    """
    J, m, _ = D.shape
    if J * m <= MAX_DENSE:
        return _solve_spd(_dense(D, E, col, htt), r)
    d = 1.0 / np.sqrt(np.maximum(np.einsum("jii->ji", D), np.finfo(float).tiny))  # (J, m)
    dn = d[np.r_[1:J, 0]]
    Ds = D * d[:, :, None] * d[:, None, :]
    Es = E * d[:, :, None] * dn[:, None, :]
    dt = 1.0 / np.sqrt(htt)
    cs = col * d.ravel() * dt
    rhs = np.stack([r[:-1] * d.ravel(), cs], axis=1).reshape(J, m, 2)
    uv = _block_cyclic_solve(Ds, Es, rhs).reshape(J * m, 2)
    u, v = uv[:, 0], uv[:, 1]
    y = (r[-1] * dt - cs @ u) / (1.0 - cs @ v)
    return np.concatenate([(u - v * y) * d.ravel(), [y * dt]])


def _block_cyclic_solve(D, E, R):
    """Solve H x = R, H SPD with blocks H_jj = D_j, H_{j,j+1} = E_j (j < J-1), H_{J-1,0} = E_{J-1}
    (J = 2: H_10 = E_1 + E_0'; J = 1: H = D_0, E folded in by :func:`_newton_blocks`).

    Block Cholesky: L_jj, L_{j+1,j} and the last row L_{J-1,j}, cost about
    J (8/3) m^3; R: (J, m, k).
    """
    J, m, _ = D.shape
    Dw = D.copy()
    Lc, S, Rl = [], [], []
    F = E[1] + E[0].T if J == 2 else E[J - 1]  # block (J-1, 0); with J = 2 both couplings meet there
    for j in range(J - 1):
        L = sla.cholesky(Dw[j], lower=True, check_finite=False)
        Lc.append(L)
        Rj = sla.solve_triangular(L, F.T, lower=True, check_finite=False)  # L_{J-1,j}' = L^{-1} H_{j,J-1}
        Rl.append(Rj)
        if j < J - 2:
            Sj = sla.solve_triangular(L, E[j], lower=True, check_finite=False)  # L_{j+1,j}' = L^{-1} H_{j,j+1}
            S.append(Sj)
            Dw[j + 1] -= Sj.T @ Sj
            F = -(Rj.T @ Sj)  # fill in block (J-1, j+1)
            if j + 1 == J - 2:
                F = F + E[J - 2].T
        Dw[J - 1] -= Rj.T @ Rj
    Llast = sla.cholesky(Dw[J - 1], lower=True, check_finite=False)
    Y = np.empty_like(R)
    acc = R[J - 1].copy()
    for j in range(J - 1):
        b = R[j] - (S[j - 1].T @ Y[j - 1] if j > 0 else 0.0)
        Y[j] = sla.solve_triangular(Lc[j], b, lower=True, check_finite=False)
        acc -= Rl[j].T @ Y[j]
    Y[J - 1] = sla.solve_triangular(Llast, acc, lower=True, check_finite=False)
    X = np.empty_like(R)
    X[J - 1] = sla.solve_triangular(Llast, Y[J - 1], lower=True, trans="T", check_finite=False)
    for j in range(J - 2, -1, -1):
        b = Y[j] - Rl[j] @ X[J - 1] - (S[j] @ X[j + 1] if j < J - 2 else 0.0)
        X[j] = sla.solve_triangular(Lc[j], b, lower=True, trans="T", check_finite=False)
    return X


def _solve_spd(H, r):
    """H x = r for the Newton system, by Cholesky after a diagonal (Jacobi) scaling.

    Near the boundary H's condition number reaches 1e12 and more, mostly in
    its diagonal scale; when even the scaled H is numerically indefinite,
    the symmetric eigendecomposition's pseudo-inverse is used.
    """
    d = 1.0 / np.sqrt(np.maximum(np.diagonal(H), np.finfo(float).tiny))
    Hs = H * d[:, None] * d[None, :]
    try:
        return d * sla.cho_solve(sla.cho_factor(Hs, check_finite=False), d * r, check_finite=False)
    except np.linalg.LinAlgError:
        ev, V = np.linalg.eigh(Hs)
        keep = ev > ev[-1] * 1e-14
        return d * (V[:, keep] @ ((V[:, keep].T @ (d * r)) / ev[keep]))
