"""Periodic systems and periodic H2 (paper Sec. III.A and V.D): the lowest layer of core.

- ``systems``         PeriodicSS: lifting, stability, Gramians, H2 norm, LFTs (Eq. 12-13)
- ``plant``           the H2 plant partition shared by the Riccati and LMI routes
- ``riccati``         stabilizing solutions of the periodic Riccati equations (Eq. 32-33)
- ``h2``              periodic H2 output-feedback synthesis (h2syn)
- ``lti_h2``          the textbook LTI H2 controller (the h = 1 reference)
- ``lmi``             the LMI route (cvxpy + Clarabel): analysis, synthesis, certificates of small families
- ``common_lyapunov`` common periodic Lyapunov certificates for large families
- ``random_plants``   random periodic plants for tests, benchmarks and experiments

Nothing here knows of the multi-rate structure, the rotorcraft or a flight (tests/test_layout.py).
"""
