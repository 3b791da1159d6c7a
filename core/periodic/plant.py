"""The H2 plant partition, shared by core.periodic.h2 (Riccati route) and core.periodic.lmi (LMI route).

Plant P, h-periodic, in python-control's partition: the last ``nmeas``
outputs are the measurements y, the last ``ncon`` inputs the controls u,

    x_{k+1} = A_k x_k + B1_k w_k + B2_k u_k
    z_k     = C1_k x_k + D11_k w_k + D12_k u_k
    y_k     = C2_k x_k + D21_k w_k + D22_k u_k.

A measurement channel whose row of [C2_k D21_k] is all zero at tick k is not
sampled then (the paper's Gamma_k, Eq. 5). Both synthesis routes import this
module, and neither imports the other for it.
"""

from __future__ import annotations

import operator

import numpy as np

from core.errors import InputError
from core.periodic.systems import PeriodicSS

__all__ = ["partition", "sampled_channels", "check_sizes"]


def check_sizes(P: PeriodicSS, nmeas, ncon, who: str = "h2syn") -> tuple[int, int]:
    """(nmeas, ncon) as ints, or InputError naming the value and its range.

    Integers only: a bool (``nmeas=True``), a float (``2.0``) or a string is
    refused, since python-control users pass counts, not flags. Each must be
    at least 1 and leave at least one performance output / disturbance input.
    """
    out = []
    for name, val, top in (("nmeas", nmeas, P.noutputs), ("ncon", ncon, P.ninputs)):
        if isinstance(val, (bool, np.bool_)):
            raise InputError(f"{who}: {name} = {val!r} must be an integer count, not a bool")
        try:
            val = operator.index(val)
        except TypeError:
            raise InputError(f"{who}: {name} = {val!r} must be an integer") from None
        if not 1 <= val < top:
            raise InputError(
                f"{who}: {name} = {val} is out of range: it must be an integer from 1 to {top - 1} "
                f"(P has {top} {'outputs' if name == 'nmeas' else 'inputs'}, and at least one must remain "
                f"for the {'performance output z' if name == 'nmeas' else 'disturbance w'})"
            )
        out.append(int(val))
    return out[0], out[1]


def partition(P: PeriodicSS, nmeas: int, ncon: int, who: str = "h2syn"):
    """Split P into (A, B1, B2, C1, C2, D11, D12, D21, D22), each (h, ., .); sizes checked by :func:`check_sizes`."""
    nmeas, ncon = check_sizes(P, nmeas, ncon, who)
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    return (
        P.A,
        P.B[:, :, :nw],
        P.B[:, :, nw:],
        P.C[:, :nz, :],
        P.C[:, nz:, :],
        P.D[:, :nz, :nw],
        P.D[:, :nz, nw:],
        P.D[:, nz:, :nw],
        P.D[:, nz:, nw:],
    )


def sampled_channels(C2: np.ndarray, D21: np.ndarray) -> np.ndarray:
    """(h, nmeas) bool: channel i is sampled at tick k unless its row of [C2_k D21_k] is all zero."""
    return np.any(C2 != 0, axis=2) | np.any(D21 != 0, axis=2)
