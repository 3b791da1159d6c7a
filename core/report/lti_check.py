"""The LTI cross-check: the single-rate (t_sp = t_s) Table 1 point as a standard LTI H2 problem, solved and
measured without core.periodic.h2 (core.periodic.lti_h2 and python-control)."""

from __future__ import annotations

import numpy as np

from core.multirate.structure import h2_plant, zoh
from core.periodic.lti_h2 import lti_h2_controller
from core.periodic.plant import partition
from core.rotorcraft.design import DesignConfig
from core.rotorcraft.error_space import error_jacobians, regulated_output_matrix
from core.rotorcraft.paper import paper_schedule
from core.rotorcraft.trim import trim

__all__ = ["lti_h2_norm"]


def lti_h2_norm(config: DesignConfig, alpha: float = 0.0) -> float:
    """Closed-loop H2 norm of the single-rate (t_sp = t_s) design as a standard LTI problem.

    Independent of core.periodic.h2: the textbook discrete-time H2 controller
    (core.periodic.lti_h2, scipy.linalg.solve_discrete_are on the unlifted plant),
    the closed loop assembled by python-control (``control.lft``) and its
    norm from python-control's ``control.norm(sys, 2)``.
    """
    import control

    tr = trim(config.speed, alpha, config.yaw_rate, config.psi_ct)
    A_e, B_e = error_jacobians(tr)
    Ad, Bd = zoh(A_e, B_e, config.base_period)
    sch = paper_schedule(position_period=config.base_period, base_period=config.base_period)
    P = h2_plant(Ad, Bd, np.eye(12), regulated_output_matrix(), sch, config.weights)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (M[0] for M in partition(P, sch.n_outputs, sch.n_inputs))
    AK, BK, CK, DK = lti_h2_controller(A, B1, B2, C1, C2, D12, D21)
    K = control.ss(AK, BK, CK, DK, config.base_period)
    Pss = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), P.D[0], config.base_period)
    # python-control's lft is the lower LFT with positive feedback u = K y, as ours
    cl = Pss.lft(K, ny=sch.n_outputs, nu=sch.n_inputs)
    return float(control.norm(cl, 2))
