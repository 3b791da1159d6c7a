"""The linearization property (Theorem IV.1) checked numerically on the helicopter family.

At an equilibrium alpha_0 (Eq. 26: x^K = 0, x^D = y_m0 = 0 in error
coordinates, x^I = u_C(alpha_0), e = 0), the implemented Eq. 23 controller's
one-step map is finite-differenced at every tick of the period, with the
scheduling variable computed from the held outputs as in flight (Eq. 23.4,
Eq. 28), and compared with the designed C(alpha_0) of Eq. 22. The same is
done for the naive trim-feedforward implementation
(core.scheduling.TrimFeedforwardController), whose linearization carries the
hidden coupling terms.
"""

from __future__ import annotations

import numpy as np

from core.rotorcraft.design import DesignFamily
from core.rotorcraft.error_space import scheduling_gamma_from_error
from core.rotorcraft.trajectory import TrimmingTrajectory
from core.scheduling import ControllerState, GainScheduledController, TrimFeedforwardController, linearization_jacobian

__all__ = ["linearization_mismatch"]


def _blockwise(got: tuple, ref: tuple) -> float:
    """Largest of the four blocks' max |difference| / max |designed entry| (A^c, B^c, C^c, D^c)."""
    return max(np.abs(g - r).max() / max(np.abs(r).max(), 1e-300) for g, r in zip(got, ref))


def _relative_mismatch(ctrl: GainScheduledController, design: DesignFamily, alpha0: float, xI0: np.ndarray) -> float:
    sch = design.schedule
    traj = TrimmingTrajectory(design.trim_at(alpha0))
    ctrl.alpha_of = lambda held, k: scheduling_gamma_from_error(held, 0.0, traj)  # as in flight
    Cloc = design.local_controller(alpha0)
    nc = Cloc.n
    worst = 0.0
    for k in range(sch.h):
        s0 = ControllerState(np.zeros(design.fit.nK), np.zeros(sch.n_measured), xI0.copy(),
                             np.zeros(sch.n_measured + sch.n_regulated), k)
        Ac, Bc, Cc, Dc = linearization_jacobian(ctrl, s0, np.zeros(sch.n_measured))
        got = (Ac[:, :nc], Bc, Cc[:, :nc], Dc)
        worst = max(worst, _blockwise(got, (Cloc.A[k], Cloc.B[k], Cloc.C[k], Cloc.D[k])))
        # d/d x^Y (the output hold) must vanish too: compare with the size of A^c, C^c
        hidden = max(np.abs(Ac[:, nc:]).max() / np.abs(Cloc.A[k]).max(), np.abs(Cc[:, nc:]).max() / np.abs(Cloc.C[k]).max())
        worst = max(worst, hidden)
    return worst


def linearization_mismatch(design: DesignFamily, alphas: np.ndarray | None = None) -> tuple[float, float]:
    """(Eq. 23 controller, naive controller): the largest relative mismatch between the
    finite-differenced implementation and C(alpha_0), over ``alphas`` (default: two grid
    points and two midpoints) and every tick of the period.

    Relative per block: max |J - C| over a block of [[A^c, B^c], [C^c, D^c]] divided by
    the largest designed entry of that block, the worst block counting.
    """
    if alphas is None:
        g = design.alphas
        mid = len(g) // 2
        alphas = np.array([g[mid], g[-1], 0.5 * (g[mid] + g[mid + 1]), 0.5 * (g[0] + g[1])])
    sch = design.schedule
    gm, gr, om = sch.gamma_pattern[:, : sch.n_measured], sch.gamma_pattern[:, sch.n_measured :], sch.omega_pattern
    good = GainScheduledController(design.fit, gm, gr, om, alpha_of=lambda y, k: 0.0)
    # the naive one schedules trim tables: a quadratic fit of u_C over the grid
    coef = np.polyfit(design.alphas, np.array([t.u_C for t in design.trims]), 2)
    naive = TrimFeedforwardController(
        design.fit, gm, gr, om, alpha_of=lambda y, k: 0.0,
        u0_of=lambda a: np.array([np.polyval(coef[:, j], a) for j in range(4)]),
        ym0_of=lambda a: np.zeros(sch.n_measured),
    )
    # equilibria (Eq. 26): Eq. 23 holds the trim in its integrator; the naive one in its feedforward
    m_good = max(_relative_mismatch(good, design, float(a), np.asarray(design.trim_at(float(a)).u_C)) for a in alphas)
    m_naive = max(_relative_mismatch(naive, design, float(a), np.zeros(4)) for a in alphas)
    return m_good, m_naive


