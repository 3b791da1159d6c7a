"""The non-square multi-rate regulator structure (paper Sec. III, Eq. 14-22).

- :class:`H2Weights`: the weights and noise levels of the H2 design plant;
- :func:`zoh`: the sample-and-hold discretization G_d (Eq. 16);
- :func:`integrator` (C_I, Eq. 14) and :func:`differentiator` (C_D, Eq. 15);
- :func:`augmented_plant`: G_a = Gamma_D G_d Omega_I (Eq. 17), and :func:`h2_plant`, the H2
  design plant built on it;
- :func:`local_controller`: C(alpha_0) of Eq. 21-22 from C_K, C_D, C_I.

Everything here is plant-agnostic: a plant is (A_d, B_d, C_dm, C_dr).

The method in prose: docs/theory.md, sections 1-2.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gcd
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from core.errors import InputError
from core.multirate.sampling import Schedule
from core.periodic.systems import PeriodicSS

__all__ = ["H2Weights", "zoh", "integrator", "differentiator", "augmented_plant", "h2_plant", "local_controller"]


# -- weights -------------------------------------------------------------------
def _as_weight(name: str, value, positive: bool) -> tuple[float, ...]:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"H2Weights: {name} must be a scalar or a non-empty vector, got shape {arr.shape}")
    for i, v in enumerate(arr):
        if not np.isfinite(v) or v < 0 or (positive and v == 0):
            limit = "positive (the synthesis needs it)" if positive else "non-negative"
            raise InputError(f"H2Weights: {name}[{i}] = {float(v):g}; it must be finite and {limit}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class H2Weights:
    """Weights and noise levels of the H2 design plant (:func:`h2_plant`).

    Each field is a scalar (the same for every channel) or a per-channel vector:

    - state (n): z weight on the plant state x;
    - integrator (m): z weight on the integrator state x^I (the held input);
    - input_rate (m, > 0): z weight on y^C, the input increment (D12 full rank);
    - process_noise (n): standard deviation of the noise added to each plant
      state per tick (0: none);
    - measurement_noise_std (n_ym, > 0): noise on each measured output, added
      before the differentiator;
    - regulated_noise_std (n_yr, > 0): noise on each regulated error Gamma_rk e
      (the filter needs noise on every sampled measurement row);
    - integrator_noise (m, > 0): noise added to each integrator state x^I per
      tick, a random-walk input disturbance; the filter needs it, since
      without noise the integrators' eigenvalue 1 is unreachable from w and
      the filter Riccati equation has no stabilizing solution;
    - increment_noise_std (n_ym, > 0): an independent noise on each increment
      y^D at its samples. Needed: noise entering only before the
      differentiator satisfies y^D_k = x^D_{k+1} - x^D_k exactly, an invariant
      zero at z = 1 of the noise-to-measurement channel (n_ym of them), and
      the filter Riccati equation then has no stabilizing solution. The
      smaller it is, the slower the filter settles the absolute level of x^D
      (the increments y^D tell little about absolute levels): check
      ``LocalDesign.h2.filter.closed_loop_radius`` when tuning.

    The first six fields keep their original order, so that positional
    arguments still mean what they did; the two noises the synthesis needs
    besides come last.
    """

    state: float | Sequence[float] = 1.0
    integrator: float | Sequence[float] = 0.0
    input_rate: float | Sequence[float] = 1.0
    process_noise: float | Sequence[float] = 1.0
    measurement_noise_std: float | Sequence[float] = 1e-2
    regulated_noise_std: float | Sequence[float] = 1e-2
    integrator_noise: float | Sequence[float] = 1e-1
    increment_noise_std: float | Sequence[float] = 1e-2

    def __post_init__(self) -> None:
        for name in ("state", "integrator", "process_noise"):
            object.__setattr__(self, name, _as_weight(name, getattr(self, name), positive=False))
        for name in ("input_rate", "integrator_noise", "measurement_noise_std", "regulated_noise_std", "increment_noise_std"):
            object.__setattr__(self, name, _as_weight(name, getattr(self, name), positive=True))

    def vector(self, name: str, size: int) -> np.ndarray:
        """Field ``name`` as a vector of length ``size`` (a scalar is broadcast)."""
        v = np.asarray(getattr(self, name))
        if v.size == 1:
            return np.full(size, float(v[0]))
        if v.size != size:
            raise InputError(f"H2Weights: {name} has {v.size} entries, the plant needs {size} (or one scalar)")
        return v.astype(float)


# -- discretization and the periodic blocks ----------------------------------------------
def _matrix(name: str, M, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    A = np.atleast_2d(np.asarray(M, dtype=float))
    if A.ndim != 2:
        raise InputError(f"{name} must be a matrix, got shape {A.shape}")
    if (rows is not None and A.shape[0] != rows) or (cols is not None and A.shape[1] != cols):
        want = f"({rows if rows is not None else '*'}, {cols if cols is not None else '*'})"
        raise InputError(f"{name} has shape {A.shape}, expected {want}")
    if not np.isfinite(A).all():
        raise InputError(f"{name} holds a non-finite value")
    return A


def zoh(A: np.ndarray, B: np.ndarray, t_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization (Eq. 16): A_d = e^{A t_s}, B_d = int_0^{t_s} e^{A tau} d tau B.

    Both from one exponential of the augmented matrix,
    expm([[A, B], [0, 0]] t_s) = [[A_d, B_d], [0, I]] (Van Loan), which is
    exact also for singular A (integrators).
    """
    A = _matrix("zoh: A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError(f"zoh: A must be square, got shape {A.shape}")
    B = _matrix("zoh: B", B, rows=n)
    if not np.isfinite(t_s) or t_s <= 0:
        raise InputError(f"zoh: t_s = {t_s!r} s; it must be positive and finite")
    m = B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = sla.expm(M * t_s)
    return E[:n, :n], E[:n, n:]


def integrator(schedule: Schedule) -> PeriodicSS:
    """C_I (Eq. 14): x^I_{k+1} = x^I_k + Omega_k u^I_k, y^I_k = x^I_k + Omega_k u^I_k.

    Integrates its input at the ticks where the hold updates; combined with
    the hold Omega_d it is the same system (Omega_I, Sec. III.C).
    """
    m, h = schedule.n_inputs, schedule.h
    Om = np.stack([np.diag(schedule.omega(k)) for k in range(h)])
    I = np.repeat(np.eye(m)[None], h, axis=0)
    return PeriodicSS(I, Om, I, Om)


def differentiator(schedule: Schedule) -> PeriodicSS:
    """C_D (Eq. 15): x^D_{k+1} = (I - Gamma_mk) x^D_k + Gamma_mk u^D_k, y^D_k = -Gamma_mk x^D_k + Gamma_mk u^D_k.

    On the measured outputs: at a sampled tick y^D is the change since the
    channel's previous sample (x^D holds it); otherwise y^D = 0.
    """
    p, h = schedule.n_measured, schedule.h
    if p == 0:
        raise InputError("differentiator: the schedule has no measured outputs (n_measured = 0)")
    G = np.stack([np.diag(schedule.gamma_m(k)) for k in range(h)])
    I = np.eye(p)[None]
    return PeriodicSS(I - G, G, -G, G)


def _plant_sizes(Ad, Bd, Cdm, Cdr, schedule: Schedule):
    if not isinstance(schedule, Schedule):
        raise InputError(f"schedule must be a Schedule, got {type(schedule).__name__}")
    Ad = _matrix("A_d", Ad)
    n = Ad.shape[0]
    if Ad.shape != (n, n):
        raise InputError(f"A_d must be square, got shape {Ad.shape}")
    Bd = _matrix("B_d", Bd, rows=n, cols=schedule.n_inputs)
    Cdm = _matrix("C_dm", Cdm, rows=schedule.n_measured, cols=n)
    Cdr = _matrix("C_dr", Cdr, rows=schedule.n_regulated, cols=n)
    return Ad, Bd, Cdm, Cdr


def _diag_patterns(pat: np.ndarray) -> np.ndarray:
    """(h, p) 0/1 pattern -> (h, p, p) diagonal matrices."""
    h, p = pat.shape
    out = np.zeros((h, p, p))
    out[:, np.arange(p), np.arange(p)] = pat
    return out


def _ga_blocks(Ad, Bd, Cdm, Cdr, schedule: Schedule):
    """(A_a, B_a (y^C), C_a, D_ar (r~)) of Eq. 17 as (h, ., .) arrays."""
    n, m = Bd.shape
    pm, pr, h = schedule.n_measured, schedule.n_regulated, schedule.h
    Gm = _diag_patterns(schedule.gamma_pattern[:, :pm])
    Gr = _diag_patterns(schedule.gamma_pattern[:, pm:])
    Om = _diag_patterns(schedule.omega_pattern)
    na = n + m + pm
    A = np.zeros((h, na, na))
    A[:, :n, :n] = Ad
    A[:, :n, n:n + m] = Bd
    A[:, n:n + m, n:n + m] = np.eye(m)
    A[:, n + m:, :n] = Gm @ Cdm
    A[:, n + m:, n + m:] = np.eye(pm) - Gm
    B = np.zeros((h, na, m))
    B[:, :n] = Bd @ Om
    B[:, n:n + m] = Om
    C = np.zeros((h, pm + pr, na))
    C[:, :pm, :n] = Gm @ Cdm
    C[:, :pm, n + m:] = -Gm
    C[:, pm:, :n] = Gr @ Cdr
    Dr = np.zeros((h, pm + pr, pr))
    Dr[:, pm:] = -Gr
    return A, B, C, Dr, Gm, Gr


def augmented_plant(Ad: np.ndarray, Bd: np.ndarray, Cdm: np.ndarray, Cdr: np.ndarray, schedule: Schedule) -> PeriodicSS:
    """G_a = Gamma_D G_d Omega_I (Eq. 17), the plant C_K sees.

    State [x; x^I; x^D] (n + m + n_ym), inputs [y^C (m); r~ (n_yr)], outputs
    y^A = [y^D (n_ym); Gamma_rk e (n_yr)]:

        x_{k+1}   = A_d x_k + B_d x^I_k + B_d Omega_k y^C_k
        x^I_{k+1} = x^I_k + Omega_k y^C_k
        x^D_{k+1} = Gamma_mk C_dm x_k + (I - Gamma_mk) x^D_k
        y^D_k     = Gamma_mk C_dm x_k - Gamma_mk x^D_k
        (Gamma e)_k = Gamma_rk C_dr x_k - Gamma_rk r~_k

    (The printed Eq. 17 garbles the x^D row of A_a; this is the series
    product the paper describes, checked against core.periodic.systems.series.)
    """
    Ad, Bd, Cdm, Cdr = _plant_sizes(Ad, Bd, Cdm, Cdr, schedule)
    A, B, C, Dr, _, _ = _ga_blocks(Ad, Bd, Cdm, Cdr, schedule)
    D = np.concatenate([np.zeros((schedule.h, C.shape[1], B.shape[2])), Dr], axis=2)
    return PeriodicSS(A, np.concatenate([B, np.zeros((schedule.h, A.shape[1], Dr.shape[2]))], axis=2), C, D)


def h2_plant(
    Ad: np.ndarray, Bd: np.ndarray, Cdm: np.ndarray, Cdr: np.ndarray, schedule: Schedule, weights: H2Weights
) -> PeriodicSS:
    """The H2 design plant on G_a, [w; y^C] -> [z; y^A] (python-control partition: controls and measurements last).

    w = [w_x (n); w_I (m); v_m (n_ym); v_r (n_yr); v_D (n_ym)], unit-variance white noises:
      w_x enters the plant state, x_{k+1} += diag(process_noise) w_x;
      w_I enters the integrator state, x^I_{k+1} += diag(integrator_noise) w_I;
      v_m enters the measured outputs before the differentiator,
      y~_m = C_dm x + diag(measurement_noise_std) v_m, so it reaches y^D and x^D;
      v_r enters the regulated error, Gamma_rk (C_dr x + diag(regulated_noise_std) v_r);
      v_D enters the increment only, y^D += Gamma_mk diag(increment_noise_std) v_D
      (H2Weights says why it is needed).
    z = [diag(state) x (n); diag(integrator) x^I (m); diag(input_rate) y^C (m)].
    D11 = 0, D22 = 0; the reference input of G_a is left out (it does not
    change the controller). Sizes: n_w = n + m + 2 n_ym + n_yr, n_z = n + 2m.
    """
    if not isinstance(weights, H2Weights):
        raise InputError(f"h2_plant: weights must be H2Weights, got {type(weights).__name__}")
    Ad, Bd, Cdm, Cdr = _plant_sizes(Ad, Bd, Cdm, Cdr, schedule)
    A, B2, C2, _, Gm, Gr = _ga_blocks(Ad, Bd, Cdm, Cdr, schedule)
    n, m = Bd.shape
    pm, pr, h = schedule.n_measured, schedule.n_regulated, schedule.h
    na = A.shape[1]
    sx = weights.vector("process_noise", n)
    si = weights.vector("integrator_noise", m)
    sm = weights.vector("measurement_noise_std", pm)
    sr = weights.vector("regulated_noise_std", pr)
    sd = weights.vector("increment_noise_std", pm)
    nw = n + m + 2 * pm + pr
    jm = n + m  # first column of v_m in w
    B1 = np.zeros((h, na, nw))
    B1[:, :n, :n] = np.diag(sx)
    B1[:, n:n + m, n:n + m] = np.diag(si)
    B1[:, n + m:, jm:jm + pm] = Gm * sm  # Gamma_mk diag(sm): the noisy sample is stored in x^D
    D21 = np.zeros((h, pm + pr, nw))
    D21[:, :pm, jm:jm + pm] = Gm * sm
    D21[:, pm:, jm + pm:jm + pm + pr] = Gr * sr
    D21[:, :pm, jm + pm + pr:] = Gm * sd
    wx, wi, wu = weights.vector("state", n), weights.vector("integrator", m), weights.vector("input_rate", m)
    nz = n + 2 * m
    C1 = np.zeros((h, nz, na))
    C1[:, :n, :n] = np.diag(wx)
    C1[:, n:n + m, n:n + m] = np.diag(wi)
    D12 = np.zeros((h, nz, m))
    D12[:, n + m:, :] = np.diag(wu)
    Bfull = np.concatenate([B1, B2], axis=2)
    Cfull = np.concatenate([C1, C2], axis=1)
    D = np.zeros((h, nz + pm + pr, nw + m))
    D[:, :nz, nw:] = D12
    D[:, nz:, :nw] = D21
    return PeriodicSS(A, Bfull, Cfull, D)


# -- C(alpha_0) ------------------------------------------------------------------------
def local_controller(C_K: PeriodicSS, schedule: Schedule) -> PeriodicSS:
    """C(alpha_0) of Eq. 21-22: [y_m (n_ym); e (n_yr)] -> u, state [x^K; x^D; x^I].

    C_K maps [y^D; e] -> y^C (inputs u^K_1 = y^D, u^K_2 = e, Eq. 19); C_D
    feeds it from y_m and C_I integrates its output into u:

        A^c_k = [[A^K, -B^K_1 Gm, 0], [0, I - Gm, 0], [Om C^K, -Om D^K_1 Gm, I]]
        B^c_1k = [B^K_1 Gm; Gm; Om D^K_1 Gm],  B^c_2k = [B^K_2; 0; Om D^K_2]
        C^c_k = [Om C^K, -Om D^K_1 Gm, I],     D^c_1k = Om D^K_1 Gm,  D^c_2k = Om D^K_2

    with Gm = Gamma_mk, Om = Omega_k. The period is lcm(C_K.h, schedule.h).
    """
    pm, pr, m = schedule.n_measured, schedule.n_regulated, schedule.n_inputs
    if not isinstance(C_K, PeriodicSS):
        raise InputError(f"local_controller: C_K must be a PeriodicSS, got {type(C_K).__name__}")
    if C_K.ninputs != pm + pr or C_K.noutputs != m:
        raise InputError(
            f"local_controller: C_K must map {pm + pr} inputs [y^D; e] to {m} outputs y^C, "
            f"it maps {C_K.ninputs} to {C_K.noutputs}"
        )
    h = C_K.h * schedule.h // gcd(C_K.h, schedule.h)
    K = C_K if C_K.h == h else C_K.repeat(h)
    reps = h // schedule.h
    Gm = np.tile(_diag_patterns(schedule.gamma_pattern[:, :pm]), (reps, 1, 1))
    Om = np.tile(_diag_patterns(schedule.omega_pattern), (reps, 1, 1))
    nK = K.n
    AK, CK = K.A, K.C
    BK1, BK2 = K.B[:, :, :pm], K.B[:, :, pm:]
    DK1, DK2 = K.D[:, :, :pm], K.D[:, :, pm:]
    nc = nK + pm + m
    A = np.zeros((h, nc, nc))
    A[:, :nK, :nK] = AK
    A[:, :nK, nK:nK + pm] = -BK1 @ Gm
    A[:, nK:nK + pm, nK:nK + pm] = np.eye(pm) - Gm
    A[:, nK + pm:, :nK] = Om @ CK
    A[:, nK + pm:, nK:nK + pm] = -Om @ DK1 @ Gm
    A[:, nK + pm:, nK + pm:] = np.eye(m)
    B = np.zeros((h, nc, pm + pr))
    B[:, :nK, :pm] = BK1 @ Gm
    B[:, nK:nK + pm, :pm] = Gm
    B[:, nK + pm:, :pm] = Om @ DK1 @ Gm
    B[:, :nK, pm:] = BK2
    B[:, nK + pm:, pm:] = Om @ DK2
    C = np.concatenate([Om @ CK, -Om @ DK1 @ Gm, np.repeat(np.eye(m)[None], h, axis=0)], axis=2)
    D = np.concatenate([Om @ DK1 @ Gm, Om @ DK2], axis=2)
    return PeriodicSS(A, B, C, D)


