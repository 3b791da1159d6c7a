"""The helicopter's gain-scheduled multi-rate design family (paper Sec. V.C-D).

At each grid point alpha_0 = gamma_0 of the flight-path angle (the other
trim parameters phi_0 = (V_C, psidot_C, psi_CT) fixed): trim, error
Jacobians A_e, B_e (Eq. 31), ZOH at t_s (Eq. 16), the H2 plant on G_a
(Eq. 17), Theorem III.3, h2syn, and C_K. Then every C_K matrix entry is
fitted per tick by a quadratic in alpha (Sec. V.D; core.multirate.scheduling).

The family is cached on disk by a hash of its configuration, so a repeated
design loads instead of recomputing. The cache holds data only: the arrays in
``family-<key>.npz`` (read with ``allow_pickle=False``) and everything else in
``family-<key>.json``, rebuilt into a fixed list of dataclasses; nothing in it
can run code. Writes are atomic (a temporary file in the cache folder, renamed,
removed when the write fails); the folder is bounded by least-recently-used
eviction to ``$MRTRACK_CACHE_MB`` (default 500 MB); an entry of another format
version, of the wrong shape or unreadable is designed afresh.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from core.errors import InputError, MRTrackError, SynthesisError, check_finite
from core.limits import check_grid_points, check_sampling
from core.multirate.local_design import design_locals, table1_sweep
from core.multirate.schedule import Schedule
from core.multirate.scheduling import QuadraticFamily, fit_quadratic
from core.multirate.structure import H2Weights, local_controller, zoh
from core.periodic.riccati import batch_size
from core.periodic.systems import PeriodicSS, lft
from core.rotorcraft.error_space import error_jacobians, regulated_output_matrix
from core.rotorcraft.paper import paper_schedule
from core.rotorcraft.params import XCellParams
from core.rotorcraft.presets import load_weights
from core.rotorcraft.trim import Trim, trim

if TYPE_CHECKING:
    from core.flight.mission import Mission

__all__ = ["DesignConfig", "DesignFamily", "cached_family", "design_family", "design_for", "design_config_for", "dense_check",
           "frozen_closed_loops", "linearize", "table1",
           "DEFAULT_WEIGHTS"]

Progress = Callable[[float, str], None]

#: the paper's sensor noise levels (Sec. V.E): 0.02 m/s, 0.3 deg/s, 0.1 m, 0.5 deg.
NOISE_STD = (0.02, math.radians(0.3), 0.1, math.radians(0.5))


#: Weights of the H2 design plant (core.multirate.structure.h2_plant) in the error space
#: x_e = [v_e, omega_e, p_e, lambda_e]: the shipped "default" preset
#: (core/rotorcraft/presets/default.toml says where it comes from).
DEFAULT_WEIGHTS = load_weights("default")

PAPER_ALPHA_GRID_DEG = tuple(float(a) for a in range(-50, 51, 10))


@dataclass(frozen=True)
class DesignConfig:
    """Everything a design family depends on (and nothing else: it is the cache key).

    position_period: the GPS sampling period t_sp [s], a multiple of base_period;
    base_period: the base tick t_s [s] of every other channel and the inputs;
    speed [m/s], yaw_rate [rad/s], psi_ct [rad]: the fixed trim parameters phi_0;
    alpha_grid_deg: the flight-path angles of the grid points [deg];
    weights: the H2 weights and noise levels (core.multirate.structure.H2Weights).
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
        ticks = check_sampling(self.position_period, self.base_period, "DesignConfig: ")
        grid = tuple(float(a) for a in self.alpha_grid_deg)
        if len(grid) < 3:
            raise InputError(f"DesignConfig: the alpha grid needs at least 3 points for a quadratic fit, got {len(grid)}")
        check_grid_points(len(grid), ticks, "DesignConfig: ")
        if any(not math.isfinite(a) or abs(a) >= 90 for a in grid):
            raise InputError(f"DesignConfig: alpha grid values must be finite and inside (-90, 90) deg, got {grid}")
        if len(set(grid)) != len(grid) or list(grid) != sorted(grid):
            raise InputError(f"DesignConfig: the alpha grid must be strictly increasing, got {grid}")
        object.__setattr__(self, "alpha_grid_deg", grid)
        if not isinstance(self.weights, H2Weights):
            raise InputError(f"DesignConfig: weights must be H2Weights, got {type(self.weights).__name__}")
        _ = self.schedule  # validates the periods (multiple of the tick, positive) with the schedule's own message

    @property
    def schedule(self) -> Schedule:
        return paper_schedule(position_period=self.position_period, base_period=self.base_period)

    @property
    def alphas(self) -> np.ndarray:
        return np.radians(self.alpha_grid_deg)

    def single_rate(self) -> DesignConfig:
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
    (core.periodic.h2.Residuals.as_dict, plain data).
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


