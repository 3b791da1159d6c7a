"""Discrete-time linear periodic systems (paper Sec. III.A, Eq. 12-13).

A periodic system is the h tuples (A_k, B_k, C_k, D_k), k = 0..h-1,

    x_{k+1} = A_k x_k + B_k u_k,    y_k = C_k x_k + D_k u_k,    M_{k+h} = M_k,

stored as arrays of shape (h, rows, cols). State, input and output sizes are
constant over the period; a measurement that is not sampled at a tick is an
all-zero row there (the paper's Gamma_k), not a missing row.

Conventions (as in Varga's PeriodicSystems.jl, Bittanti & Colaneri,
"Periodic Systems", Springer 2009):

- the transition matrix Phi(k1, k0) = A_{k1-1} ... A_{k0}, Phi(k, k) = I;
- the lift at phase j (Eq. 13 for j = 0) maps x_{lh+j} and the stacked
  inputs u_{lh+j}, ..., u_{lh+j+h-1} to x_{(l+1)h+j} and the stacked outputs;
- the characteristic multipliers are eig(Phi(h, 0)) (the same at any phase);
- the H2 norm is the paper's Eq. 33, the impulse-response energy averaged over
  the h impulse times, ||G||_2^2 = ||G_bar||_2^2 / h. PeriodicSystems.jl
  reports the sum without the 1/h: divide its square by h to compare.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gcd
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from core.errors import InputError

ArrayLike = np.ndarray | Sequence[np.ndarray]

__all__ = [
    "PeriodicSS",
    "h2norm",
    "gramian",
    "is_stabilizable",
    "is_detectable",
    "unstabilizable_multipliers",
    "undetectable_multipliers",
    "series",
    "parallel",
    "append",
    "feedback",
    "lft",
]


def _as_periodic(name: str, M: ArrayLike, copy: bool = True) -> np.ndarray:
    """A sequence of h matrices (or an (h, r, c) array, or one matrix: h = 1); a copy unless ``copy`` is False."""
    if np.iscomplexobj(M) if isinstance(M, np.ndarray) else any(np.iscomplexobj(m) for m in M):
        raise InputError(f"PeriodicSS: {name} holds complex values; periodic systems here are real")
    if isinstance(M, np.ndarray) and M.ndim == 2:
        arr = M[None, :, :]
    elif isinstance(M, np.ndarray):
        arr = M
    else:
        mats = [np.atleast_2d(np.asarray(m, dtype=float)) for m in M]
        if not mats:
            raise InputError(f"PeriodicSS: {name} is empty; the period h must be at least 1")
        shapes = {m.shape for m in mats}
        if len(shapes) != 1:
            first = mats[0].shape
            for k, m in enumerate(mats):
                if m.shape != first:
                    raise InputError(
                        f"PeriodicSS: {name} at tick {k} has shape {m.shape}, "
                        f"but at tick 0 it has shape {first}"
                    )
        arr = np.stack(mats)
    arr = np.array(arr, dtype=float, copy=True) if copy else np.asarray(arr, dtype=float)  # the system owns (and freezes) it
    if arr.ndim != 3:
        raise InputError(f"PeriodicSS: {name} must be (h, rows, cols), got an array of shape {arr.shape}")
    if arr.shape[0] < 1:
        raise InputError(f"PeriodicSS: {name} has period h = 0; h must be at least 1")
    bad = ~np.isfinite(arr)
    if bad.any():
        k, i, j = np.argwhere(bad)[0]
        raise InputError(f"PeriodicSS: {name} at tick {k} holds a non-finite value {arr[k, i, j]} at ({i}, {j})")
    return arr


@dataclass(frozen=True, eq=False)
class PeriodicSS:
    """h-periodic discrete-time state space (Eq. 12); A_k = A[k] etc.

    Construct from (h, r, c) arrays, from lists of h matrices, or from plain
    matrices (h = 1). Every matrix is checked: one period for all four,
    consistent shapes at every tick, finite values. A system with no state
    (n = 0) is a periodic static gain D_k.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __init__(self, A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike):
        self._fill(A, B, C, D, copy=True)

    @classmethod
    def _adopt(cls, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> PeriodicSS:
        """The system of float arrays just computed in this module and held by nothing else (lft):
        the constructor's checks without its defensive copy; the arrays are frozen in place."""
        sys = object.__new__(cls)
        sys._fill(A, B, C, D, copy=False)
        return sys

    def _fill(self, A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, copy: bool) -> None:
        mats = {name: _as_periodic(name, M, copy) for name, M in (("A", A), ("B", B), ("C", C), ("D", D))}
        h = mats["A"].shape[0]
        for name, M in mats.items():
            if M.shape[0] != h:
                raise InputError(f"PeriodicSS: {name} has period {M.shape[0]} but A has period {h}")
        n = mats["A"].shape[1]
        m = mats["B"].shape[2]
        p = mats["C"].shape[1]
        expected = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for name, shape in expected.items():
            if mats[name].shape[1:] != shape:
                raise InputError(
                    f"PeriodicSS: {name} has shape {mats[name].shape[1:]} at every tick, expected {shape} "
                    f"(n = {n} states from A, m = {m} inputs from B, p = {p} outputs from C)"
                )
        for name, M in mats.items():
            M.setflags(write=False)
            object.__setattr__(self, name, M)

    # -- sizes ---------------------------------------------------------------
    @property
    def h(self) -> int:
        """The period, in ticks."""
        return self.A.shape[0]

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[1]

    @property
    def ninputs(self) -> int:
        return self.B.shape[2]

    @property
    def noutputs(self) -> int:
        return self.C.shape[1]

    def __repr__(self) -> str:
        return f"PeriodicSS(h={self.h}, n={self.n}, inputs={self.ninputs}, outputs={self.noutputs})"

    @classmethod
    def constant(cls, A, B, C, D, h: int = 1) -> PeriodicSS:
        """The LTI system (A, B, C, D) seen as an h-periodic one."""
        if int(h) != h or h < 1:
            raise InputError(f"PeriodicSS.constant: the period h must be an integer >= 1, got {h}")
        mats = [np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D)]
        return cls(*(np.repeat(M[None], int(h), axis=0) for M in mats))

    def at(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A_k, B_k, C_k, D_k), with k taken modulo h."""
        k %= self.h
        return self.A[k], self.B[k], self.C[k], self.D[k]

    def shift(self, j: int) -> PeriodicSS:
        """The same system with tick j renamed tick 0 (a cyclic reindexing)."""
        idx = (np.arange(self.h) + j) % self.h
        return PeriodicSS(self.A[idx], self.B[idx], self.C[idx], self.D[idx])

    def repeat(self, h: int) -> PeriodicSS:
        """The same system described with period h (a multiple of self.h)."""
        if h % self.h:
            raise InputError(f"PeriodicSS.repeat: period {h} is not a multiple of h = {self.h}")
        r = h // self.h
        return PeriodicSS(*(np.tile(M, (r, 1, 1)) for M in (self.A, self.B, self.C, self.D)))

    def transpose(self) -> PeriodicSS:
        """The dual system (time-reversed, transposed): tick j uses tick h-1-j of self.

        x~_{j+1} = A'_{h-1-j} x~_j + C'_{h-1-j} u~_j, y~_j = B'_{h-1-j} x~_j + D'_{h-1-j} u~_j.
        Its control Riccati equation is the filter Riccati equation of self.
        """
        idx = (self.h - 1 - np.arange(self.h)) % self.h
        t = lambda M: np.swapaxes(M[idx], 1, 2)  # noqa: E731
        return PeriodicSS(t(self.A), t(self.C), t(self.B), t(self.D))

    # -- lifting (Eq. 13) ------------------------------------------------------
    def transition(self, k1: int, k0: int) -> np.ndarray:
        """Phi(k1, k0) = A_{k1-1} ... A_{k0} for k1 >= k0 (indices modulo h)."""
        if k1 < k0:
            raise InputError(f"transition: needs k1 >= k0, got k1 = {k1}, k0 = {k0}")
        Phi = np.eye(self.n)
        for k in range(k0, k1):
            Phi = self.A[k % self.h] @ Phi
        return Phi

    def lift(self, phase: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The lifted LTI system at ``phase`` (Eq. 13 for phase = 0).

        Returns (A_bar, B_bar, C_bar, D_bar) with A_bar = Phi(j+h, j),
        B_bar = [Phi(j+h, j+1) B_j, ..., B_{j+h-1}],
        C_bar = [C_j; C_{j+1} Phi(j+1, j); ...] and D_bar block lower
        triangular with D_{j+i} on the diagonal and C_{j+i} Phi(j+i, j+l+1) B_{j+l}
        below it. Costs O(h^2) small products; fine for h up to a few hundred.
        """
        return _lift_blocks(*(_cyc(M, phase) for M in (self.A, self.B, self.C, self.D)))

    def multipliers(self) -> np.ndarray:
        """Characteristic multipliers: the eigenvalues of Phi(h, 0)."""
        if self.n == 0:
            return np.zeros(0, dtype=complex)
        return np.linalg.eigvals(self.transition(self.h, 0))

    def spectral_radius(self) -> float:
        """Largest multiplier modulus (0 for a static system)."""
        mult = self.multipliers()
        return float(np.max(np.abs(mult))) if mult.size else 0.0

    def is_stable(self) -> bool:
        """Asymptotic stability: every multiplier strictly inside the unit circle."""
        return self.spectral_radius() < 1.0

    def simulate(self, u: np.ndarray, x0: np.ndarray | None = None, k0: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Step the recursion from tick k0: u has shape (N, m).

        Returns (x, y) with x of shape (N + 1, n) and y of shape (N, p).
        """
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if u.shape[1] != self.ninputs:
            raise InputError(f"simulate: u has {u.shape[1]} columns, the system has {self.ninputs} inputs")
        x = np.zeros((u.shape[0] + 1, self.n))
        if x0 is not None:
            x[0] = x0
        y = np.zeros((u.shape[0], self.noutputs))
        for i in range(u.shape[0]):
            A, B, C, D = self.at(k0 + i)
            y[i] = C @ x[i] + D @ u[i]
            x[i + 1] = A @ x[i] + B @ u[i]
        return x, y


def _cyc(M: np.ndarray, phase: int) -> np.ndarray:
    h = M.shape[0]
    return M[(np.arange(h) + phase) % h]


def _lift_blocks(A, B, C, D) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lift of sequences whose input and output sizes may vary per tick.

    A: h matrices (n, n); B[k]: (n, m_k); C[k]: (p_k, n); D[k]: (p_k, m_k).
    The riccati module lifts measurement sets that change from tick to tick.
    """
    h = len(A)
    n = A[0].shape[0]
    ms = [b.shape[1] for b in B]
    ps = [c.shape[0] for c in C]
    mo = np.concatenate([[0], np.cumsum(ms)]).astype(int)
    po = np.concatenate([[0], np.cumsum(ps)]).astype(int)
    Cbar = np.zeros((po[-1], n))
    Phi = np.eye(n)
    for i in range(h):
        Cbar[po[i]:po[i + 1]] = C[i] @ Phi
        Phi = A[i] @ Phi
    Abar = Phi
    Bbar = np.zeros((n, mo[-1]))
    Dbar = np.zeros((po[-1], mo[-1]))
    for j in range(h):
        Dbar[po[j]:po[j + 1], mo[j]:mo[j + 1]] = D[j]
        G = B[j]  # response at tick i of an impulse at tick j: Phi(i, j+1) B_j
        for i in range(j + 1, h):
            Dbar[po[i]:po[i + 1], mo[j]:mo[j + 1]] = C[i] @ G
            G = A[i] @ G
        Bbar[:, mo[j]:mo[j + 1]] = G
    return Abar, Bbar, Cbar, Dbar


# -- structural properties (Lemma III.1) ---------------------------------------
def _pbh_failures(Abar: np.ndarray, Mbar: np.ndarray, tol: float) -> list[complex]:
    """Multipliers lambda with |lambda| >= 1 - tol where rank [Abar - lambda I, Mbar] < n.

    Mbar is first replaced by an orthonormal basis of its range (its singular
    directions above 1e-12 of the largest), so that the decision does not
    depend on how Mbar is scaled (a weak actuator is still an actuator); the
    rank of [Abar - lambda I, basis] is then decided at 1e-9 max(1, ||Abar||).
    The one-pair case of :func:`_pbh_failures_many`.
    """
    Abar, Mbar = np.asarray(Abar), np.asarray(Mbar)
    return _pbh_failures_many(Abar[None], Mbar[None], tol)[0]


def _pbh_failures_many(Abar: np.ndarray, Mbar: np.ndarray, tol: float,
                       lams: np.ndarray | None = None) -> list[list[complex]]:
    """:func:`_pbh_failures` of each pair (Abar[k], Mbar[k]) of the stacks Abar (K, n, n) and Mbar (K, n, q).

    Every LAPACK call (the eigenvalues, the basis, the norm, the rank decisions) runs on the stacked
    matrices at once; numpy's stacked calls factor each matrix as alone, so each result is that of the pair
    alone, bit for bit. ``lams`` (K, n): the eigenvalues of each Abar[k] when the caller has them.
    """
    K, n = Abar.shape[0], Abar.shape[1]
    if n == 0 or K == 0:
        return [[] for _ in range(K)]
    lams = np.linalg.eigvals(Abar) if lams is None else lams
    big = [lam[np.abs(lam) >= 1.0 - tol] for lam in lams]
    out: list[list[complex]] = [[] for _ in range(K)]
    if not any(b.size for b in big):
        return out
    if Mbar.shape[2]:
        U, sv, _ = np.linalg.svd(Mbar, full_matrices=False)
        bases = [U[k][:, sv[k] > 1e-12 * sv[k, 0]] if sv[k, 0] > 0 else np.zeros((n, 0)) for k in range(K)]
    else:
        bases = [np.zeros((n, 0))] * K
    scale = np.maximum(1.0, np.linalg.norm(Abar, 2, axis=(1, 2)))
    by_width: dict[int, list[int]] = {}  # one stack of [Abar - lambda I, basis] per basis width
    for k in range(K):
        if big[k].size:
            by_width.setdefault(bases[k].shape[1], []).append(k)
    diag = np.arange(n)
    for width, ks in by_width.items():
        M = np.empty((sum(big[k].size for k in ks), n, n + width), dtype=complex)
        at = 0
        for k in ks:
            rows = slice(at, at + big[k].size)
            M[rows, :, :n] = Abar[k]
            M[rows, diag, diag] -= big[k][:, None]
            M[rows, :, n:] = bases[k]
            at += big[k].size
        s = np.linalg.svd(M, compute_uv=False)  # (pairs, n): n <= n + width
        at = 0
        for k in ks:
            out[k] = [complex(lam) for lam, sv in zip(big[k], s[at:at + big[k].size]) if sv[n - 1] <= 1e-9 * scale[k]]
            at += big[k].size
    return out


def unstabilizable_multipliers(sys: PeriodicSS, tol: float = 1e-9) -> list[complex]:
    """Multipliers on or outside the unit circle that the input cannot move.

    PBH test on the lift (Lemma III.1): lambda is uncontrollable when
    rank [A_bar - lambda I, B_bar] < n. Numerically this is a rank decision
    on [A_bar - lambda I, orthonormal basis of range(B_bar)] with threshold
    1e-9 * max(1, ||A_bar||), independent of the scale of B_bar; nearly
    uncontrollable modes near that threshold can go either way.
    """
    Abar, Bbar, _, _ = sys.lift(0)
    return _pbh_failures(Abar, Bbar, tol)


def undetectable_multipliers(sys: PeriodicSS, tol: float = 1e-9) -> list[complex]:
    """Multipliers on or outside the unit circle that the output does not see (dual PBH on the lift)."""
    Abar, _, Cbar, _ = sys.lift(0)
    return _pbh_failures(Abar.T, Cbar.T, tol)


def is_stabilizable(sys: PeriodicSS, tol: float = 1e-9) -> bool:
    """(A_k, B_k) stabilizable iff the lift is (Lemma III.1)."""
    return not unstabilizable_multipliers(sys, tol)


def is_detectable(sys: PeriodicSS, tol: float = 1e-9) -> bool:
    """(C_k, A_k) detectable iff the lift is (Lemma III.1)."""
    return not undetectable_multipliers(sys, tol)


# -- H2 norm (Eq. 33) ------------------------------------------------------------
def _stein_doubling(Phi: np.ndarray, W: np.ndarray, maxit: int = 64) -> tuple[np.ndarray | None, bool]:
    """P = Phi P Phi' + W by Smith's doubling, P = sum_i Phi^(2^i) ..., and whether Phi is proven stable.

    Converges in about log2(log(eps) / log(rho)) steps for spectral radius
    rho < 1; P is None when it has not (rho near 1, or large transient
    growth of a non-normal Phi), and the caller falls back to Bartels-Stewart.
    The flag is True when one of the powers Phi^(2^i) formed on the way has
    Frobenius norm below 1, which proves rho(Phi) < 1 (rho(Phi)^k <= ||Phi^k||);
    False proves nothing (a slow mode that W does not excite stops the
    iteration early), and the caller then decides by the eigenvalues.
    """
    P, M = W, Phi
    contracts = bool(np.linalg.norm(M) < 1.0)
    for _ in range(maxit):
        dP = M @ P @ M.T
        P = P + dP
        if np.linalg.norm(dP) <= 1e-17 * np.linalg.norm(P) or not np.isfinite(dP).all():
            break
        M = M @ M
        contracts = contracts or bool(np.linalg.norm(M) < 1.0)
    else:
        return None, contracts
    return (P if np.isfinite(P).all() else None), contracts


def _gramian_parts(sys: PeriodicSS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Phi_k, W_k, P_0) with P_k = Phi_k P_0 Phi_k' + W_k, k = 0..h-1 (:func:`gramian`).

    Phi_k = Phi(k, 0) and W_k (the Gramian from P_0 = 0) come from one
    forward pass; P_0 (symmetric) solves P_0 = Phi(h, 0) P_0 Phi(h, 0)' + W_h.
    InputError when the system is not stable.
    """
    h, n = sys.h, sys.n
    BB = sys.B @ np.swapaxes(sys.B, 1, 2)
    Phis = np.empty((h + 1, n, n))
    Ws = np.empty((h + 1, n, n))
    Phis[0], Ws[0] = np.eye(n), 0.0
    for k in range(h):
        Ws[k + 1] = sys.A[k] @ Ws[k] @ sys.A[k].T + BB[k]
        Phis[k + 1] = sys.A[k] @ Phis[k]
    Phi = Phis[h]
    finite = bool(np.all(np.isfinite(Phi)))
    with np.errstate(all="ignore"):  # an unstable Phi overflows the doubling: detected below, not warned about
        P0, contracts = _stein_doubling(Phi, Ws[h]) if finite else (None, False)
    if not contracts:
        rho = (float(np.max(np.abs(np.linalg.eigvals(Phi)))) if n else 0.0) if finite else np.inf
        if not rho < 1.0:
            raise InputError(f"gramian: the system is not stable (largest multiplier modulus {rho:.6g} >= 1)")
    if P0 is None:
        P0 = sla.solve_discrete_lyapunov(Phi, Ws[h])
    return Phis[:h], Ws[:h], 0.5 * (P0 + P0.T)


def gramian(sys: PeriodicSS) -> np.ndarray:
    """Periodic controllability Gramian: P_{k+1} = A_k P_k A_k' + B_k B_k', shape (h, n, n).

    A forward pass from P_0 = 0 gives W_k = P_k and Phi_k = Phi(k, 0); P_0
    solves the lifted Stein equation P_0 = Phi(h, 0) P_0 Phi(h, 0)' + W_h
    (equal to the lift's A_bar P A_bar' + B_bar B_bar'), by doubling with a
    fallback to scipy's solver; then every tick at once,
    P_k = Phi_k P_0 Phi_k' + W_k, symmetrized. Both terms are positive
    semidefinite, so forming them does not amplify round-off. Requires a
    stable system (InputError otherwise): the doubling's powers of Phi(h, 0)
    prove it in the usual case, the eigenvalues of Phi(h, 0) decide otherwise.
    """
    Phis, Ws, P0 = _gramian_parts(sys)
    P = Phis @ P0 @ np.swapaxes(Phis, 1, 2) + Ws
    return 0.5 * (P + np.swapaxes(P, 1, 2))


def h2norm(sys: PeriodicSS) -> float:
    """H2 norm in the paper's Eq. 33 convention (average over the period).

    ||G||_2^2 = (1/h) sum_j sum_i ||G delta(k-j) e_i||^2
              = (1/h) sum_k tr(C_k P_k C_k' + D_k D_k') = ||G_bar||_2^2 / h,

    with P_k = Phi_k P_0 Phi_k' + W_k the periodic Gramian (:func:`gramian`),
    summed as tr((C_k Phi_k) P_0 (C_k Phi_k)') + tr(C_k W_k C_k') so that the
    n x n matrices P_k are never formed. For h = 1 this is the usual
    discrete-time H2 norm. Varga's PeriodicSystems.jl omits the 1/h.
    An unstable system has an infinite norm: this raises InputError instead.
    """
    if sys.n == 0:
        return float(np.sqrt(np.sum(sys.D**2) / sys.h))
    Phis, Ws, P0 = _gramian_parts(sys)
    CPhi = sys.C @ Phis
    total = np.sum((CPhi @ P0) * CPhi) + np.sum((sys.C @ Ws) * sys.C) + np.sum(sys.D**2)
    return float(np.sqrt(max(total, 0.0) / sys.h))


# -- interconnections --------------------------------------------------------------
def _common_period(*systems: PeriodicSS) -> list[PeriodicSS]:
    h = 1
    for s in systems:
        h = h * s.h // gcd(h, s.h)
    return [s if s.h == h else s.repeat(h) for s in systems]


def series(G1: PeriodicSS, G2: PeriodicSS) -> PeriodicSS:
    """G2 after G1 (u -> G1 -> G2 -> y); state [x1; x2]. Periods combine to their lcm."""
    if G1.noutputs != G2.ninputs:
        raise InputError(f"series: G1 has {G1.noutputs} outputs but G2 has {G2.ninputs} inputs")
    G1, G2 = _common_period(G1, G2)
    n1, n2 = G1.n, G2.n
    A = np.zeros((G1.h, n1 + n2, n1 + n2))
    A[:, :n1, :n1] = G1.A
    A[:, n1:, :n1] = G2.B @ G1.C
    A[:, n1:, n1:] = G2.A
    B = np.concatenate([G1.B, G2.B @ G1.D], axis=1)
    C = np.concatenate([G2.D @ G1.C, G2.C], axis=2)
    D = G2.D @ G1.D
    return PeriodicSS(A, B, C, D)


def parallel(G1: PeriodicSS, G2: PeriodicSS) -> PeriodicSS:
    """G1 + G2 on the same input; state [x1; x2]."""
    if (G1.ninputs, G1.noutputs) != (G2.ninputs, G2.noutputs):
        raise InputError(
            f"parallel: sizes differ, G1 is {G1.noutputs}x{G1.ninputs}, G2 is {G2.noutputs}x{G2.ninputs}"
        )
    G = append(G1, G2)
    mi, po = G1.ninputs, G1.noutputs
    B = G.B[:, :, :mi] + G.B[:, :, mi:]
    C = G.C[:, :po, :] + G.C[:, po:, :]
    D = G1.D if G1.h == G.h else np.tile(G1.D, (G.h // G1.h, 1, 1))
    D2 = G2.D if G2.h == G.h else np.tile(G2.D, (G.h // G2.h, 1, 1))
    return PeriodicSS(G.A, B, C, D + D2)


def append(*systems: PeriodicSS) -> PeriodicSS:
    """Block-diagonal union: inputs, outputs and states stacked in order."""
    common = _common_period(*systems)
    h = common[0].h
    blk = lambda mats: np.stack([sla.block_diag(*(M[k] for M in mats)) for k in range(h)])  # noqa: E731
    return PeriodicSS(
        blk([s.A for s in common]), blk([s.B for s in common]), blk([s.C for s in common]), blk([s.D for s in common])
    )


def feedback(G: PeriodicSS, K: PeriodicSS, sign: float = -1.0) -> PeriodicSS:
    """Closed loop r -> y of u = r + sign * K y, y = G u (python-control's sign convention).

    State [x_G; x_K]. Requires I - sign * D_G D_K invertible at every tick
    (well-posedness); an ill-posed loop raises InputError naming the tick.
    """
    if K.ninputs != G.noutputs or K.noutputs != G.ninputs:
        raise InputError(
            f"feedback: K must be {G.ninputs}x{G.noutputs} for G with {G.ninputs} inputs and "
            f"{G.noutputs} outputs, got {K.noutputs}x{K.ninputs}"
        )
    # u = r + v, v = s K y: the lower LFT of P = [[G, G], [G, G]] with the controller s K.
    P = PeriodicSS(G.A, np.concatenate([G.B, G.B], axis=2), np.concatenate([G.C, G.C], axis=1),
                   np.tile(G.D, (1, 2, 2)))
    return lft(P, PeriodicSS(K.A, K.B, sign * K.C, sign * K.D), G.noutputs, G.ninputs)


def lft(P: PeriodicSS, K: PeriodicSS, nmeas: int, ncon: int) -> PeriodicSS:
    """Lower linear fractional transformation F_l(P, K): w -> z with u = K y.

    python-control's convention: the last ``nmeas`` outputs of P are the
    measurements y, the last ``ncon`` inputs are the controls u. State
    [x_P; x_K]. Requires I - D22 D_K invertible at every tick.
    """
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    if not (0 <= ncon <= P.ninputs and 0 <= nmeas <= P.noutputs):
        raise InputError(f"lft: ncon = {ncon}, nmeas = {nmeas} out of range for P with {P.ninputs} inputs, {P.noutputs} outputs")
    if K.ninputs != nmeas or K.noutputs != ncon:
        raise InputError(f"lft: K must map {nmeas} measurements to {ncon} controls, it is {K.noutputs}x{K.ninputs}")
    P, K = _common_period(P, K)
    nP, nK = P.n, K.n
    B1, B2 = P.B[:, :, :nw], P.B[:, :, nw:]
    C1, C2 = P.C[:, :nz], P.C[:, nz:]
    D11, D12, D21, D22 = P.D[:, :nz, :nw], P.D[:, :nz, nw:], P.D[:, nz:, :nw], P.D[:, nz:, nw:]
    Mi = _loop_inverse(K.D @ D22, "lft", "I - D_K D22")  # u = Mi (D_K C2 x + C_K x_K + D_K D21 w)
    Ux = Mi @ np.concatenate([K.D @ C2, K.C], axis=2)
    Uw = Mi @ K.D @ D21
    Yx = D22 @ Ux  # y = [C2, 0] [x; x_K] + D22 u
    Yx[:, :, :nP] += C2
    Yw = D21 + D22 @ Uw
    # the blocks written into their places (no concatenated temporaries: these arrays are the big ones)
    n = nP + nK
    A = np.empty((P.h, n, n))
    np.matmul(B2, Ux, out=A[:, :nP])
    A[:, :nP, :nP] += P.A
    np.matmul(K.B, Yx, out=A[:, nP:])
    A[:, nP:, nP:] += K.A
    B = np.empty((P.h, n, nw))
    np.matmul(B2, Uw, out=B[:, :nP])
    B[:, :nP] += B1
    np.matmul(K.B, Yw, out=B[:, nP:])
    C = D12 @ Ux
    C[:, :, :nP] += C1
    D = D11 + D12 @ Uw
    return PeriodicSS._adopt(A, B, C, D)


def _loop_inverse(DD: np.ndarray, who: str, what: str) -> np.ndarray:
    """(I - DD_k)^{-1} for every tick; an ill-posed loop raises InputError naming the tick."""
    M = np.eye(DD.shape[1]) - DD
    cond = np.linalg.cond(M) if M.shape[1] else np.ones(M.shape[0])
    if np.any(cond > 1e12):
        k = int(np.argmax(cond > 1e12))
        raise InputError(f"{who}: the loop is ill-posed at tick {k} ({what} is singular)")
    return np.linalg.inv(M)
