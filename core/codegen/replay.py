"""A flight's per-tick controller inputs as the exported C controller takes them, for replaying it.

:func:`recorded_inputs` flies ``mission`` with the Python (numba) controller and returns, per tick,
what core.flight.loop.fly handed its Eq. 23 step, in the C step's terms: the measurement (the measured
truth state for a noise-free flight, the noisy error coordinates otherwise, as core.flight.simulate draws
them), the fresh flags (0 on the position channels during a GPS outage) and the reference
[p_C, lambda_C, v_C, omega_C]; and the flight, whose commands ``u`` are the Python step's. A harness
that steps the C controller through these records (tests/c_harness/mrtrack_harness.c) must return
the same commands; on a target board the same records check a port.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.flight.mission import Mission

__all__ = ["RECORD_WIDTH", "recorded_inputs", "write_step_input", "read_step_output"]

#: doubles per tick: y (12), fresh (12, 0.0 or 1.0), ref (12)
RECORD_WIDTH = 36


def recorded_inputs(design, mission: Mission, settings=None):
    """(records (N, 36), raw, u_trim, run): the flight's ticks as above; ``raw`` says whether y is the
    measured state (mrtrack_step) or error coordinates (mrtrack_step_error)."""
    from core.flight.simulate import SimSettings, _Loop, _noise_std, _outage_ticks, simulate

    settings = settings or SimSettings()
    loop = _Loop.build(design, mission)
    run = simulate(design, mission, settings)
    n = len(run.t)
    raw = not settings.noise
    if raw:
        y = run.x[:, :12]
    else:  # the same draw as core.flight.simulate._fly: one for the whole run
        noise = _noise_std(settings.noise_std) * np.random.default_rng(settings.seed).standard_normal((loop.n_ticks + 1, 12))
        y = run.x_e + noise[:n]
    fresh = np.ones((n, 12))
    k0, k1 = _outage_ticks(settings.gps_outage, loop.ts)
    fresh[max(k0, 0):max(min(k1, n), 0), 6:9] = 0.0
    trims = loop.trims[loop.seg[:n]]
    ref = np.concatenate([loop.p_ref[:n], loop.lambda_ref[:n], trims[:, 0:3], trims[:, 3:6]], axis=1)
    records = np.ascontiguousarray(np.concatenate([y, fresh, ref], axis=1), dtype=np.float64)
    return records, raw, np.asarray(loop.u_design, dtype=np.float64), run


def write_step_input(path: str | Path, records: np.ndarray, raw: bool, u_trim: np.ndarray) -> Path:
    """The harness's step input: float64 [n, raw, u_trim], then the records."""
    head = np.concatenate([[len(records), 1.0 if raw else 0.0], u_trim])
    p = Path(path)
    p.write_bytes(np.concatenate([head, records.ravel()]).astype("<f8").tobytes())
    return p


def read_step_output(path: str | Path, nu: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(status (n,), u (n, nu), alpha (n,)) from the harness's step output."""
    out = np.frombuffer(Path(path).read_bytes(), dtype="<f8").reshape(-1, nu + 2)
    return out[:, 0].astype(int), out[:, 1:1 + nu], out[:, 1 + nu]
