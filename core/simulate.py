"""Closed-loop nonlinear simulation with multi-rate sensors (paper Sec. V.E).

The truth model (core.rotorcraft.model.truth_rhs: flapping, rotor speed and
governor, optionally servos) flies a mission under the gain-scheduled Eq. 23
controller (core.scheduling.GainScheduledController) built from a design family.

Timing: the controller runs at the base tick t_s. Between ticks the inputs
are held (ZOH, Eq. 5) and the truth model is integrated by the classical
fixed-step Runge-Kutta method (RK4) with ``substeps`` steps per tick
(default 1, i.e. 50 Hz at t_s = 0.02 s: the fastest truth-model mode, the
flapping with tau_e ~ 0.1 s, is well resolved); halving the step changes the
flown path by about 5e-6 m on paper-helix (tests require < 1e-4 m).

Sensors: at tick k the controller receives y_m = x_e (Eq. 29, error
coordinates of the active segment) plus measurement noise, sampled per the
schedule's Gamma_mk (the controller applies Gamma itself), and the regulated
error e = C_er y_m. Noise is white Gaussian with the paper's levels
(0.02 m/s, 0.3 deg/s, 0.1 m, 0.5 deg), drawn from ``seed``. The position
fixes the controller actually used are recorded (``gps_t``, ``gps_p``).

Outputs are named arrays (:class:`SimResult`); the status is "ok",
"diverged" (non-finite state, or position error beyond ``diverge_m``), or
"saturated-too-long" (actuators at their limits for ``saturation_s`` net of
the unsaturated ticks in between: a leaky count, so a limit cycle that keeps
hitting the stops is caught too) — never a silent NaN.
"""

from __future__ import annotations

import json
import math
import numbers
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from core.errors import Cancelled, InputError
from core.mission import Mission, check_ticks
from core.rotorcraft import model as mdl
from core.rotorcraft.design import NOISE_STD, DesignFamily
from core.rotorcraft.kinematics import rot_zyx
from core.rotorcraft.error_space import error_coordinates, regulated_output_matrix, scheduling_gamma_from_error
from core.rotorcraft.trajectory import TrimmingTrajectory
from core.rotorcraft.trim import trim
from core.scheduling import GainScheduledController

__all__ = ["SimSettings", "SimResult", "MissionReference", "simulate"]


