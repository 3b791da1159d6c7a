"""The multi-rate regulator and its gain scheduling (paper Sec. II.B, III, IV), plant-independent.

- ``sampling``         Schedule: the base tick and the sampling patterns Gamma_k, Omega_k (Eq. 5)
- ``structure``        H2 weights, ZOH, C_I, C_D, G_a, the H2 design plant and C(alpha_0) (Eq. 14-22)
- ``theorem``          Theorem III.3: when G_a is stabilizable and detectable, with the evidence
- ``local_design``     one local design (check, build, synthesize, compose) and the Table 1 sweep
- ``gain_scheduling``  gain scheduling of periodic controllers and the Eq. 23 controller (Eq. 23-26)
"""
