"""Multi-rate schedule, G_a and Theorem III.3

Builds the helicopter's augmented plant G_a (Eq. 17) at one trim, level flight
at V = 1 m/s, with the GPS position sampled every 0.4 s and everything else at
the 0.02 s base tick. Prints the sampling pattern, the four conditions of
Theorem III.3 and the H2 norm of the local design at that point.
"""

import numpy as np

from core.multirate.structure import augmented_plant, h2_plant
from core.multirate.theorem import theorem_iii3
from core.periodic.h2 import h2syn
from core.rotorcraft.design import DesignConfig, linearize

cfg = DesignConfig(speed=1.0, position_period=0.4, base_period=0.02)
sch = cfg.schedule  # core.rotorcraft.paper.paper_schedule: y = [y_m (12); y_r (4)], inputs at every tick
print(sch.describe())
for k in (0, 1):
    names = [n for n, g in zip(sch.output_names, sch.gamma(k)) if g]
    print(f"tick {k}: {len(names)} of {sch.n_outputs} outputs sampled: {' '.join(names)}")

# Trim at gamma = 0, error Jacobians (Eq. 31), ZOH at the base tick (Eq. 16).
Ad, Bd, Cdm, Cdr, tr = linearize(cfg, alpha=0.0)
print(f"trim: roll {np.degrees(tr.phi):.3f} deg, pitch {np.degrees(tr.theta):.3f} deg, residual {tr.residual:.1e}")
Ga = augmented_plant(Ad, Bd, Cdm, Cdr, sch)
print(f"G_a: {Ga.n} states [x; x^I; x^D], {Ga.ninputs} inputs, {Ga.noutputs} outputs, period h = {Ga.h} ticks")

# Theorem III.3: sufficient conditions for G_a to be stabilizable and detectable.
report = theorem_iii3(Ad, Bd, Cdm, Cdr, sch)
for c in report.conditions:
    print(f"Theorem III.3 {c.name}: {'holds' if c.passed else 'FAILS'} ({c.evidence})")
print(f"Theorem III.3 all conditions hold: {report.passed}")

# The H2 design plant on G_a with the default weights, and its periodic H2 controller.
res = h2syn(h2_plant(Ad, Bd, Cdm, Cdr, sch, cfg.weights), nmeas=sch.n_outputs, ncon=sch.n_inputs)
print(f"local design at gamma = 0: closed-loop H2 norm {res.norm:.4f}, "
      f"spectral radius {res.closed_loop.spectral_radius():.4f}")