@dataclass(frozen=True)
class SimSettings:
    """noise: add measurement noise (seed: its generator seed); noise_std: its standard
    deviations (v [m/s], omega [rad/s], p [m], lambda [rad]; default the paper's); substeps: RK4 steps per
    tick; servos: include the servo dynamics; wind: constant body-frame wind [m/s];
    start_offset: initial position off the reference, inertial [m];
    integrator: "rk4" (fixed step, the default) or "solve_ivp" (scipy's adaptive RK45
    per tick, rtol 1e-9: the straightforward reference, for accuracy checks and benchmarks);
    diverge_m: position error that counts as divergence [m]; saturation_s: longest
    allowed saturation of any actuator, net of the unsaturated ticks in between [s]."""

    noise: bool = False
    seed: int = 0
    noise_std: tuple[float, float, float, float] = NOISE_STD
    substeps: int = 1
    servos: bool = False
    wind: tuple[float, float, float] | None = None
    diverge_m: float = 50.0
    saturation_s: float = 3.0
    start_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    integrator: str = "rk4"

    def __post_init__(self) -> None:
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise InputError(f"SimSettings: substeps = {self.substeps} must be an integer >= 1")
        if len(self.noise_std) != 4 or not all(isinstance(v, numbers.Real) and math.isfinite(v) and v >= 0
                                                  for v in self.noise_std):
            raise InputError(f"SimSettings: noise_std = {self.noise_std} must be 4 finite non-negative numbers "
                             "(v m/s, omega rad/s, p m, lambda rad)")
        if int(self.seed) != self.seed or self.seed < 0:
            raise InputError(f"SimSettings: seed = {self.seed} must be a non-negative integer")
        for name in ("diverge_m", "saturation_s"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not math.isfinite(v) or v <= 0:
                raise InputError(f"SimSettings: {name} = {v!r} must be a positive finite number")
        if self.integrator not in ("rk4", "solve_ivp"):
            raise InputError(f"SimSettings: integrator = {self.integrator!r} must be 'rk4' or 'solve_ivp'")
        if len(self.start_offset) != 3 or not all(math.isfinite(v) for v in self.start_offset):
            raise InputError(f"SimSettings: start_offset = {self.start_offset} must be 3 finite numbers (m)")
        if self.wind is not None and (len(self.wind) != 3 or not all(math.isfinite(w) for w in self.wind)):
            raise InputError(f"SimSettings: wind = {self.wind} must be 3 finite numbers (body frame, m/s)")


class MissionReference:
    """The mission's segments as trimming trajectories joined with continuous position and heading."""

    def __init__(self, mission: Mission):
        self.mission = mission
        self.starts = mission.start_times
        self.trajectories: list[TrimmingTrajectory] = []
        p, heading = np.asarray(mission.start_position, dtype=float), 0.0
        for seg in mission.segments:
            tr = trim(seg.speed, seg.gamma, seg.yaw_rate, seg.psi_ct, model="truth")
            traj = TrimmingTrajectory.through(tr, p, psi0=heading)
            self.trajectories.append(traj)
            p, heading = traj.p_C(seg.duration), traj.heading(seg.duration)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """At the times t (N,): the active segment's index (N,), the time within it (N,), and the
        reference p_C (N, 3) [m] and lambda_C (N, 3) [rad]; times past the end stay on the last segment."""
        t = np.asarray(t, dtype=float)
        seg = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.trajectories) - 1)
        tau = t - self.starts[seg]
        p_C, lambda_C = np.empty(t.shape + (3,)), np.empty(t.shape + (3,))
        for i, traj in enumerate(self.trajectories):
            sel = seg == i
            p_C[sel], lambda_C[sel] = traj.p_C(tau[sel]), traj.lambda_C(tau[sel])
        return seg, tau, p_C, lambda_C


@dataclass
class SimResult:
    """A simulated run. N = number of ticks + 1, M = number of position fixes.

    t (N,) s; x (N, 16 or 27) truth state (core.rotorcraft.model layout);
    u (N, 4) rad, the command held from t[i] to t[i+1] (the last row is computed, never applied);
    p_ref (N, 3) m, reference position; x_e (N, 12) error state (Eq. 29);
    p_E (N, 3) m, p - p_ref (inertial); lambda_E (N, 3) rad, lambda - lambda_C
    (yaw wrapped); alpha (N,) rad, the scheduling variable the controller used;
    segment (N,) int; gps_t (M,) s and gps_p (M, 3) m, the position fixes the
    controller received; status; design_s, simulate_s wall times [s];
    meta: settings and names.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    p_ref: np.ndarray
    x_e: np.ndarray
    p_E: np.ndarray
    lambda_E: np.ndarray
    alpha: np.ndarray
    segment: np.ndarray
    gps_t: np.ndarray
    gps_p: np.ndarray
    status: str
    design_s: float = 0.0
    simulate_s: float = 0.0
    meta: dict = field(default_factory=dict)

    ARRAYS = ("t", "x", "u", "p_ref", "x_e", "p_E", "lambda_E", "alpha", "segment", "gps_t", "gps_p")

    def save(self, path: str | Path) -> tuple[Path, Path]:
        """Write ``path``.npz (the arrays) and ``path``.json (status, times, meta); a trailing .npz or
        .json of ``path`` is dropped, every other dot kept (``run-t0.4s`` -> ``run-t0.4s.npz``)."""
        npz, js = _run_paths(path)
        np.savez_compressed(npz, **{k: getattr(self, k) for k in self.ARRAYS})
        js.write_text(json.dumps({"status": self.status, "design_s": self.design_s, "simulate_s": self.simulate_s,
                                  "meta": self.meta}, indent=2, default=str))
        return npz, js

    @classmethod
    def load(cls, path: str | Path) -> "SimResult":
        npz, js = _run_paths(path)
        with np.load(npz, allow_pickle=False) as data:
            arrays = {k: data[k] for k in cls.ARRAYS}
        info = json.loads(js.read_text())
        return cls(**arrays, status=info["status"], design_s=info["design_s"], simulate_s=info["simulate_s"],
                   meta=info["meta"])


def _run_paths(path: str | Path) -> tuple[Path, Path]:
    p = Path(path)
    if p.suffix in (".npz", ".json"):
        p = p.with_name(p.name[: -len(p.suffix)])
    return p.with_name(p.name + ".npz"), p.with_name(p.name + ".json")


def _rk4(f, xs: list, dt: float, n: int) -> list:
    """``n`` classical Runge-Kutta steps of ``dt`` for the list field ``f`` (model.truth_field).
    The stages are combined on Python floats: the same IEEE operations, in the same order, as
    numpy's element-wise arithmetic, without its per-call cost on 16-vectors."""
    half, sixth = 0.5 * dt, dt / 6.0
    for _ in range(n):
        k1 = f(xs)
        k2 = f([a + half * b for a, b in zip(xs, k1)])
        k3 = f([a + half * b for a, b in zip(xs, k2)])
        k4 = f([a + dt * b for a, b in zip(xs, k3)])
        xs = [a + sixth * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(xs, k1, k2, k3, k4)]
    return xs