def linearize(config: DesignConfig, alpha: float, trim_point: Trim | None = None, model: str = "design"):
    """(A_d, B_d, C_dm, C_dr, trim) at alpha: Eq. 31 discretized with the ZOH of Eq. 16.

    y_m = x_e (C_dm = I_12) and y_r = [p_e; psi_e] (C_dr = C_er). ``model="truth"``
    linearizes the 16-state truth model (flapping, rotor speed, governor) about its
    own trim instead, with C_dm = [I_12 0]: the plant the designed loop really
    closes around, for checks (the design itself is always on the 12-state model).
    """
    tr = trim_point or trim(config.speed, alpha, config.yaw_rate, config.psi_ct, model=model)
    A_e, B_e = error_jacobians(tr, model=model)
    Ad, Bd = zoh(A_e, B_e, config.base_period)
    Cm = np.eye(12, A_e.shape[0])
    return Ad, Bd, Cm, regulated_output_matrix() @ Cm, tr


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
    from core.cache_dir import cache_root

    return cache_root()


# -- the disk cache: npz + JSON, never pickle --------------------------------------------------------
CACHE_FORMAT = 1  # bump when the stored layout changes: older entries are then designed afresh
DEFAULT_CACHE_MB = 500.0


def _cache_limit_bytes() -> float:
    raw = os.environ.get("MRTRACK_CACHE_MB", "")
    try:
        mb = float(raw) if raw.strip() else DEFAULT_CACHE_MB
    except ValueError:
        mb = DEFAULT_CACHE_MB
    return max(mb, 0.0) * 1e6 if math.isfinite(mb) else DEFAULT_CACHE_MB * 1e6


def _stored_classes() -> dict[str, type]:
    """The only types a cache entry may rebuild (by name): plain frozen dataclasses of numbers and arrays."""
    return {c.__name__: c for c in (DesignFamily, DesignConfig, H2Weights, Trim, XCellParams, PeriodicSS,
                                    QuadraticFamily)}


def _encode(obj, arrays: list[np.ndarray]):
    """``obj`` as JSON data, its arrays appended to ``arrays`` (referenced by index); TypeError otherwise."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, float, np.integer, np.floating)):
        return obj.item() if isinstance(obj, np.generic) else obj
    if isinstance(obj, np.ndarray):
        if obj.dtype == object:
            raise TypeError("object arrays are not stored")
        arrays.append(obj)
        return {"__array__": len(arrays) - 1}
    if isinstance(obj, (tuple, list)):
        return {"__tuple__": [_encode(v, arrays) for v in obj]} if isinstance(obj, tuple) else \
            [_encode(v, arrays) for v in obj]
    if isinstance(obj, dict) and all(isinstance(k, str) for k in obj):  # data only (the Riccati residuals)
        return {"__dict__": {k: _encode(v, arrays) for k, v in obj.items()}}
    if is_dataclass(obj) and type(obj).__name__ in _stored_classes():
        return {"__class__": type(obj).__name__,
                "fields": {f.name: _encode(getattr(obj, f.name), arrays) for f in fields(obj) if f.init}}
    raise TypeError(f"a {type(obj).__name__} is not stored in the design cache")


def _decode(data, arrays):
    if isinstance(data, list):
        return [_decode(v, arrays) for v in data]
    if not isinstance(data, dict):
        return data
    if "__array__" in data:
        return arrays[f"a{int(data['__array__'])}"]
    if "__tuple__" in data:
        return tuple(_decode(v, arrays) for v in data["__tuple__"])
    if "__dict__" in data:
        return {str(k): _decode(v, arrays) for k, v in data["__dict__"].items()}
    cls = _stored_classes()[data["__class__"]]  # KeyError for any other name: the entry is refused
    return cls(**{k: _decode(v, arrays) for k, v in data["fields"].items()})


def _atomic_write(path: Path, write: Callable[[object], None]) -> None:
    """``write(file)`` to a temporary file beside ``path``, then rename it onto ``path``;
    the temporary file is removed whatever fails."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _entry_paths(key: str) -> tuple[Path, Path]:
    root = _cache_dir()
    return root / f"family-{key}.npz", root / f"family-{key}.json"


