"""Random periodic plants for tests, benchmarks and users' own experiments.

The analogue of python-control's ``drss`` for periodic H2 problems: plants in
the partition of :func:`core.periodic.h2.h2syn` (D11 = 0, D22 = 0), with multi-rate
sampling expressed as all-zero rows of [C2_k D21_k] at the ticks where a
channel is not sampled (the paper's Gamma_k, Eq. 5).
"""

from __future__ import annotations

import numpy as np

from core.errors import InputError
from core.periodic.systems import PeriodicSS

__all__ = ["random_h2_plant", "paper_sized_plant", "square_d12_plant"]


def random_h2_plant(
    rng: np.random.Generator,
    h: int,
    n: int,
    nw: int,
    nu: int,
    nz: int,
    ny: int,
    sampled: np.ndarray | None = None,
    radius: float = 1.2,
) -> PeriodicSS:
    """A random h-periodic plant [w; u] -> [z; y] with D11 = D22 = 0.

    A_k is scaled so that the lifted A_bar has spectral radius ``radius``
    (default 1.2: open-loop unstable). ``sampled`` is an (h, ny) 0/1 array;
    an unsampled channel gets zero rows in C2_k and D21_k. D12_k has full
    column rank and D21_k full row rank on the sampled rows (almost surely).
    """
    if h < 1 or min(n, nw, nu, nz, ny) < 1:
        raise InputError(f"random_h2_plant: sizes must be >= 1, got h={h}, n={n}, nw={nw}, nu={nu}, nz={nz}, ny={ny}")
    A = rng.standard_normal((h, n, n)) / np.sqrt(n)
    Phi = np.eye(n)
    for k in range(h):
        Phi = A[k] @ Phi
    rho = np.max(np.abs(np.linalg.eigvals(Phi)))
    A *= (radius / rho) ** (1.0 / h)
    B1 = rng.standard_normal((h, n, nw))
    B2 = rng.standard_normal((h, n, nu))
    C1 = rng.standard_normal((h, nz, n))
    C2 = rng.standard_normal((h, ny, n))
    D12 = rng.standard_normal((h, nz, nu))
    D21 = rng.standard_normal((h, ny, nw))
    if sampled is not None:
        mask = np.asarray(sampled, dtype=float)
        if mask.shape != (h, ny):
            raise InputError(f"random_h2_plant: sampled must have shape ({h}, {ny}), got {mask.shape}")
        C2 *= mask[:, :, None]
        D21 *= mask[:, :, None]
    B = np.concatenate([B1, B2], axis=2)
    C = np.concatenate([C1, C2], axis=1)
    D = np.zeros((h, nz + ny, nw + nu))
    D[:, :nz, nw:] = D12
    D[:, nz:, :nw] = D21
    return PeriodicSS(A, B, C, D)


def _paper_sampling(h: int) -> np.ndarray:
    """The paper's Gamma_k for 16 measurements: rows 6..8 and 12..14 sampled only at k = 0."""
    sampled = np.ones((h, 16))
    sampled[1:, 6:9] = 0.0
    sampled[1:, 12:15] = 0.0
    return sampled


def paper_sized_plant(rng: np.random.Generator, h: int = 20) -> PeriodicSS:
    """A random plant with the sizes and sampling pattern of the paper's G_a (Eq. 17).

    28 states, 20 disturbances (4 process, 16 measurement noise), 4 controls,
    32 performance outputs, 16 measurements: 12 measured outputs whose 3
    position rows (6..8) are sampled only at k = 0, and 4 regulated errors
    whose 3 position rows are sampled only at k = 0 and the yaw row at every
    tick (the sampling patterns Gamma_mk and Gamma_rk of the paper's Sec. II.B). All matrices are random
    (:func:`random_h2_plant`), with the unsampled rows of C2 and D21 zeroed.
    """
    return random_h2_plant(rng, h, n=28, nw=20, nu=4, nz=32, ny=16, sampled=_paper_sampling(h), radius=1.05)


def square_d12_plant(rng: np.random.Generator, h: int = 20) -> PeriodicSS:
    """:func:`paper_sized_plant`'s sizes and sampling with 4 performance outputs for the 4 controls.

    D12 is square (and nonsingular), so the cost with the cross term removed
    is zero (C~ = 0): core.periodic.riccati's doubling cannot start on the control
    equation and its lifted-DARE fallback runs. Used by
    benchmarks/bench_h2syn.py (the fallback's timing) and the tests.
    """
    return random_h2_plant(rng, h, n=28, nw=20, nu=4, nz=4, ny=16, sampled=_paper_sampling(h), radius=1.05)
