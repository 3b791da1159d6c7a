"""Periodic H2 design of a random plant

Draws a small random 4-periodic plant whose last measurement is sampled only at
tick 0 (multi-rate, as the paper's GPS), designs the optimal periodic H2
controller with core.periodic.h2.h2syn, and checks the closed-loop H2 norm against the
impulse energy of the closed loop (Eq. 33), summed tick by tick.
"""

import numpy as np

from core.periodic.h2 import h2syn
from core.periodic.random_plants import paper_sized_plant, random_h2_plant

rng = np.random.default_rng(0)
h, nw, nu, nz, ny = 4, 3, 2, 4, 3

# Measurement 2 is sampled at tick 0 only: zero rows of [C2_k D21_k] at k = 1..3.
sampled = np.ones((h, ny))
sampled[1:, 2] = 0.0
P = random_h2_plant(rng, h, n=5, nw=nw, nu=nu, nz=nz, ny=ny, sampled=sampled)
res = h2syn(P, nmeas=ny, ncon=nu)
print(f"plant: h = {h} ticks, {P.n} states; open-loop spectral radius {P.spectral_radius():.4f}")
print(f"closed-loop H2 norm: {res.norm:.6f}")
print(f"closed-loop spectral radius: {res.closed_loop.spectral_radius():.4f}")
print("channels used per tick (rows = ticks):", res.sampled.astype(int).tolist())

# Independent check of the norm: impulses in each disturbance at each phase j,
# output energy summed over 300 ticks, averaged over the period (Eq. 33).
energy = 0.0
for j in range(h):
    for i in range(nw):
        w = np.zeros((300, nw))
        w[0, i] = 1.0
        _, z = res.closed_loop.simulate(w, k0=j)
        energy += np.sum(z**2)
print(f"impulse-response H2 norm: {np.sqrt(energy / h):.6f} (relative difference "
      f"{abs(np.sqrt(energy / h) / res.norm - 1):.1e})")

# The same synthesis at the paper's sizes: 28 states, h = 20, GPS rows sampled at k = 0.
big = h2syn(paper_sized_plant(np.random.default_rng(1)), nmeas=16, ncon=4)
print(f"paper-sized plant: closed-loop H2 norm {big.norm:.4f}, spectral radius "
      f"{big.closed_loop.spectral_radius():.4f}, Riccati paths {big.residuals.methods}")