def _check_family(fam: DesignFamily, config: DesignConfig) -> None:
    """A loaded family must be the one asked for, with the shapes its schedule implies (ValueError otherwise)."""
    if not isinstance(fam, DesignFamily) or fam.config != config:
        raise ValueError("another configuration")
    N, h = len(config.alphas), config.schedule.h
    if not (len(fam.trims) == len(fam.controllers) == len(fam.reports) == N and np.shape(fam.norms) == (N,)
            and np.shape(fam.alphas) == (N,) and np.allclose(fam.alphas, config.alphas)):
        raise ValueError("wrong number of grid points")
    if any(K.h != h for K in fam.controllers) or fam.fit.coeffs.shape[:2] != (3, h):
        raise ValueError("wrong period")
    if not all(isinstance(t, Trim) for t in fam.trims) or not all(np.all(np.isfinite(K.A)) for K in fam.controllers):
        raise ValueError("bad entries")


def cached_family(config: DesignConfig) -> DesignFamily | None:
    """The family :func:`design_family` designed before for ``config``, from $MRTRACK_CACHE, or None (not
    there, of another format version, the wrong shape, unreadable): a lookup that never designs."""
    return _cache_load(config)


def _cache_load(config: DesignConfig) -> DesignFamily | None:
    """The cached family for ``config``, or None (missing, other version, wrong shape, unreadable)."""
    npz, js = _entry_paths(config.key())
    if not (npz.is_file() and js.is_file()):
        return None
    try:
        meta = json.loads(js.read_text())
        if meta.get("format") != CACHE_FORMAT:
            return None
        raw = npz.read_bytes()
        if hashlib.sha256(raw).hexdigest() != meta.get("npz_sha256"):
            return None  # the two files are not one entry
        import io

        with np.load(io.BytesIO(raw), allow_pickle=False) as arrays:
            fam = _decode(meta["family"], {k: arrays[k] for k in arrays.files})
        _check_family(fam, config)
    except Exception:  # anything wrong with an entry means: design afresh
        return None
    now = None
    for p in (npz, js):  # recently used: eviction goes by modification time
        try:
            os.utime(p, now)
        except OSError:
            pass
    return fam


def _cache_store(fam: DesignFamily) -> None:
    """Store ``fam`` (npz first, then the JSON that names the npz's hash), then evict to the size limit."""
    npz, js = _entry_paths(fam.config.key())
    arrays: list[np.ndarray] = []
    try:
        data = _encode(fam, arrays)
    except TypeError:
        return
    import io

    buf = io.BytesIO()
    np.savez(buf, **{f"a{i}": a for i, a in enumerate(arrays)})
    raw = buf.getvalue()
    meta = {"format": CACHE_FORMAT, "key": fam.config.key(), "npz_sha256": hashlib.sha256(raw).hexdigest(),
            "family": data}
    try:
        npz.parent.mkdir(parents=True, exist_ok=True)
        _atomic_write(npz, lambda fh: fh.write(raw))
        _atomic_write(js, lambda fh: fh.write(json.dumps(meta).encode()))
    except OSError:
        return
    evict_cache()


def evict_cache(limit_bytes: float | None = None) -> list[Path]:
    """Remove the least recently used cache entries until the folder holds at most ``limit_bytes``
    (default ``$MRTRACK_CACHE_MB``); returns the removed files. Temporary files of writes that
    died (older than an hour) and entries of the old pickle format go too."""
    limit = _cache_limit_bytes() if limit_bytes is None else float(limit_bytes)
    root = _cache_dir()
    removed: list[Path] = []
    try:
        files = [p for p in root.iterdir() if p.name.startswith(("family-", ".family-")) and p.is_file()]
    except OSError:
        return removed
    import time

    entries: dict[str, list[Path]] = {}
    for p in files:
        if p.name.startswith(".") and p.name.endswith(".tmp"):
            try:
                if time.time() - p.stat().st_mtime > 3600:
                    p.unlink()
                    removed.append(p)
            except OSError:
                pass
            continue
        if p.suffix == ".pkl":  # the old format is never read: it only takes room
            try:
                p.unlink()
                removed.append(p)
            except OSError:
                pass
            continue
        entries.setdefault(p.stem, []).append(p)

    def stat(p: Path) -> tuple[float, int]:
        try:
            st = p.stat()
            return st.st_mtime, st.st_size
        except OSError:
            return 0.0, 0

    info = sorted(((max(stat(p)[0] for p in ps), sum(stat(p)[1] for p in ps), ps) for ps in entries.values()),
                  key=lambda e: e[0])
    total = sum(size for _, size, _ in info)
    for _, size, ps in info:  # oldest first
        if total <= limit:
            break
        for p in ps:
            try:
                p.unlink()
                removed.append(p)
            except OSError:
                pass
        total -= size
    return removed


