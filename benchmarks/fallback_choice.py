"""Measurement behind the choice of core.riccati's fallback start (issue 12): scipy DARE of the lifted
problem vs of the condensed one-period map, both followed by the backward sweep and Newton refinement.
It needs both starts, which only commit 444d90c holds (check it out to re-run); the result is in
benchmarks/results/h2syn_fallback_choice.txt. The lifted start was kept."""
import numpy as np, time, statistics, warnings
from core.h2 import h2syn
from core.periodic import PeriodicSS
from core.random_plants import random_h2_plant
import core.riccati as R
from tests.references import lifted_dare_design
warnings.simplefilter("ignore")
def paper_square(seed=0, h=20):
    ny = 16; sampled = np.ones((h, ny)); sampled[1:, 6:9] = 0; sampled[1:, 12:15] = 0
    return random_h2_plant(np.random.default_rng(seed), h, n=28, nw=20, nu=4, nz=4, ny=ny, sampled=sampled, radius=1.05), 16, 4
def unseen(seed=1):
    P = random_h2_plant(np.random.default_rng(seed), 2, 4, 4, 2, 3, 3)
    A = P.A.copy(); A[:, 0, :] = 0; A[:, :, 0] = 0; A[:, 0, 0] = 1.5
    C = P.C.copy(); C[:, :3, 0] = 0
    return PeriodicSS(A, P.B, C, P.D), 3, 2
cases = {"paper-sized, square D12": paper_square(),
         "square D12 h=3": (random_h2_plant(np.random.default_rng(0), 3, 4, 3, 2, 2, 2), 2, 2),
         "unseen unstable": unseen(),
         "square D21 h=1": (random_h2_plant(np.random.default_rng(2), 1, 4, 2, 2, 3, 2), 2, 2),
         "square D12 h=10 n=12": (random_h2_plant(np.random.default_rng(5), 10, 12, 6, 3, 3, 4, radius=2.0), 4, 3)}
for name, (P, ny, nu) in cases.items():
    ref = lifted_dare_design(P, ny, nu)[0]
    for fb in (R._fallback_lifted, R._fallback_condensed):
        R._FALLBACK_START = fb
        try:
            r = h2syn(P, ny, nu)
        except Exception as e:
            print(f'{name:24s} {fb.__name__:20s} FAILS: {str(e)[:90]}'); continue
        # residual before Newton
        R.MAX_NEWTON = 0; r0 = h2syn(P, ny, nu); R.MAX_NEWTON = 30
        t = []
        for _ in range(7):
            t0 = time.perf_counter(); h2syn(P, ny, nu); t.append(time.perf_counter() - t0)
        print(f"{name:24s} {fb.__name__:20s} {1e3*statistics.median(t):8.2f} ms  start res {r0.residuals.control_max:.1e}/{r0.residuals.filter_max:.1e} "
              f"steps {r.residuals.newton_steps} final {r.residuals.control_max:.1e}/{r.residuals.filter_max:.1e} methods {r.residuals.methods} rel {(r.norm-ref)/ref:.1e}")
