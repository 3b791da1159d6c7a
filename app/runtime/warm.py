"""Warming a process up: every numba kernel of the hot path compiled, or loaded from the cache folder.

The dashboard's design workers run :func:`warm_up` before their first job (app.runtime.jobs), and the
Docker image runs it at build time, as its user, so that the container starts compiled. It lives in
the runtime, not in core: it is a choice of the applications (which kernels to have ready, and when),
and it flies a built-in mission with a designed family, which core's flight layer does not depend on.
"""

from __future__ import annotations

import time

import numpy as np

from core.flight.mission import Mission, load_mission
from core.flight.simulate import SimSettings, simulate
from core.multirate.gain_scheduling import GainScheduledController
from core.rotorcraft import error_space as es
from core.rotorcraft import model as mdl
from core.rotorcraft.design import DesignConfig, design_family, design_for
from core.rotorcraft.trajectory import TrimmingTrajectory

__all__ = ["warm_up"]


def warm_up() -> float:
    """Compile every kernel of the hot path once (or load it from the cache folder, core.jit) and return
    the seconds it took: the paper-ramp family (designed or from the design cache; trim and
    linearization kernels), a 1 s flight with servos and with the solve_ivp reference (the loop and the
    right-hand side), the Eq. 23 step as the linearization check calls it, and the model's numpy
    entry points."""
    t0 = time.perf_counter()
    ramp = load_mission("paper-ramp")
    fam = design_for(ramp, "multi")
    design_family(DesignConfig(alpha_grid_deg=(-10.0, 0.0, 10.0)), cache=False)  # the linearization kernels
    short = Mission("warm-up", (ramp.segments[0],), 1.0)
    for s in (SimSettings(), SimSettings(servos=True, noise=True), SimSettings(integrator="solve_ivp")):
        simulate(fam, short, s)
    tr = fam.trims[0]
    traj = TrimmingTrajectory(tr)
    x = traj.state(0.0, model="truth")
    mdl.truth_rhs(x, tr.u_C, tr.params)
    mdl.design_rhs(x[:12], tr.u_C, tr.params)
    xe = es.error_state(x, 0.0, traj)
    es.state_from_error(xe, 0.0, traj)
    es.error_rhs(xe, tr.u_C, 0.0, traj)
    es.error_rhs(xe[:12], tr.u_C, 0.0, traj)
    es.scheduling_gamma_from_error(xe, 0.0, traj)
    sch = fam.schedule
    ctrl = GainScheduledController(fam.fit, sch.gamma_pattern[:, : sch.n_measured], sch.gamma_pattern[:, sch.n_measured :],
                                   sch.omega_pattern, alpha_of=lambda y, k: 0.0)
    ctrl.step(np.zeros(sch.n_measured), np.zeros(sch.n_regulated))
    return time.perf_counter() - t0
