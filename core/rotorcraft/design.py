"""The helicopter's gain-scheduled multi-rate design family (paper Sec. V.C-D).

At each grid point alpha_0 = gamma_0 of the flight-path angle (the other
trim parameters phi_0 = (V_C, psidot_C, psi_CT) fixed): trim, error
Jacobians A_e, B_e (Eq. 31), ZOH at t_s (Eq. 16), the H2 plant on G_a
(Eq. 17), Theorem III.3, h2syn, and C_K. Then every C_K matrix entry is
fitted per tick by a quadratic in alpha (Sec. V.D; core.scheduling).

The family is cached on disk by a hash of its configuration, so a repeated
design loads instead of recomputing.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import pickle
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from core.errors import InputError, check_finite
from core.multirate import H2Weights, Schedule, design_local, local_controller, table1_sweep, zoh
from core.periodic import PeriodicSS, lft
from core.rotorcraft.error_space import error_jacobians, regulated_output_matrix
from core.rotorcraft.trim import Trim, trim
from core.scheduling import QuadraticFamily, fit_quadratic

__all__ = ["DesignConfig", "DesignFamily", "design_family", "dense_check", "frozen_closed_loops", "linearize", "table1",
           "DEFAULT_WEIGHTS"]

Progress = Callable[[float, str], None]

#: the paper's sensor noise levels (Sec. V.E): 0.02 m/s, 0.3 deg/s, 0.1 m, 0.5 deg.
NOISE_STD = (0.02, math.radians(0.3), 0.1, math.radians(0.5))


def _per_channel(v, w, p, lam) -> tuple[float, ...]:
    return (v,) * 3 + (w,) * 3 + (p,) * 3 + (lam,) * 3


#: Weights of the H2 design plant (core.multirate.h2_plant) in the error space
#: x_e = [v_e, omega_e, p_e, lambda_e]. The input-increment weight sets the
#: bandwidth: it must stay low enough for the truth model's flapping (tau_e ~
#: 0.1 s) and rotor dynamics, which the 12-state design model leaves out. With
#: input_rate = 20 the design-model loop is stable but the truth-model loop
#: has a multiplier of modulus 12.7 per period; with 1000 it is 0.81 (both
#: measured at V = 1 m/s, gamma = 0). The increment noise sets how fast the
#: filter settles the differentiator states.
DEFAULT_WEIGHTS = H2Weights(
    state=_per_channel(0.5, 0.5, 1.0, 1.0),
    integrator=0.0,
    input_rate=(1000.0, 1000.0, 1000.0, 500.0),
    process_noise=_per_channel(0.02, 0.02, 0.002, 0.002),
    integrator_noise=1e-2,
    measurement_noise_std=_per_channel(*NOISE_STD),
    regulated_noise_std=(NOISE_STD[2],) * 3 + (NOISE_STD[3],),
    increment_noise_std=_per_channel(*NOISE_STD),
)

PAPER_ALPHA_GRID_DEG = tuple(float(a) for a in range(-50, 51, 10))


@dataclass(frozen=True)
class DesignConfig:
    """Everything a design family depends on (and nothing else: it is the cache key).

    position_period: the GPS sampling period t_sp [s], a multiple of base_period;
    base_period: the base tick t_s [s] of every other channel and the inputs;
    speed [m/s], yaw_rate [rad/s], psi_ct [rad]: the fixed trim parameters phi_0;
    alpha_grid_deg: the flight-path angles of the grid points [deg];
    weights: the H2 weights and noise levels (core.multirate.H2Weights).
    """

    position_period: float = 0.4
    base_period: float = 0.02
    speed: float = 1.0
    yaw_rate: float = 0.0
    psi_ct: float = 0.0
    alpha_grid_deg: tuple[float, ...] = PAPER_ALPHA_GRID_DEG
    weights: H2Weights = field(default=DEFAULT_WEIGHTS)

    def __post_init__(self) -> None:
        for name in ("position_period", "base_period", "speed", "yaw_rate", "psi_ct"):
            check_finite(f"DesignConfig: {name}", getattr(self, name))
        if self.base_period <= 0:
            raise InputError(f"DesignConfig: base_period = {self.base_period} s must be positive")
        grid = tuple(float(a) for a in self.alpha_grid_deg)
        if len(grid) < 3:
            raise InputError(f"DesignConfig: the alpha grid needs at least 3 points for a quadratic fit, got {len(grid)}")
        if any(not math.isfinite(a) or abs(a) >= 90 for a in grid):
            raise InputError(f"DesignConfig: alpha grid values must be finite and inside (-90, 90) deg, got {grid}")
        if len(set(grid)) != len(grid) or list(grid) != sorted(grid):
            raise InputError(f"DesignConfig: the alpha grid must be strictly increasing, got {grid}")
        object.__setattr__(self, "alpha_grid_deg", grid)
        if not isinstance(self.weights, H2Weights):
            raise InputError(f"DesignConfig: weights must be H2Weights, got {type(self.weights).__name__}")
        self.schedule  # validates the periods (multiple of the tick, positive) with the schedule's own message

    @property
    def schedule(self) -> Schedule:
        return Schedule.paper(position_period=self.position_period, base_period=self.base_period)

    @property
    def alphas(self) -> np.ndarray:
        return np.radians(self.alpha_grid_deg)

    def single_rate(self) -> "DesignConfig":
        """The same design with every output at the base tick (the paper's single-rate comparison)."""
        return DesignConfig(self.base_period, self.base_period, self.speed, self.yaw_rate, self.psi_ct,
                            self.alpha_grid_deg, self.weights)

    def key(self) -> str:
        """A stable hash of the configuration and of the library's source (the disk-cache key):
        a family designed by other code (another model, another synthesis) is never loaded."""
        blob = json.dumps(asdict(self), sort_keys=True, default=repr).encode() + _code_fingerprint()
        return hashlib.sha256(blob).hexdigest()[:20]


@dataclass(frozen=True)
class DesignFamily:
    """A designed family: per grid point the trim, C_K and H2 norm; the quadratic fit.

    alphas [rad]; trims; controllers (C_K, y^A -> y^C, h2syn's observer form);
    norms (closed-loop H2 norm per grid point, Eq. 33); fit (QuadraticFamily);
    residuals: per grid point, the Riccati residuals of its synthesis
    (core.h2.Residuals.as_dict, plain data).
    Picklable, so it can come back from a worker process.
    """

    config: DesignConfig
    alphas: np.ndarray
    trims: tuple[Trim, ...]
    controllers: tuple[PeriodicSS, ...]
    norms: np.ndarray
    fit: QuadraticFamily
    reports: tuple[str, ...]
    design_s: float = 0.0
    residuals: tuple[dict, ...] = ()

    @property
    def schedule(self) -> Schedule:
        return self.config.schedule

    @property
    def alpha_range(self) -> tuple[float, float]:
        return float(self.alphas.min()), float(self.alphas.max())

    def local_controller(self, alpha: float) -> PeriodicSS:
        """C(alpha) (Eq. 21-22) with the interpolated C_K."""
        return local_controller(self.fit.controller(alpha), self.schedule)

    def trim_at(self, alpha: float) -> Trim:
        c = self.config
        return trim(c.speed, alpha, c.yaw_rate, c.psi_ct)


def linearize(config: DesignConfig, alpha: float, trim_point: Trim | None = None):
    """(A_d, B_d, C_dm, C_dr, trim) at alpha: Eq. 31 discretized with the ZOH of Eq. 16.

    y_m = x_e (C_dm = I_12) and y_r = [p_e; psi_e] (C_dr = C_er).
    """
    tr = trim_point or trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    Ad, Bd = zoh(A_e, B_e, config.base_period)
    return Ad, Bd, np.eye(A_e.shape[0]), regulated_output_matrix(), tr


@functools.lru_cache(maxsize=1)
def _code_fingerprint() -> bytes:
    """sha256 of every core/*.py source file, read once per process."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.digest()


def _cache_dir() -> Path:
    return Path(os.environ.get("MRTRACK_CACHE", Path.home() / ".cache" / "mrtrack"))


def design_family(config: DesignConfig, progress: Progress | None = None, cache: bool = True) -> DesignFamily:
    """Design C_K at every grid point and fit the quadratic family (Sec. V.D).

    Raises TrimError for a grid point outside the flight envelope and
    SynthesisError (with the Theorem III.3 report) for a failed design,
    each naming the grid point. ``progress(fraction, text)`` is called after
    each grid point. With ``cache``, a family designed before with the same
    config is loaded from $MRTRACK_CACHE (default ~/.cache/mrtrack).
    """
    import time

    t0 = time.perf_counter()
    path = _cache_dir() / f"family-{config.key()}.pkl"
    if cache and path.is_file():
        try:
            with path.open("rb") as fh:
                fam = pickle.load(fh)
            if isinstance(fam, DesignFamily) and fam.config == config:
                if progress:
                    progress(1.0, "loaded from cache")
                return fam
        except Exception:  # a stale or partial cache file: design afresh
            pass
    sch = config.schedule
    trims, Ks, norms, reports, residuals = [], [], [], [], []
    N = len(config.alphas)
    for i, a in enumerate(config.alphas):
        where = f"grid point gamma = {math.degrees(a):.4g} deg"
        try:
            Ad, Bd, Cm, Cr, tr = linearize(config, float(a))
            d = design_local(Ad, Bd, Cm, Cr, sch, config.weights)
        except Exception as exc:
            exc.args = (f"{where}: {exc}",) + exc.args[1:]
            raise
        trims.append(tr)
        Ks.append(d.C_K)
        norms.append(d.norm)
        reports.append(str(d.report))
        residuals.append(d.h2.residuals.as_dict())
        if progress:
            progress((i + 1) / N, f"designed {where} ({i + 1}/{N})")
    fam = DesignFamily(
        config=config,
        alphas=config.alphas,
        trims=tuple(trims),
        controllers=tuple(Ks),
        norms=np.asarray(norms),
        fit=fit_quadratic(config.alphas, Ks),
        reports=tuple(reports),
        design_s=time.perf_counter() - t0,
        residuals=tuple(residuals),
    )
    if cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            with tmp.open("wb") as fh:
                pickle.dump(fam, fh)
            tmp.replace(path)  # atomic: a concurrent reader never sees half a file
        except OSError:
            pass
    return fam


def frozen_closed_loops(design: DesignFamily, alphas) -> list[PeriodicSS]:
    """The frozen-alpha loops y^A -> C_K(alpha) -> y^C around G_a(alpha), each with its own
    trim and linearization and the interpolated C_K (the reference input left out)."""
    from core.multirate import augmented_plant

    sch = design.schedule
    m = sch.n_inputs
    loops = []
    for a in alphas:
        Ad, Bd, Cm, Cr, _ = linearize(design.config, float(a))
        Ga = augmented_plant(Ad, Bd, Cm, Cr, sch)
        # [w; u] -> [y; y] with w entering like u: lft closes u = C_K y, the loop matrix is what counts
        P = PeriodicSS(Ga.A, np.concatenate([Ga.B[:, :, :m]] * 2, axis=2), np.concatenate([Ga.C] * 2, axis=1),
                       np.zeros((sch.h, 2 * Ga.noutputs, 2 * m)))
        loops.append(lft(P, design.fit.controller(float(a)), Ga.noutputs, m))
    return loops


def dense_check(design: DesignFamily, n: int = 201) -> tuple[np.ndarray, np.ndarray]:
    """A posteriori check (Sec. V.D): the largest closed-loop multiplier modulus with the
    interpolated controller, on n frozen alpha values spanning the grid.

    Each point uses the true linearization at that alpha (its own trim), not an
    interpolated plant. Returns (alphas [rad], radii).
    """
    lo, hi = design.alpha_range
    alphas = np.linspace(lo, hi, int(n))
    return alphas, np.array([cl.spectral_radius() for cl in frozen_closed_loops(design, alphas)])


def table1(config: DesignConfig, periods: Sequence[float] = (0.02, 0.04, 0.1, 0.2, 0.4), alpha: float = 0.0):
    """Closed-loop H2 norm against the position sampling period at one operating point (Table 1)."""
    tr = trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    return table1_sweep(
        A_e, B_e, np.eye(A_e.shape[0]), regulated_output_matrix(), config.weights, periods,
        schedule_for=lambda T: Schedule.paper(position_period=T, base_period=config.base_period),
    )