def _noise_std(levels) -> np.ndarray:
    v, w, p, lam = levels
    return np.array([v] * 3 + [w] * 3 + [p] * 3 + [lam] * 3, dtype=float)


#: ticks between two calls of simulate's ``cancel``
CANCEL_EVERY = 50


def simulate(design: DesignFamily, mission: Mission, settings: SimSettings = SimSettings(),
             cancel: Callable[[], bool] | None = None) -> SimResult:
    """Fly ``mission`` on the truth model under the Eq. 23 controller of ``design``.

    The run starts on the first segment's trim (truth-model equilibrium:
    flapping, rotor speed and governor included), with the controller's
    integrators at the trim input (bumpless start). Raises InputError when a
    segment's flight-path angle lies outside the designed alpha range, and when the
    mission has more ticks than core.mission.MAX_TICKS. ``cancel`` (optional) is called
    every CANCEL_EVERY ticks; when it returns True the flight stops with core.errors.Cancelled.
    """
    t_wall = time.perf_counter()
    mission.check_alpha_range(*design.alpha_range)
    sch = design.schedule
    ts = sch.base_period
    params = design.trims[0].params
    ref = MissionReference(mission)
    C_er = regulated_output_matrix()
    n_ticks = check_ticks(mission, ts)
    gm, gr, om = sch.gamma_pattern[:, : sch.n_measured], sch.gamma_pattern[:, sch.n_measured :], sch.omega_pattern
    u_max = np.asarray(params.u_max)

    cur: list = [None, 0.0]  # the active trajectory and segment time, shared with alpha_of

    def alpha_of(held: np.ndarray, k: int) -> float:
        # Eq. 23.4 with Eq. 28: gamma of the state rebuilt from the held error outputs
        return scheduling_gamma_from_error(held, cur[1], cur[0])

    ctrl = GainScheduledController(design.fit, gm, gr, om, alpha_of, u_min=-u_max, u_max=u_max)
    traj0 = ref.trajectories[0]
    x = traj0.state(0.0, model="truth", servos=settings.servos)
    x[6:9] += np.asarray(settings.start_offset, dtype=float)
    wind = None if settings.wind is None else np.asarray(settings.wind, dtype=float)
    N = n_ticks + 1
    # one draw for the whole run: the same stream as drawing 12 values per tick
    noise = _noise_std(settings.noise_std) * np.random.default_rng(settings.seed).standard_normal((N, 12)) if settings.noise else None

    t_all = np.arange(N) * ts
    SEG, TAU, PREF, LAMC = ref.at(t_all)  # the reference for the whole run at once
    seg_l, tau_l, pref_l, lamc_l = SEG.tolist(), TAU.tolist(), PREF.tolist(), LAMC.tolist()

    X = np.empty((N, x.size))
    x = x.tolist()  # the state between ticks: a list of floats (what the scalar model code takes)
    U = np.empty((N, 4))
    XE = np.empty((N, 12))
    ALPHA = np.empty(N)
    gps_t, gps_p = [], []
    status = "ok"
    sat_ticks, sat_max = 0, int(round(settings.saturation_s / ts))
    u_sat = (u_max * (1 - 1e-9)).tolist()
    pos_fix = gm[:, 6].astype(bool).tolist()  # the ticks at which the position is sampled
    held_field = mdl.truth_field
    dt, nsub = ts / settings.substeps, settings.substeps

    n_rec = N
    for k in range(N):
        if cancel is not None and k % CANCEL_EVERY == 0 and cancel():
            raise Cancelled(f"simulation of {mission.name!r} cancelled at t = {k * ts:g} s")
        traj = ref.trajectories[seg_l[k]]
        cur[0], cur[1] = traj, tau_l[k]
        if not math.isfinite(sum(x)):  # any NaN or inf makes the sum non-finite
            status, n_rec = "diverged", k  # the non-finite state is not recorded
            break
        xe = error_coordinates(x, pref_l[k], lamc_l[k], traj.trim)[:12]
        X[k], XE[k] = x, xe
        y_m = xe if noise is None else xe + noise[k]
        if k == 0:
            ctrl.reset(traj0.trim.u_C, y_m)
        if pos_fix[k % sch.h]:
            gps_t.append(t_all[k])
            gps_p.append(PREF[k] + rot_zyx(x[9], x[10], x[11]) @ y_m[6:9])
        try:
            u = ctrl.step(y_m, C_er @ y_m)
        except InputError:  # attitude error beyond Eq. 29's inverse (about 1 rad): the vehicle departed
            status, n_rec = "diverged", k
            break
        U[k], ALPHA[k] = u, ctrl.alpha
        if math.hypot(xe[6], xe[7], xe[8]) > settings.diverge_m:  # |p - p_C| (R^T keeps the length)
            status, n_rec = "diverged", k + 1
            break
        # leaky count: bursts of saturation that outweigh the unsaturated ticks between them add up
        uu = u.tolist()
        saturated = any(abs(a) >= b for a, b in zip(uu, u_sat))
        sat_ticks = sat_ticks + 1 if saturated else max(sat_ticks - 1, 0)
        if sat_ticks > sat_max:
            status, n_rec = "saturated-too-long", k + 1
            break
        if k < n_ticks:
            f = held_field(uu, params, wind)  # the input is held over the tick (ZOH)
            if settings.integrator == "rk4":
                x = _rk4(f, x, dt, nsub)
            else:
                x = solve_ivp(lambda _t, z: f(z.tolist()), (0.0, ts), x, rtol=1e-9, atol=1e-11).y[:, -1].tolist()
    N = n_rec
    LAME = X[:N, 9:12] - LAMC[:N]
    LAME[:, 2] = np.remainder(LAME[:, 2] + np.pi, 2 * np.pi) - np.pi  # yaw error wrapped
    Xo = X[:N]
    return SimResult(
        t=np.arange(N) * ts,
        x=Xo,
        u=U[:N],
        p_ref=PREF[:N],
        x_e=XE[:N],
        p_E=Xo[:, 6:9] - PREF[:N],
        lambda_E=LAME[:N],
        alpha=ALPHA[:N],
        segment=SEG[:N],
        gps_t=np.asarray(gps_t),
        gps_p=np.asarray(gps_p).reshape(-1, 3),
        status=status,
        design_s=design.design_s,
        simulate_s=time.perf_counter() - t_wall,
        meta={"mission": mission.name, "position_period": design.config.position_period,
              "noise": settings.noise, "noise_std": list(settings.noise_std), "seed": settings.seed, "substeps": settings.substeps,
              "units": {"t": "s", "x": "SI (m/s, rad/s, m, rad)", "u": "rad", "p_ref": "m", "p_E": "m",
                        "lambda_E": "rad", "alpha": "rad", "gps_p": "m"}},
    )

