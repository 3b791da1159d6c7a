"""The multi-rate sampling schedule (paper Sec. II.B, Eq. 5).

:class:`Schedule`: the base tick t_s and the 0/1 patterns Gamma_k (outputs sampled at tick k)
and Omega_k (inputs updated at tick k). The outputs are y = [y_m; y_r]: the first
``n_measured`` are the measured outputs y_m, the last ``n_regulated`` the regulated outputs
y_r, so that Gamma_k = diag(Gamma_mk, Gamma_rk).

The method in prose: docs/theory.md, section 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import gcd
from typing import Sequence

import numpy as np

from core.errors import InputError

__all__ = ["Schedule", "MAX_PERIOD_TICKS"]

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
    # None (the default) makes them: y0, y1, ... and u0, ... and the patterns from the periods. __post_init__
    # always fills them, so they are typed as they are read.
    output_names: tuple[str, ...] = None  # type: ignore[assignment]
    input_names: tuple[str, ...] = None  # type: ignore[assignment]
    patterns: tuple[np.ndarray, np.ndarray] = field(default=None, repr=False, compare=False)  # type: ignore[assignment]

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
            output_names=None if output_names is None else tuple(output_names),  # type: ignore[arg-type]
            input_names=None if input_names is None else tuple(input_names),  # type: ignore[arg-type]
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


