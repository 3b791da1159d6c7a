"""Tracking metrics of a flown run (a :class:`core.flight.simulate.SimResult`): whole run and per segment.

All from the recorded arrays, nothing re-simulated:

- |p_E| = |p - p_C| [m], the inertial position error; peak and RMS over the ticks;
- |psi_E| [deg], the wrapped heading error; RMS;
- steady |p_e| and |psi_e|: means over the last 2 s of a segment (what ``mrtrack
  simulate`` has always printed);
- settle time [s] after a segment starts: the time until |p_E| enters, and then
  stays within, :data:`SETTLE_BAND_M` for the rest of the segment (None when it
  never does, or the run ended before the segment did);
- peak actuator use [% of each actuator's range, +-u_max];
- the status and, for a run that stopped early, the time of failure [s].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["SETTLE_BAND_M", "ROUND_OFF", "SegmentMetrics", "FlightMetrics", "flight_metrics", "above_round_off"]

#: the band |p_E| must stay in for a segment to count as settled [m]
SETTLE_BAND_M = 0.05
#: a metric (or a difference of two) at most this, in its unit (m, deg, s, % of an actuator's range), is the
#: computation's round-off, not an error: a noise-free flight starts on its reference, and its first segment's
#: |p_E| is some 1e-14 m, the last bits of positions of tens of metres; the dashboard and the command line show
#: such a value as 0 (:func:`above_round_off`). Far below any error a flight can show (the settle band, a
#: noisy flight's centimetres) and far above the round-off of a mission's positions (km at 1e-16 relative).
ROUND_OFF = 1e-9
#: the window of the steady-state means at the end of a segment [s]
STEADY_WINDOW_S = 2.0


@dataclass(frozen=True)
class SegmentMetrics:
    index: int  #: segment number as the user reads it (from 1)
    peak_p_E_m: float
    rms_p_E_m: float
    rms_psi_E_deg: float
    steady_p_e_m: float
    steady_psi_e_deg: float
    settle_s: float | None
    peak_actuator_pct: tuple[float, float, float, float]


@dataclass(frozen=True)
class FlightMetrics:
    status: str
    failure_t_s: float | None  #: time the run stopped early [s]; None when it flew the whole mission
    peak_p_E_m: float
    rms_p_E_m: float
    rms_psi_E_deg: float
    peak_actuator_pct: tuple[float, float, float, float]
    segments: tuple[SegmentMetrics, ...]

    def to_dict(self) -> dict:
        return asdict(self)


def _stats(pe: np.ndarray, psi: np.ndarray, u: np.ndarray, u_max: np.ndarray) -> tuple[float, float, float, tuple]:
    return (float(pe.max()), float(np.sqrt(np.mean(pe**2))), float(np.degrees(np.sqrt(np.mean(psi**2)))),
            tuple(float(v) for v in 100.0 * np.abs(u).max(axis=0) / u_max))


def flight_metrics(run, u_max, mission_duration: float | None = None) -> FlightMetrics:
    """The metrics of ``run`` (module docstring); ``u_max`` [rad], the actuator limits
    (:attr:`core.rotorcraft.params.XCellParams.u_max`); ``mission_duration`` [s] tells a
    run that stopped early (default: the run's status does)."""
    u_max = np.asarray(u_max, dtype=float)
    t, seg = np.asarray(run.t), np.asarray(run.segment)
    pe = np.linalg.norm(run.p_E, axis=1)
    psi = np.asarray(run.lambda_E)[:, 2]
    # the last row of u is computed but never applied
    u = np.asarray(run.u)[: max(len(t) - 1, 1)] if run.status == "ok" else np.asarray(run.u)
    segments = []
    ended_early = run.status != "ok" or (mission_duration is not None and t[-1] < mission_duration - 1e-9)
    last_seg = int(seg.max()) if seg.size else -1
    for i in range(last_seg + 1):
        sel = seg == i
        if not sel.any():
            continue
        ts = t[sel]
        last = sel & (t >= ts.max() - STEADY_WINDOW_S)
        outside = np.nonzero(pe[sel] > SETTLE_BAND_M)[0]
        complete = i < last_seg or not ended_early
        if not complete:
            settle = None
        elif outside.size == 0:
            settle = 0.0
        elif outside[-1] + 1 < ts.size:
            settle = float(ts[outside[-1] + 1] - ts[0])
        else:
            settle = None
        peak, rms, rms_psi, act = _stats(pe[sel], psi[sel], np.asarray(run.u)[sel], u_max)
        segments.append(SegmentMetrics(i + 1, peak, rms, rms_psi, float(pe[last].mean()),
                                       float(np.degrees(np.abs(psi[last]).mean())), settle, act))
    peak, rms, rms_psi, act = _stats(pe, psi, u, u_max)
    return FlightMetrics(run.status, float(t[-1]) if ended_early else None, peak, rms, rms_psi, act, tuple(segments))


def above_round_off(v: float) -> float:
    """``v``, or 0.0 when it is the computation's round-off (``abs(v)`` at most :data:`ROUND_OFF`): what the
    dashboard and the command line show of a metric. NaN and infinities pass as they are."""
    return 0.0 if abs(v) <= ROUND_OFF else v
