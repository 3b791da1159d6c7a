"""Independent reference computations shared by the tests (no code under test inside)."""

import numpy as np
import scipy.linalg as sla


def lifted_h2(sys) -> float:
    """||G_bar||_2 / sqrt(h) (Eq. 33) with scipy's Stein solver on the lift."""
    Abar, Bbar, Cbar, Dbar = sys.lift(0)
    P = sla.solve_discrete_lyapunov(Abar, Bbar @ Bbar.T)
    return float(np.sqrt(np.trace(Cbar @ P @ Cbar.T + Dbar @ Dbar.T) / sys.h))
