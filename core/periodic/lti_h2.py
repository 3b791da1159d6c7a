"""The textbook discrete-time LTI H2 controller: the h = 1 reference for core.periodic.h2.

Built directly from scipy.linalg.solve_discrete_are on the unlifted LTI data,
with no periodic machinery, so that it is an independent check of h2syn
(tests) and of the single-rate Table 1 point (core.report). Current-estimator
form, as in core.periodic.h2 (Chen & Francis 1995, ch. 6; SLICOT SB10SD):

    X = DARE(A, B2, C1'C1, D12'D12, S = C1'D12),  Y = DARE(A', C2', B1 B1', D21 D21', S = B1 D21')
    F = -(R + B2'XB2)^{-1}(B2'XA + D12'C1),       L = (A Y C2' + B1 D21') W^{-1}, W = D21 D21' + C2 Y C2'
    F0 = (F Y C2' - (R + B2'XB2)^{-1} B2'X B1 D21') W^{-1}
    A_K = A + B2 F - (B2 F0 + L) C2,  B_K = B2 F0 + L,  C_K = F - F0 C2,  D_K = F0
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["lti_h2_controller"]


def lti_h2_controller(A, B1, B2, C1, C2, D12, D21) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A_K, B_K, C_K, D_K) of the optimal LTI H2 controller u = K y (D11 = D22 = 0)."""
    R = D12.T @ D12
    X = sla.solve_discrete_are(A, B2, C1.T @ C1, R, s=C1.T @ D12)
    Y = sla.solve_discrete_are(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, s=B1 @ D21.T)
    Hc = R + B2.T @ X @ B2
    F = -np.linalg.solve(Hc, B2.T @ X @ A + D12.T @ C1)
    Winv = np.linalg.inv(D21 @ D21.T + C2 @ Y @ C2.T)
    L = (A @ Y @ C2.T + B1 @ D21.T) @ Winv
    F0 = (F @ Y @ C2.T - np.linalg.solve(Hc, B2.T @ X @ B1 @ D21.T)) @ Winv
    return A + B2 @ F - (B2 @ F0 + L) @ C2, B2 @ F0 + L, F - F0 @ C2, F0
