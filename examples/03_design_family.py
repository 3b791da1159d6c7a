"""Gain-scheduled design family

Designs the multi-rate H2 controller C_K at every grid point of the flight-path
angle gamma (V = 1 m/s, GPS every 0.4 s) and fits each entry by a quadratic in
gamma (Sec. V.D). Prints each point's trim, H2 norm and the closed-loop spectral
radius with the scheduled (fitted) controller; the family is cached on disk.
"""

import time

import numpy as np

from core.rotorcraft.design import DesignConfig, dense_check, design_family, frozen_closed_loops

cfg = DesignConfig(speed=1.0, position_period=0.4, base_period=0.02)
t0 = time.perf_counter()
fam = design_family(cfg)  # loads from $MRTRACK_CACHE when designed before
print(f"design family: {len(fam.alphas)} grid points, h = {fam.schedule.h} ticks, "
      f"ready in {time.perf_counter() - t0:.2f} s (designing took {fam.design_s:.2f} s)")

# Frozen-gamma loops: G_a at each grid point closed with the interpolated C_K(gamma).
radii = [cl.spectral_radius() for cl in frozen_closed_loops(fam, fam.alphas)]
print(" gamma [deg]  pitch [deg]  collective [deg]  H2 norm  closed-loop radius")
for a, tr, norm, rho in zip(fam.alphas, fam.trims, fam.norms, radii):
    print(f"{np.degrees(a):12.1f} {np.degrees(tr.theta):12.3f} {np.degrees(tr.u_C[0]):17.3f} {norm:8.4f} {rho:19.4f}")

# Between the grid points: the largest multiplier over 41 frozen gammas (a posteriori check).
alphas, dense = dense_check(fam, n=41)
print(f"H2 norm range: {fam.norms.min():.4f} .. {fam.norms.max():.4f}")
print(f"max closed-loop radius on 41 gammas in [{np.degrees(alphas[0]):.0f}, {np.degrees(alphas[-1]):.0f}] deg: "
      f"{dense.max():.4f} (stable: {bool(dense.max() < 1)})")
