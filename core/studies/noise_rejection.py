"""Sensor-noise rejection of a design: what the measurement noise alone does to a flight.

The paper's second flight (Sec. V.E, Fig. 7) retunes the H2 weights so that the
noise on the measurements (sigma_v 0.02 m/s, sigma_omega 0.3 deg/s, sigma_p
0.1 m, sigma_lambda 0.5 deg) moves the vehicle little. The measure here is the
difference of two flights of the same design on the same mission: one with the
noise (seed ``s``), one without. Tracking error, trims and transients cancel in
the difference; what remains is the noise's effect:

- body-rate deviation: RMS over the ticks of omega_noisy - omega_clean, per
  axis p, q, r [deg/s];
- attitude deviation: RMS of lambda_E,noisy - lambda_E,clean, per axis roll,
  pitch, yaw [deg];
- RMS |p_E| of the noisy flight [m] (what a user sees as tracking);
- the settle error of the noise-free flight: the largest mean |p_e| over the
  last 2 s of a segment [m].

Both flights run on the truth model with the same controller, so the numbers
are a property of the weights, not of one run's luck; several seeds show the
spread.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from core.rotorcraft.model import P, R

__all__ = ["NoiseRejection", "noise_rejection"]


@dataclass(frozen=True)
class NoiseRejection:
    """Per seed: ``rate_dev_deg_s[i]`` (p, q, r) and ``attitude_dev_deg[i]`` (roll, pitch, yaw) RMS
    deviations, ``rms_p_E_m[i]`` and ``status[i]`` of the noisy flight; ``settle_m``: the noise-free
    flight's largest steady |p_e| over its segments [m], ``clean_status`` its status."""

    seeds: tuple[int, ...]
    rate_dev_deg_s: tuple[tuple[float, float, float], ...]
    attitude_dev_deg: tuple[tuple[float, float, float], ...]
    rms_p_E_m: tuple[float, ...]
    status: tuple[str, ...]
    settle_m: float
    clean_status: str

    def worst(self) -> dict:
        """The largest value of each figure over the seeds and axes."""
        return {"rate_dev_deg_s": float(np.max(self.rate_dev_deg_s)),
                "attitude_dev_deg": float(np.max(self.attitude_dev_deg)),
                "rms_p_E_m": float(np.max(self.rms_p_E_m)),
                "settle_m": self.settle_m,
                "ok": self.clean_status == "ok" and all(s == "ok" for s in self.status)}


def _rms(a: np.ndarray) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in np.degrees(np.sqrt(np.mean(a**2, axis=0))))
    return x, y, z


def noise_rejection(design, mission, seeds: Sequence[int] = (0, 1, 2)) -> NoiseRejection:
    """Fly ``design`` (a core.multirate.gain_scheduling DesignFamily) on ``mission`` without noise and with the
    paper's noise for each seed (core.flight.simulate.simulate_many, one compiled batch); see the module
    docstring for the figures. A noisy flight that stopped early is compared over the ticks it flew."""
    from core.flight.simulate import SimSettings, simulate_many
    from core.studies.calibration import steady_errors

    seeds = tuple(int(s) for s in seeds)
    runs = simulate_many(design, mission, [SimSettings()] + [SimSettings(noise=True, seed=s) for s in seeds])
    clean, noisy = runs[0], runs[1:]
    rate, att, rms = [], [], []
    for run in noisy:
        n = min(len(run.t), len(clean.t))
        rate.append(_rms(run.x[:n, P:R + 1] - clean.x[:n, P:R + 1]))
        att.append(_rms(run.lambda_E[:n] - clean.lambda_E[:n]))
        rms.append(float(np.sqrt(np.mean(np.sum(run.p_E**2, axis=1)))))
    return NoiseRejection(seeds=seeds, rate_dev_deg_s=tuple(rate), attitude_dev_deg=tuple(att),
                          rms_p_E_m=tuple(rms), status=tuple(r.status for r in noisy),
                          settle_m=max(steady_errors(clean)), clean_status=clean.status)