#: what numpy and LAPACK raise when a synthesis runs out of digits (inf or NaN entries, an SVD that does
#: not converge): turned into a SynthesisError naming the weights by :func:`numeric_failure`
NUMERIC_FAILURES = (ValueError, ArithmeticError, np.linalg.LinAlgError)


def numeric_failure(exc: BaseException, weights: H2Weights, where: str) -> SynthesisError:
    """A SynthesisError for a synthesis that failed in its arithmetic, naming the largest weight and the
    smallest positive one (the usual cause: weights many decades apart, whose products overflow or lose
    every digit), with numpy's or LAPACK's own words."""
    entries = [(float(v), f.name) for f in fields(weights) for v in getattr(weights, f.name)]
    big = max(entries)
    small = min((e for e in entries if e[0] > 0), default=big)
    return SynthesisError(f"{where}: the synthesis failed numerically ({type(exc).__name__}: {exc}); the largest "
                          f"weight is {big[1]} = {big[0]:.6g} and the smallest positive one {small[1]} = "
                          f"{small[0]:.6g}: bring the weights closer together", "numerics")


def design_family(config: DesignConfig, progress: Progress | None = None, cache: bool = True) -> DesignFamily:
    """Design C_K at every grid point and fit the quadratic family (Sec. V.D).

    Raises TrimError for a grid point outside the flight envelope and
    SynthesisError (with the Theorem III.3 report) for a failed design,
    each naming the grid point (the first in the grid's order). The syntheses of
    all grid points run as one batch (core.multirate.local_design.design_locals).
    ``progress(fraction, text)`` is called after each grid point's linearization
    and once the syntheses are done. With ``cache``, a family designed before with the same
    config is loaded from $MRTRACK_CACHE (default ~/.cache/mrtrack).
    """
    import time

    t0 = time.perf_counter()
    if cache:
        fam = _cache_load(config)
        if fam is not None:
            if progress:
                progress(1.0, "loaded from cache")
            return fam
    sch = config.schedule
    N = len(config.alphas)
    where = lambda a: f"grid point gamma = {math.degrees(a):.4g} deg"  # noqa: E731
    points, trims, failed = [], [], None
    for i, a in enumerate(config.alphas):
        try:
            *point, tr = linearize(config, float(a))
        except Exception as exc:  # the grid points before it are designed first: an earlier failure is named first
            failed = exc
            break
        points.append(tuple(point))
        trims.append(tr)
        if progress:
            progress(0.5 * (i + 1) / N, f"linearized {where(a)} ({i + 1}/{N})")
    Ks, norms, reports, residuals = [], [], [], []
    step = batch_size(sch.h)  # the syntheses batched (core.periodic.h2.h2syns), a bounded batch at a time
    for j in range(0, len(points), step):
        try:
            designs = design_locals(points[j:j + step], sch, config.weights)
        except MRTrackError as exc:
            exc.args = (f"{where(config.alphas[j])}: {exc}",) + exc.args[1:]
            raise
        except NUMERIC_FAILURES as exc:
            raise numeric_failure(exc, config.weights, where(config.alphas[j])) from exc
        for a, d in zip(config.alphas[j:j + step], designs):
            if isinstance(d, NUMERIC_FAILURES) and not isinstance(d, MRTrackError):
                raise numeric_failure(d, config.weights, where(a)) from d
            if isinstance(d, Exception):
                d.args = (f"{where(a)}: {d}",) + d.args[1:]
                raise d
            Ks.append(d.C_K)  # only what the family keeps: a LocalDesign holds its plant and Riccati solutions
            norms.append(d.norm)
            reports.append(str(d.report))
            residuals.append(d.h2.residuals.as_dict())
        if progress:
            progress(0.5 + 0.5 * len(Ks) / N, f"designed {len(Ks)} of {N} grid points")
    if failed is not None:
        failed.args = (f"{where(config.alphas[len(points)])}: {failed}",) + failed.args[1:]
        raise failed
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
        _cache_store(fam)
    return fam


