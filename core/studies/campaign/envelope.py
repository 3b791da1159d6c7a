"""A small seed campaign of one design, in process: the envelope of the flown paths and the error samples.

What the dashboard's "Robustness" view draws: ``seeds`` flights of one design over sensor-noise
seeds (and whatever else ``settings`` sets: wind, model error, outage), flown by
core.flight.simulate.simulate_many on threads. Per tick t_k, over the flights still flying at t_k:

- the per-axis envelope of the flown position, p_lo[k] = min_s p_s(t_k), p_hi[k] = max_s p_s(t_k) [m];
- the largest position error, radius[k] = max_s |p_s(t_k) - p_C(t_k)| [m] (a tube around the
  reference that holds every flown path);
- the paths themselves, every ``stride``-th tick, for drawing (float32, (S, M, 3); NaN after a
  flight ended early);

and per flight the peak and RMS |p_E| [m] and the RMS |psi_E| [deg] (core.flight.metrics.flight_metrics)
and the status, the samples of the error histogram. A flight that stopped early counts in the
envelope up to its last tick only.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from core.errors import InputError
from core.fleet.registry import input_max
from core.flight.metrics import flight_metrics
from core.flight.mission import Mission
from core.flight.simulate import SimSettings, simulate_many
from core.rotorcraft.design import DesignFamily

__all__ = ["SeedEnvelope", "seed_envelope", "MAX_ENVELOPE_SEEDS"]

#: the most flights one envelope may ask for (a browser chooses the number)
MAX_ENVELOPE_SEEDS = 256


@dataclass(frozen=True)
class SeedEnvelope:
    seeds: tuple[int, ...]
    t: np.ndarray  # (N,) s
    p_ref: np.ndarray  # (N, 3) m
    p_lo: np.ndarray  # (N, 3) m
    p_hi: np.ndarray  # (N, 3) m
    radius: np.ndarray  # (N,) m
    paths: np.ndarray  # (S, M, 3) float32, every stride-th tick
    path_t: np.ndarray  # (M,) s
    status: tuple[str, ...]
    peak_p_E_m: np.ndarray  # (S,)
    rms_p_E_m: np.ndarray  # (S,)
    rms_psi_E_deg: np.ndarray  # (S,)

    @property
    def success_rate(self) -> float:
        return float(np.mean([s == "ok" for s in self.status]))

    def histogram(self, metric: str = "peak_p_E_m", bins: int = 20) -> tuple[np.ndarray, np.ndarray]:
        """(counts, edges) of a metric over the flights that have it (numpy.histogram)."""
        if metric not in ("peak_p_E_m", "rms_p_E_m", "rms_psi_E_deg"):
            raise InputError(f"histogram: metric {metric!r} is not peak_p_E_m, rms_p_E_m or rms_psi_E_deg")
        if not 1 <= int(bins) <= 200:
            raise InputError(f"histogram: bins = {bins} must be in [1, 200]")
        v = getattr(self, metric)
        return np.histogram(v[np.isfinite(v)], bins=int(bins))


#: the default flight settings of an envelope: the paper's sensor noise (a frozen dataclass, shared safely)
NOISY = SimSettings(noise=True)


def seed_envelope(design: DesignFamily, mission: Mission, seeds: int | Sequence[int] = 32,
                  settings: SimSettings = NOISY, stride: int = 5, workers: int | None = None,
                  cancel: Callable[[], bool] | None = None,
                  settings_of: Callable[[int], SimSettings] | None = None) -> SeedEnvelope:
    """Fly ``mission`` once per seed (``seeds``: a count N for 0..N-1, or the seeds) with ``settings``
    (its seed replaced; noise as it says), or with ``settings_of(seed)`` when given (each seed its own model
    error and gusts: core.studies.robustness_factors), and return the envelope (module docstring)."""
    seed_list = tuple(range(int(seeds))) if isinstance(seeds, (int, np.integer)) else tuple(int(s) for s in seeds)
    if not 1 <= len(seed_list) <= MAX_ENVELOPE_SEEDS:
        raise InputError(f"seed envelope: {len(seed_list)} seeds; give 1 to {MAX_ENVELOPE_SEEDS}")
    if not 1 <= int(stride) <= 1000:
        raise InputError(f"seed envelope: stride = {stride} must be in [1, 1000] ticks")
    per_seed = [settings_of(s) if settings_of is not None else dataclasses.replace(settings, seed=s)
                for s in seed_list]
    runs = simulate_many(design, mission, per_seed, workers=workers, cancel=cancel)
    failed = [r for r in runs if r.status == "failed"]
    if len(failed) == len(runs):
        raise InputError(f"seed envelope: every flight failed: {failed[0].meta.get('error', '')}")
    longest = max(runs, key=lambda r: len(r.t))
    n = len(longest.t)
    P = np.full((len(runs), n, 3), np.nan)
    E = np.full((len(runs), n), np.nan)
    for i, r in enumerate(runs):
        k = len(r.t)
        P[i, :k] = r.x[:, 6:9]
        E[i, :k] = np.linalg.norm(r.p_E, axis=1)
    u_max = input_max(design)
    metrics = [flight_metrics(r, u_max, mission.duration) if r.status != "failed" and len(r.t) else None for r in runs]
    nan = float("nan")
    idx = np.arange(0, n, int(stride))
    return SeedEnvelope(
        seeds=seed_list, t=longest.t.copy(), p_ref=longest.p_ref.copy(),
        p_lo=np.nanmin(P, axis=0), p_hi=np.nanmax(P, axis=0), radius=np.nanmax(E, axis=0),
        paths=P[:, idx].astype(np.float32), path_t=longest.t[idx].copy(),
        status=tuple(r.status for r in runs),
        peak_p_E_m=np.array([m.peak_p_E_m if m else nan for m in metrics]),
        rms_p_E_m=np.array([m.rms_p_E_m if m else nan for m in metrics]),
        rms_psi_E_deg=np.array([m.rms_psi_E_deg if m else nan for m in metrics]),
    )
