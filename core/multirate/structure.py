"""Multi-rate regulator structure (paper Sec. II.B and III, Eq. 5-22).

Pieces, in the paper's notation (Sec. II.B and III):

- :class:`Schedule`: the base tick t_s and the 0/1 patterns Gamma_k (outputs
  sampled at tick k) and Omega_k (inputs updated at tick k), Eq. 5. The
  outputs are y = [y_m; y_r]: the first ``n_measured`` are the measured
  outputs y_m, the last ``n_regulated`` the regulated outputs y_r, so that
  Gamma_k = diag(Gamma_mk, Gamma_rk).
- :func:`zoh`: the sample-and-hold discretization G_d (Eq. 16).
- :func:`integrator` (C_I, Eq. 14) and :func:`differentiator` (C_D, Eq. 15).
- :func:`augmented_plant`: G_a = Gamma_D G_d Omega_I (Eq. 17) and
  :func:`h2_plant`, the H2 design plant built on it.
- :func:`theorem_iii3`: the four sufficient conditions for G_a to be
  stabilizable and detectable, each with its evidence.
- :func:`local_controller`: C(alpha_0) of Eq. 21-22 from C_K, C_D, C_I.
- :func:`design_local`: check, build, synthesize (core.periodic.h2.h2syn), compose.
- :func:`table1_sweep`: closed-loop H2 norm against the slow channel's period.

Everything here is plant-agnostic: a plant is (A_d, B_d, C_dm, C_dr).

The method in prose: docs/theory.md, sections 1-2.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field
from math import gcd
from typing import Callable, Sequence

import numpy as np
import scipy.linalg as sla

from core.errors import InputError, SynthesisError
from core.periodic.h2 import H2Result, h2syn
from core.periodic.systems import PeriodicSS, _pbh_failures

__all__ = [
    "Schedule",
    "H2Weights",
    "Condition",
    "TheoremReport",
    "LocalDesign",
    "SweepResult",
    "zoh",
    "integrator",
    "differentiator",
    "augmented_plant",
    "h2_plant",
    "theorem_iii3",
    "local_controller",
    "design_local",
    "table1_sweep",
]

_REL_TICK_TOL = 1e-9



#: the largest pattern period h [ticks] a Schedule accepts: co-prime channel periods multiply
#: (e.g. 9973 and 10007 ticks give h = 1e8, 5.6 GB of patterns alone), and every periodic
#: matrix of the design has h copies
MAX_PERIOD_TICKS = 10_000


def _lcm(values: Sequence[int]) -> int:
    h = 1
    for v in values:
        h = h * v // gcd(h, v)
    return h


def _ticks(kind: str, name: str, period: float, base: float) -> int:
    """A channel period in ticks; refuses a non-positive period or one that is not a multiple of t_s."""
    if not np.isfinite(period) or period <= 0:
        raise InputError(f"Schedule: {kind} channel {name} has period {period!r} s; it must be positive and finite")
    q = period / base
    k = int(round(q))
    if k < 1 or abs(q - k) > _REL_TICK_TOL * q:
        raise InputError(
            f"Schedule: {kind} channel {name} has period {period!r} s = {q:.12g} base ticks of {base!r} s; "
            f"it must be an integer multiple of the base tick (to {_REL_TICK_TOL:g} relative)"
        )
    return k


@dataclass(frozen=True)
class Schedule:
    """Multi-rate sample and hold schedule (paper Eq. 5).

    Output channel i (of y = [y_m; y_r]) is sampled at tick k when
    (k - output_offsets[i]) mod T_i = 0, with T_i = output_periods[i] / t_s
    ticks; input channel j is updated likewise. Periods are in seconds,
    offsets in ticks (0 <= offset < T_i). The period of the pattern is
    h = lcm of all T_i. ``gamma(k)`` and ``omega(k)`` are the diagonals of
    Gamma_k and Omega_k; ``gamma_m(k)`` / ``gamma_r(k)`` split gamma(k) into
    its measured (first ``n_measured``) and regulated (last ``n_regulated``)
    parts.

    :meth:`from_patterns` builds a schedule from explicit, possibly irregular,
    Gamma/Omega patterns instead (then the periods only record h * t_s).
    """

    base_period: float
    output_periods: tuple[float, ...]
    input_periods: tuple[float, ...]
    output_offsets: tuple[int, ...] | None = None
    input_offsets: tuple[int, ...] | None = None
    n_regulated: int = 0
    output_names: tuple[str, ...] | None = None
    input_names: tuple[str, ...] | None = None
    patterns: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        t_s = self.base_period
        if not isinstance(t_s, (int, float, np.floating, np.integer)) or not np.isfinite(t_s) or t_s <= 0:
            raise InputError(f"Schedule: base_period = {t_s!r} s; it must be a positive finite number")
        object.__setattr__(self, "base_period", float(t_s))
        for attr in ("output_periods", "input_periods"):
            vals = tuple(float(v) for v in np.atleast_1d(np.asarray(getattr(self, attr), dtype=float)))
            if not vals:
                raise InputError(f"Schedule: {attr} is empty; give at least one channel")
            object.__setattr__(self, attr, vals)
        p, m = len(self.output_periods), len(self.input_periods)
        if int(self.n_regulated) != self.n_regulated or not 0 <= self.n_regulated <= p:
            raise InputError(f"Schedule: n_regulated = {self.n_regulated!r}; it must be an integer from 0 to {p} "
                             "(the number of outputs)")
        object.__setattr__(self, "n_regulated", int(self.n_regulated))
        for attr, count, default in (
            ("output_names", p, lambda i: f"y{i}"),
            ("input_names", m, lambda i: f"u{i}"),
        ):
            names = getattr(self, attr)
            names = tuple(default(i) for i in range(count)) if names is None else tuple(str(s) for s in names)
            if len(names) != count:
                raise InputError(f"Schedule: {attr} has {len(names)} names for {count} channels")
            object.__setattr__(self, attr, names)

        if self.patterns is not None:
            gamma, omega = (np.array(P, dtype=float) for P in self.patterns)
            for nm, P, count in (("gamma", gamma, p), ("omega", omega, m)):
                if P.ndim != 2 or P.shape[1] != count or P.shape[0] < 1:
                    raise InputError(f"Schedule.from_patterns: {nm} must have shape (h, {count}), got {P.shape}")
                if not np.all((P == 0) | (P == 1)):
                    bad = P[(P != 0) & (P != 1)][0]
                    raise InputError(f"Schedule.from_patterns: {nm} holds {bad!r}; entries must be 0 or 1")
            if gamma.shape[0] > MAX_PERIOD_TICKS:
                raise InputError(f"Schedule.from_patterns: period h = {gamma.shape[0]} ticks; the limit is {MAX_PERIOD_TICKS}")
            if gamma.shape[0] != omega.shape[0]:
                raise InputError(f"Schedule.from_patterns: gamma has period {gamma.shape[0]}, omega {omega.shape[0]}; "
                                 "they must agree")
        else:
            out_t = [_ticks("output", n, T, t_s) for n, T in zip(self.output_names, self.output_periods)]
            in_t = [_ticks("input", n, T, t_s) for n, T in zip(self.input_names, self.input_periods)]
            offs = {}
            for attr, names, ticks in (("output_offsets", self.output_names, out_t), ("input_offsets", self.input_names, in_t)):
                o = getattr(self, attr)
                o = (0,) * len(ticks) if o is None else tuple(np.atleast_1d(o).tolist())
                if len(o) != len(ticks):
                    raise InputError(f"Schedule: {attr} has {len(o)} entries for {len(ticks)} channels")
                for n, off, T in zip(names, o, ticks):
                    if int(off) != off or not 0 <= off < T:
                        raise InputError(
                            f"Schedule: {attr[:-8]} channel {n} has offset {off!r} ticks; it must be an integer "
                            f"from 0 to {T - 1} (its period is {T} ticks)"
                        )
                offs[attr] = tuple(int(v) for v in o)
                object.__setattr__(self, attr, offs[attr])
            h = _lcm(out_t + in_t)
            if h > MAX_PERIOD_TICKS:
                raise InputError(
                    f"Schedule: the channel periods {sorted(set(out_t + in_t))} ticks give a pattern period "
                    f"h = lcm = {h} ticks; the limit is {MAX_PERIOD_TICKS} (every periodic matrix has h copies)"
                )
            k = np.arange(h)[:, None]
            gamma = ((k - np.array(offs["output_offsets"])) % np.array(out_t) == 0).astype(float)
            omega = ((k - np.array(offs["input_offsets"])) % np.array(in_t) == 0).astype(float)
        gamma.setflags(write=False)
        omega.setflags(write=False)
        object.__setattr__(self, "patterns", (gamma, omega))

    def _key(self) -> tuple:
        g, o = self.patterns
        return (self.base_period, self.n_regulated, self.output_names, self.input_names, g.tobytes(), g.shape,
                o.tobytes(), o.shape)

    def __eq__(self, other: object) -> bool:  # two schedules are equal when their patterns are
        return isinstance(other, Schedule) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @classmethod
    def from_patterns(
        cls,
        base_period: float,
        gamma: np.ndarray,
        omega: np.ndarray,
        n_regulated: int = 0,
        output_names: Sequence[str] | None = None,
        input_names: Sequence[str] | None = None,
    ) -> Schedule:
        """A schedule from explicit 0/1 patterns: gamma (h, p) and omega (h, m), row k = tick k.

        Allows irregular patterns and channels that are never sampled (which
        Theorem III.3 (ii) then reports).
        """
        gamma = np.atleast_2d(np.asarray(gamma, dtype=float))
        omega = np.atleast_2d(np.asarray(omega, dtype=float))
        h = gamma.shape[0]
        T = h * float(base_period) if np.isfinite(base_period) else base_period
        return cls(
            base_period,
            (T,) * gamma.shape[1],
            (T,) * omega.shape[1],
            n_regulated=n_regulated,
            output_names=None if output_names is None else tuple(output_names),
            input_names=None if input_names is None else tuple(input_names),
            patterns=(gamma, omega),
        )

    # -- sizes and patterns ------------------------------------------------------
    @property
    def h(self) -> int:
        """The period of the pattern in ticks (lcm of the channel periods)."""
        return self.patterns[0].shape[0]

    @property
    def n_outputs(self) -> int:
        return len(self.output_periods)

    @property
    def n_measured(self) -> int:
        return self.n_outputs - self.n_regulated

    @property
    def n_inputs(self) -> int:
        return len(self.input_periods)

    @property
    def gamma_pattern(self) -> np.ndarray:
        """(h, p) 0/1: row k is the diagonal of Gamma_k."""
        return self.patterns[0]

    @property
    def omega_pattern(self) -> np.ndarray:
        """(h, m) 0/1: row k is the diagonal of Omega_k."""
        return self.patterns[1]

    def gamma(self, k: int) -> np.ndarray:
        """Diagonal of Gamma_k (outputs sampled at tick k), k taken modulo h."""
        return self.patterns[0][k % self.h]

    def omega(self, k: int) -> np.ndarray:
        """Diagonal of Omega_k (inputs updated at tick k), k taken modulo h."""
        return self.patterns[1][k % self.h]

    def gamma_m(self, k: int) -> np.ndarray:
        """Diagonal of Gamma_mk (measured outputs)."""
        return self.gamma(k)[: self.n_measured]

    def gamma_r(self, k: int) -> np.ndarray:
        """Diagonal of Gamma_rk (regulated outputs)."""
        return self.gamma(k)[self.n_measured:]

    def describe(self) -> str:
        """Plain-text table: for each channel, the ticks (of 0..h-1) at which it is sampled / updated."""
        lines = [f"base tick t_s = {self.base_period:g} s, period h = {self.h} ticks = {self.h * self.base_period:g} s"]
        for kind, names, pat in (("output", self.output_names, self.gamma_pattern),
                                 ("input", self.input_names, self.omega_pattern)):
            for i, n in enumerate(names):
                ticks = np.flatnonzero(pat[:, i])
                role = ""
                if kind == "output":
                    role = " (regulated)" if i >= self.n_measured else " (measured)"
                when = "never" if ticks.size == 0 else (
                    "every tick" if ticks.size == self.h else "ticks " + ", ".join(str(t) for t in ticks)
                )
                verb = "sampled" if kind == "output" else "updated"
                lines.append(f"  {kind} {n}{role}: {verb} {when}")
        return "\n".join(lines)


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

    The first six fields are in the order of the issue that specified them;
    the two noises the synthesis needs besides come last.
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


# -- Theorem III.3 ---------------------------------------------------------------------
@dataclass(frozen=True)
class Condition:
    """One condition of Theorem III.3: its name, short key, pass/fail and the evidence in words."""

    name: str
    key: str
    passed: bool
    evidence: str


@dataclass(frozen=True)
class TheoremReport:
    """The four conditions of Theorem III.3, in order (i)-(iv)."""

    conditions: tuple[Condition, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.conditions)

    @property
    def failed(self) -> tuple[Condition, ...]:
        return tuple(c for c in self.conditions if not c.passed)

    def __getitem__(self, key: str) -> Condition:
        for c in self.conditions:
            if c.key == key or c.name.startswith(f"({key})"):
                return c
        raise KeyError(key)

    def __str__(self) -> str:
        return "\n".join(f"{c.name}: {'pass' if c.passed else 'FAIL'} - {c.evidence}" for c in self.conditions)


def _fmt(lam: complex) -> str:
    lam = complex(lam)
    return f"{lam.real:.6g}" if abs(lam.imag) < 1e-12 else f"{lam.real:.6g}{lam.imag:+.6g}j"


def theorem_iii3(
    Ad: np.ndarray, Bd: np.ndarray, Cdm: np.ndarray, Cdr: np.ndarray, schedule: Schedule, tol: float = 1e-9
) -> TheoremReport:
    """Check the sufficient conditions of Theorem III.3 for G_a to be stabilizable and detectable.

    (i)   (A_d, B_d) stabilizable and (A_d, C_d) detectable, C_d = [C_dm; C_dr] (PBH);
    (ii)  every output sampled and every input updated at least once per period;
    (iii) non-pathological sampling: no two distinct eigenvalues on or outside
          the unit circle of F = [[A_d, B_d], [0, I_m]] (the plant's and the
          integrators' eigenvalue 1) share their h-th power. This is the
          paper's (iii): a unit-modulus lambda != 1 with lambda^h = 1 collides
          with the integrators' 1, and distinct unstable lambda_i, lambda_j with
          lambda_i^h = lambda_j^h collide with each other. lambda = 1 itself is
          the integrators' own eigenvalue, not a distinct one, and is allowed
          (the plant's integrators, e.g. positions); condition (iv) covers it.
          Two eigenvalues share the h-th power when their moduli agree and their
          arguments differ by 2 pi q / h for an integer q != 0 mod h (tested to
          1e-7 relative, so that round-off splitting of a repeated eigenvalue
          is not mistaken for a distinct pair);
    (iv)  [[A_d - I, B_d], [C_dr, 0]] has rank n + m = n + n_yr: no transmission
          zero at z = 1 from the input to the regulated output (needs n_yr = m).

    ``tol`` is the margin of "on or outside the unit circle" (|lambda| >= 1 - tol).
    """
    Ad, Bd, Cdm, Cdr = _plant_sizes(Ad, Bd, Cdm, Cdr, schedule)
    n, m = Bd.shape
    h = schedule.h
    conds = []

    # (i)
    unstab = _pbh_failures(Ad, Bd, tol)
    undet = _pbh_failures(Ad.T, np.vstack([Cdm, Cdr]).T, tol)
    ev = []
    if unstab:
        ev.append("(A_d, B_d) is not stabilizable: uncontrollable eigenvalue(s) " + ", ".join(_fmt(l) for l in unstab))
    if undet:
        ev.append("(A_d, C_d) is not detectable: unobservable eigenvalue(s) " + ", ".join(_fmt(l) for l in undet))
    conds.append(Condition(
        "(i) stabilizable and detectable", "stabilizable/detectable", not ev,
        "; ".join(ev) if ev else "every eigenvalue of A_d with |lambda| >= 1 passes the PBH tests",
    ))

    # (ii)
    never = [f"output {schedule.output_names[i]} is never sampled"
             for i in np.flatnonzero(~schedule.gamma_pattern.any(axis=0))]
    never += [f"input {schedule.input_names[j]} is never updated"
              for j in np.flatnonzero(~schedule.omega_pattern.any(axis=0))]
    conds.append(Condition(
        "(ii) every channel sampled or updated once per period", "sampled once per period", not never,
        "; ".join(never) + f" in the period of {h} ticks" if never else f"every channel is used within h = {h} ticks",
    ))

    # (iii)
    eig = np.concatenate([np.linalg.eigvals(Ad), np.ones(m)])
    big = eig[np.abs(eig) >= 1.0 - tol]
    pairs = []
    big = [complex(z) for z in big]  # Python scalars: the double loop is cheap in them
    for a in range(len(big)):
        for b in range(a + 1, len(big)):
            la, lb = big[a], big[b]
            if abs(abs(la) - abs(lb)) > 1e-7 * max(abs(la), abs(lb)):
                continue
            d = (cmath.phase(la) - cmath.phase(lb)) * h / (2 * math.pi)
            q = round(d)
            if abs(d - q) < 1e-7 * max(1.0, abs(d)) and q % h != 0:
                pairs.append((la, lb))
    if pairs:
        text = "; ".join(
            f"eigenvalues {_fmt(a)} and {_fmt(b)} are distinct but both have {h}-th power {_fmt(a ** h)}"
            + (" (the integrators' eigenvalue is 1)" if abs(b - 1) < 1e-12 or abs(a - 1) < 1e-12 else "")
            for a, b in pairs[:4]
        )
    else:
        text = f"no two distinct eigenvalues with |lambda| >= 1 of [[A_d, B_d], [0, I]] share their {h}-th power"
    conds.append(Condition("(iii) non-pathological sampling", "non-pathological sampling", not pairs, text))

    # (iv)
    pr = Cdr.shape[0]
    M = np.block([[Ad - np.eye(n), Bd], [Cdr, np.zeros((pr, m))]])
    s = np.linalg.svd(M, compute_uv=False)
    thr = 1e-9 * max(1.0, s[0] if s.size else 0.0)
    rank = int(np.sum(s > thr))
    ok = rank == n + m == n + pr
    smin = s[-1] if s.size else 0.0
    if ok:
        text = f"[[A_d - I, B_d], [C_dr, 0]] has full rank {rank} (smallest singular value {smin:.3g})"
    else:
        text = (
            f"[[A_d - I, B_d], [C_dr, 0]] is {n + pr}x{n + m} with rank {rank} (needs {n + m} = {n + pr}; "
            f"smallest singular value {smin:.3g}): "
            + ("a transmission zero at z = 1 from the input to the regulated output" if n + m == n + pr
               else f"the number of regulated outputs ({pr}) must equal the number of inputs ({m})")
        )
    conds.append(Condition("(iv) no transmission zero at z = 1", "zero at z = 1", ok, text))
    return TheoremReport(tuple(conds))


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


# -- the design pipeline -----------------------------------------------------------------
@dataclass(frozen=True)
class LocalDesign:
    """Result of :func:`design_local`.

    C_K: y^A -> y^C (state: prediction of G_a's state [x; x^I; x^D]);
    controller: C(alpha_0), [y_m; e] -> u, state [x^K; x^D; x^I] (Eq. 22);
    closed_loop: w -> z of the H2 plant with C_K; norm: its H2 norm (Eq. 33);
    plant: the H2 design plant (:func:`h2_plant`); report: Theorem III.3;
    h2: the full synthesis result.
    """

    C_K: PeriodicSS
    controller: PeriodicSS
    norm: float
    plant: PeriodicSS
    report: TheoremReport
    h2: H2Result

    @property
    def closed_loop(self) -> PeriodicSS:
        return self.h2.closed_loop  # formed on first use (core.periodic.h2.H2Result)


def design_local(
    Ad: np.ndarray, Bd: np.ndarray, Cdm: np.ndarray, Cdr: np.ndarray, schedule: Schedule, weights: H2Weights
) -> LocalDesign:
    """One local design at a frozen operating point (Sec. III.D, V.D).

    Checks Theorem III.3 first and raises SynthesisError (``condition`` = the
    first failed condition's key; the message is the full report) when a
    condition fails; then builds the H2 plant, synthesizes C_K with
    core.periodic.h2.h2syn and composes C(alpha_0).
    """
    report = theorem_iii3(Ad, Bd, Cdm, Cdr, schedule)
    if not report.passed:
        raise SynthesisError(
            "design_local: Theorem III.3 fails, G_a may not be stabilizable and detectable:\n" + str(report),
            report.failed[0].key,
        )
    P = h2_plant(Ad, Bd, Cdm, Cdr, schedule, weights)
    res = h2syn(P, schedule.n_outputs, schedule.n_inputs)
    return LocalDesign(
        C_K=res.controller,
        controller=local_controller(res.controller, schedule),
        norm=res.norm,
        plant=P,
        report=report,
        h2=res,
    )


@dataclass(frozen=True)
class SweepResult:
    """Closed-loop H2 norm against the slow channel's sampling period (paper Table 1).

    periods (s), h (ticks per period), norms (nan where the design failed),
    errors (the failure message or None), all of the same length.
    """

    periods: np.ndarray
    h: np.ndarray
    norms: np.ndarray
    errors: tuple[str | None, ...]


def table1_sweep(
    A: np.ndarray,
    B: np.ndarray,
    Cm: np.ndarray,
    Cr: np.ndarray,
    weights: H2Weights,
    periods: Sequence[float],
    schedule_for: Callable[[float], Schedule],
) -> SweepResult:
    """Closed-loop H2 norm of :func:`design_local` for each slow-channel period (Table 1).

    (A, B, Cm, Cr) is the continuous-time plant (Eq. 11); ``schedule_for(T)``
    gives the schedule with the slow channel at period T (the paper's suite:
    core.rotorcraft.paper.paper_schedule). Each point discretizes at the schedule's
    base tick (Eq. 16). A failed design gives nan and its message, so a
    sweep always returns every point.
    """
    norms, hs, errors = [], [], []
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for T in periods:
        try:
            sch = schedule_for(float(T))
            if sch.base_period not in cache:
                cache[sch.base_period] = zoh(A, B, sch.base_period)
            Ad, Bd = cache[sch.base_period]
            d = design_local(Ad, Bd, Cm, Cr, sch, weights)
            norms.append(d.norm)
            hs.append(sch.h)
            errors.append(None)
        except (InputError, SynthesisError) as exc:
            norms.append(np.nan)
            hs.append(0)
            errors.append(str(exc))
    return SweepResult(np.asarray(periods, dtype=float), np.asarray(hs), np.asarray(norms), tuple(errors))