def design_config_for(mission: Mission, sensors: str = "multi", position_period: float = 0.4,
                      weights: H2Weights | None = None, base_period: float = 0.02) -> DesignConfig:
    """The configuration :func:`design_for` designs (checked on construction, nothing designed)."""
    cfg = DesignConfig(speed=mission.design_speed, yaw_rate=mission.design_yaw_rate, psi_ct=mission.design_psi_ct,
                       position_period=position_period, base_period=base_period,
                       **({} if weights is None else {"weights": weights}))
    if sensors == "single":
        cfg = cfg.single_rate()
    elif sensors != "multi":
        raise InputError(f"sensors = {sensors!r} must be 'multi' or 'single'")
    return cfg


def design_for(mission: Mission, sensors: str = "multi", progress=None, position_period: float = 0.4,
               weights: H2Weights | None = None, base_period: float = 0.02) -> DesignFamily:
    """The design family a mission is flown with: phi_0 from the mission, multi- or single-rate sensors,
    the GPS period [s], the H2 weights (default: DesignConfig's) and the base tick [s]."""
    return design_family(design_config_for(mission, sensors, position_period, weights, base_period), progress=progress)


def frozen_closed_loops(design: DesignFamily, alphas, model: str = "design") -> list[PeriodicSS]:
    """The frozen-alpha loops y^A -> C_K(alpha) -> y^C around G_a(alpha), each with its own
    trim and linearization and the interpolated C_K (the reference input left out).
    ``model="truth"``: G_a built on the truth model's linearization (:func:`linearize`)."""
    return [_frozen_loop(design, float(a), model) for a in alphas]


def _frozen_loop(design: DesignFamily, alpha: float, model: str) -> PeriodicSS:
    """One loop of :func:`frozen_closed_loops`, at ``alpha``."""
    from core.multirate.structure import augmented_plant

    sch = design.schedule
    m = sch.n_inputs
    Ad, Bd, Cm, Cr, _ = linearize(design.config, alpha, model=model)
    Ga = augmented_plant(Ad, Bd, Cm, Cr, sch)
    # [w; u] -> [y; y] with w entering like u: lft closes u = C_K y, the loop matrix is what counts
    P = PeriodicSS(Ga.A, np.concatenate([Ga.B[:, :, :m]] * 2, axis=2), np.concatenate([Ga.C] * 2, axis=1),
                   np.zeros((sch.h, 2 * Ga.noutputs, 2 * m)))
    return lft(P, design.fit.controller(alpha), Ga.noutputs, m)


def dense_check(design: DesignFamily, n: int = 201, model: str = "design",
                progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A posteriori check (Sec. V.D): the largest closed-loop multiplier modulus with the
    interpolated controller, on n frozen alpha values spanning the grid.

    Each point uses the true linearization at that alpha (its own trim), not an
    interpolated plant; ``model="truth"`` closes the loop around the truth model's
    linearization instead. ``progress(fraction, text)`` is called after each point (an
    exception it raises stops the check there: the dashboard's worker cancels it so). Returns
    (alphas [rad], radii).
    """
    lo, hi = design.alpha_range
    alphas = np.linspace(lo, hi, int(n))
    radii = np.empty(alphas.size)
    for i, a in enumerate(alphas):
        radii[i] = _frozen_loop(design, float(a), model).spectral_radius()
        if progress:
            progress((i + 1) / alphas.size, f"dense check {i + 1}/{alphas.size}")
    return alphas, radii


def table1(config: DesignConfig, periods: Sequence[float] = (0.02, 0.04, 0.1, 0.2, 0.4), alpha: float = 0.0):
    """Closed-loop H2 norm against the position sampling period at one operating point (Table 1)."""
    tr = trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    return table1_sweep(
        A_e, B_e, np.eye(A_e.shape[0]), regulated_output_matrix(), config.weights, periods,
        schedule_for=lambda T: paper_schedule(position_period=T, base_period=config.base_period),
    )
