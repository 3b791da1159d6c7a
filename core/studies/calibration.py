"""Weight calibration: H2 weights whose normalized Table 1 matches a target (``mrtrack calibrate``).

The paper's weights are not published, only the trend they produce: Table 1's
closed-loop H2 norm against the GPS period t_sp, which grows by 37 % from
t_sp = 0.02 s to 0.4 s. With our default weights it grows by 0.3 %, because
the norm is dominated by the integrator random walk landing on the
input-increment output. This module fits three scalar factors of a start
preset, on log scales,

    x = log([position weight factor, input-rate factor, integrator-noise factor]),

so that the normalized Table 1, ``h2(t_sp) / h2(t_sp[0])`` at V = 1 m/s,
gamma = 0 (:func:`core.rotorcraft.design.table1`), matches the target, by
scipy's bounded nonlinear least squares (``least_squares``, trust-region
reflective, forward differences in x) on the residuals

    d_T = log(h2(T) / h2(T_0)) - log(target(T) / target(T_0)),  T = t_sp[1:],
    r_T = sign(d_T) max(|d_T| - 0.005, 0)

(a trend within 0.5 % counts as matched: the target leaves a valley of
solutions, and along it the input-rate weight is nearly undetermined), plus
soft terms that pick a point in the valley: a stability margin on the truth
model, small steady errors, and a weak anchor 1e-3 (x - x_0) to the start;
subject to two constraints, added as hinge penalties that vanish when they hold:

- the designed loop closed around the *truth* model's linearization (flapping,
  rotor speed, governor: :func:`core.rotorcraft.design.dense_check` with
  ``model="truth"``) is stable at every grid point of each mission's family,
  with the largest multiplier below :data:`RHO_LIMIT`;
- a noise-free flight of each mission reaches steady state: the mean |p_e| over
  the last 2 s of every segment is below :data:`SETTLE_LIMIT_M`.

Weak points: the penalties are not smooth at their boundary, and the fit is
local (from the start preset); a synthesis that fails, or a flight that
diverges, gives a large constant residual rather than a gradient.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import least_squares

from core.errors import InputError, MRTrackError
from core.flight.mission import Mission, load_mission
from core.multirate.structure import H2Weights
from core.rotorcraft.design import PAPER_ALPHA_GRID_DEG, DesignConfig, dense_check, design_family, table1
from core.rotorcraft.paper import PAPER_TABLE1, TABLE1_PERIODS
from core.rotorcraft.presets import load_weights
from core.toml_input import Field, check_table, read_toml

__all__ = ["CalibrationTarget", "CalibrationResult", "calibrate",
           "apply_factors", "steady_errors", "RHO_LIMIT", "SETTLE_LIMIT_M"]

MAX_TARGET_BYTES = 64 * 1024  # a target file: a few dozen periods and norms
#: the field table of a target file (core.toml_input.check_table)
TARGET_FIELDS = {"periods": Field("number list", True), "h2": Field("number list", True)}

#: the largest truth-model multiplier the calibration accepts (stable with a margin)
RHO_LIMIT = 0.99
#: the largest mean |p_e| over the last 2 s of a segment the calibration accepts [m]
SETTLE_LIMIT_M = 0.01
#: the penalties aim inside the limits, so that the fitted point keeps a margin (the truth
#: model off the grid, and the nonlinear flight, need one)
_RHO_AIM, _SETTLE_AIM_M = 0.95, 0.008
_SOFT = 0.01
#: the shape residual's dead zone: a normalized Table 1 within 0.5 % of the target counts as matched
SHAPE_TOLERANCE = 0.005
_ANCHOR = 1e-3

FACTOR_NAMES = ("position weight", "input-rate weight", "integrator noise")
#: the coarse start grid: input-rate factors and integrator-noise factors (position factor 1)
COARSE_FACTORS = ((1.0, 0.3, 0.1, 0.03), (1.0, 0.1, 0.01, 1e-3))
_BOUNDS = (math.log(1e-4), math.log(1e4))


@dataclass(frozen=True)
class CalibrationTarget:
    """A normalized Table 1 to fit: t_sp values [s] (increasing, the first is the base tick)
    and the H2 norms (any scale: only the ratios to the first count)."""

    periods: tuple[float, ...] = TABLE1_PERIODS
    h2: tuple[float, ...] = PAPER_TABLE1
    source: str = "paper"

    def __post_init__(self) -> None:
        p, v = tuple(float(x) for x in self.periods), tuple(float(x) for x in self.h2)
        if len(p) < 2 or len(p) != len(v):
            raise InputError(f"calibration target {self.source}: needs at least 2 periods and as many h2 values, "
                             f"got {len(p)} and {len(v)}")
        if any(not math.isfinite(x) or x <= 0 for x in p + v):
            raise InputError(f"calibration target {self.source}: periods and h2 values must be finite and positive")
        if list(p) != sorted(set(p)):
            raise InputError(f"calibration target {self.source}: periods {p} must be strictly increasing")
        object.__setattr__(self, "periods", p)
        object.__setattr__(self, "h2", v)

    @property
    def normalized(self) -> np.ndarray:
        return np.asarray(self.h2) / self.h2[0]

    @classmethod
    def load(cls, name_or_path: str) -> CalibrationTarget:
        """"paper", or a TOML file with ``periods = [...]`` [s] and ``h2 = [...]``."""
        if name_or_path == "paper":
            return cls()
        path = Path(name_or_path)
        if not path.is_file():
            raise InputError(f"calibration target {name_or_path!r} is neither 'paper' nor a readable TOML file")
        what = f"calibration target {path}"
        data = check_table(read_toml(path, what, MAX_TARGET_BYTES), TARGET_FIELDS, what)
        return cls(tuple(data["periods"]), tuple(data["h2"]), source=str(path))


def apply_factors(start: H2Weights, factors: Sequence[float]) -> H2Weights:
    """``start`` with its position-error weights, input-increment weights and integrator
    noise multiplied by ``factors`` (in :data:`FACTOR_NAMES` order)."""
    fp, fr, fi = (float(f) for f in factors)
    state = np.asarray(start.vector("state", 12))
    state[6:9] *= fp
    return replace(start, state=tuple(state), input_rate=tuple(fr * np.asarray(start.input_rate)),
                   integrator_noise=tuple(fi * np.asarray(start.integrator_noise)))


def steady_errors(run) -> list[float]:
    """Mean |p_e| [m] over the last 2 s of every segment the run reached."""
    out = []
    for i in np.unique(run.segment):
        sel = run.segment == i
        last = sel & (run.t >= run.t[sel].max() - 2.0)
        out.append(float(np.linalg.norm(run.x_e[last, 6:9], axis=1).mean()))
    return out


@dataclass(frozen=True)
class Evaluation:
    """One point of the search: the factors, the normalized Table 1 and the constraints."""

    factors: tuple[float, float, float]
    normalized: tuple[float, ...] | None  # None when a synthesis failed
    truth_radius: float | None
    steady_m: tuple[float, ...] | None
    status: str  # the flight's status, or the error that stopped the evaluation
    seconds: float

    @property
    def feasible(self) -> bool:
        return (self.status == "ok" and self.truth_radius is not None and self.truth_radius < RHO_LIMIT
                and self.steady_m is not None and max(self.steady_m) < SETTLE_LIMIT_M)


@dataclass(frozen=True)
class CalibrationResult:
    weights: H2Weights
    target: CalibrationTarget
    start: H2Weights
    best: Evaluation
    first: Evaluation
    evaluations: int
    seconds: float
    missions: tuple[str, ...]
    grid_deg: tuple[float, ...]
    message: str = ""
    history: tuple[Evaluation, ...] = field(default=(), repr=False)

    def shape_error(self, ev: Evaluation | None = None) -> float:
        """Largest relative difference between the achieved and the target normalized Table 1."""
        ev = ev or self.best
        if ev.normalized is None:
            return math.inf
        return float(np.max(np.abs(np.asarray(ev.normalized) / self.target.normalized - 1.0)))

    def report(self) -> dict:
        """The JSON report of ``mrtrack calibrate``."""
        def point(ev: Evaluation) -> dict:
            return {
                "factors": dict(zip(FACTOR_NAMES, ev.factors)),
                "normalized_table1": list(ev.normalized) if ev.normalized is not None else None,
                "shape_max_relative_error": self.shape_error(ev),
                "truth_model_max_multiplier": ev.truth_radius,
                "steady_p_e_m": list(ev.steady_m) if ev.steady_m is not None else None,
                "flight_status": ev.status,
                "feasible": ev.feasible,
            }

        return {
            "target": {"source": self.target.source, "periods_s": list(self.target.periods),
                       "h2": list(self.target.h2), "normalized": list(self.target.normalized)},
            "start": point(self.first),
            "achieved": point(self.best),
            "constraints": {
                "truth_model_max_multiplier_limit": RHO_LIMIT,
                "truth_model_margin": RHO_LIMIT - self.best.truth_radius if self.best.truth_radius else None,
                "steady_p_e_limit_m": SETTLE_LIMIT_M,
                "steady_p_e_margin_m": SETTLE_LIMIT_M - max(self.best.steady_m) if self.best.steady_m else None,
            },
            "weights": {k: list(v) for k, v in self.weights.__dict__.items()},
            "missions": list(self.missions),
            "alpha_grid_deg": list(self.grid_deg),
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "message": self.message,
        }


def _evaluate(start: H2Weights, factors, target: CalibrationTarget, missions: tuple[Mission, ...],
              grid_deg: tuple[float, ...]) -> Evaluation:
    from core.flight.simulate import SimSettings, simulate  # simulate imports design: keep the module light

    t0 = time.perf_counter()
    factors = tuple(float(f) for f in factors)
    try:
        w = apply_factors(start, factors)
        base = target.periods[0]
        sweep = table1(DesignConfig(speed=1.0, base_period=base, weights=w), target.periods)
        if any(sweep.errors):
            err = next(e for e in sweep.errors if e)
            return Evaluation(factors, None, None, None, f"Table 1 synthesis failed: {err}", time.perf_counter() - t0)
        norms = np.asarray(sweep.norms)
        radius, steady, status = 0.0, [], "ok"
        for mission in missions:
            cfg = DesignConfig(position_period=0.4, base_period=base, speed=mission.design_speed,
                               yaw_rate=mission.design_yaw_rate, psi_ct=mission.design_psi_ct,
                               alpha_grid_deg=grid_deg, weights=w)
            fam = design_family(cfg, cache=False)
            radius = max(radius, float(dense_check(fam, len(grid_deg), model="truth")[1].max()))
            run = simulate(fam, mission, SimSettings())
            steady += steady_errors(run)
            if run.status != "ok":
                status = f"{mission.name}: {run.status}"
        return Evaluation(factors, tuple(norms / norms[0]), radius, tuple(steady), status,
                          time.perf_counter() - t0)
    except MRTrackError as exc:
        return Evaluation(factors, None, None, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)


def _residuals(ev: Evaluation, target: CalibrationTarget) -> np.ndarray:
    n = len(target.periods) - 1
    if ev.normalized is None:
        return np.full(n + 4, 10.0)
    assert ev.truth_radius is not None and ev.steady_m is not None  # set together with normalized
    d = np.log(np.asarray(ev.normalized[1:])) - np.log(target.normalized[1:])
    # inside the tolerance every shape is as good: the soft terms below then pick the point
    shape = np.sign(d) * np.maximum(np.abs(d) - SHAPE_TOLERANCE, 0.0)
    stab = max(0.0, ev.truth_radius - _RHO_AIM) / 0.005
    worst = max(ev.steady_m)
    settle = 10.0 if ev.status != "ok" else max(0.0, worst - _SETTLE_AIM_M) / 0.001
    # the compromise: prefer a stability margin on the truth model and small steady errors
    soft_margin = _SOFT * ev.truth_radius
    soft_settle = _SOFT * math.log1p(worst / 1e-3)
    return np.concatenate([shape, [stab, settle, soft_margin, soft_settle]])


def _score(ev: Evaluation, target: CalibrationTarget) -> float:
    return float(np.sum(_residuals(ev, target) ** 2))


def calibrate(target: CalibrationTarget = CalibrationTarget(), start: H2Weights | str = "default",
              missions: Sequence[Mission | str] = ("paper-ramp", "paper-helix"), grid_deg: Sequence[float] = PAPER_ALPHA_GRID_DEG,
              x0: Sequence[float] | None = None, max_evaluations: int = 200,
              progress: Callable[[int, Evaluation, float], None] | None = None) -> CalibrationResult:
    """Fit the three factors of :data:`FACTOR_NAMES` (module docstring) from ``start``
    (a preset name or H2Weights), beginning at log-factors ``x0``.

    Without ``x0``, the search first scores a coarse grid of input-rate and
    integrator-noise factors (:data:`COARSE_FACTORS`, 16 evaluations) and starts the
    least squares from the best: the target's valley is narrow and, from the flat
    default preset, the straight way to it crosses the truth-model stability limit.

    Each evaluation designs Table 1 (len(target.periods) syntheses), each mission's family
    on ``grid_deg`` and flies the mission noise-free: about 2 s for the two paper missions
    on this machine class.
    ``progress(k, evaluation, score)`` is called after every evaluation. The best
    evaluation seen is returned (feasible ones first), whatever the optimizer's last point.
    """
    start_w = load_weights(start) if isinstance(start, str) else start
    if not isinstance(start_w, H2Weights):
        raise InputError(f"calibrate: start must be a preset name or H2Weights, got {type(start).__name__}")
    flown = tuple(load_mission(m) if isinstance(m, str) else m for m in missions)
    if not flown:
        raise InputError("calibrate: missions is empty; the constraints need at least one mission")
    grid = tuple(float(a) for a in grid_deg)
    if int(max_evaluations) != max_evaluations or max_evaluations < 1:
        raise InputError(f"calibrate: max_evaluations = {max_evaluations} must be a positive integer")
    x_start: np.ndarray | None = None
    if x0 is not None:
        x_start = np.asarray(x0, dtype=float)
        if x_start.shape != (3,) or not np.isfinite(x_start).all():
            raise InputError(f"calibrate: x0 must hold 3 finite log-factors, got {x_start!r}")
        x_start = np.clip(x_start, *_BOUNDS)
    t_start = time.perf_counter()
    history: list[Evaluation] = []
    memo: dict[tuple, Evaluation] = {}

    class _Budget(Exception):
        pass

    def evaluate(x: np.ndarray) -> Evaluation:
        key = tuple(np.round(x, 12))
        if key not in memo:
            if len(history) >= max_evaluations:
                raise _Budget
            ev = _evaluate(start_w, np.exp(x), target, flown, grid)
            memo[key] = ev
            history.append(ev)
            if progress is not None:
                progress(len(history), ev, _score(ev, target))
        return memo[key]

    def fun(x: np.ndarray) -> np.ndarray:
        # a weak anchor to the start: along the valley the target leaves a factor undetermined
        # (the input-rate weight barely matters once the integrator noise is small)
        return np.concatenate([_residuals(evaluate(x), target), _ANCHOR * (x - anchor)])

    message = ""
    try:
        if x_start is None:
            coarse = [np.log([1.0, fr, fi]) for fr in COARSE_FACTORS[0] for fi in COARSE_FACTORS[1]]
            x_start = min(coarse, key=lambda x: _score(evaluate(x), target))
        anchor = x_start
        sol = least_squares(fun, x_start, bounds=_BOUNDS, diff_step=1e-3, x_scale=1.0, xtol=1e-4, ftol=1e-6)
        message = sol.message
    except _Budget:
        message = f"stopped after {max_evaluations} evaluations (the budget)"
    first = history[0]
    best = min(history, key=lambda ev: (not ev.feasible, _score(ev, target)))
    return CalibrationResult(
        weights=apply_factors(start_w, best.factors), target=target, start=start_w, best=best, first=first,
        evaluations=len(history), seconds=time.perf_counter() - t_start, missions=tuple(m.name for m in flown), grid_deg=grid,
        message=message, history=tuple(history),
    )
