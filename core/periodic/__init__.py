"""Periodic systems and periodic H2 (paper Sec. III.A and V.D): the lowest layer of core.

- ``systems``         PeriodicSS: lifting, stability, Gramians, H2 norm, LFTs (Eq. 12-13)
- ``plant``           the H2 plant partition shared by the Riccati and LMI routes
- ``riccati``         stabilizing solutions of the periodic Riccati equations (Eq. 32-33)
- ``h2``              periodic H2 output-feedback synthesis (h2syn)
- ``lti_h2``          the textbook LTI H2 controller (the h = 1 reference)
- ``lmi``             the LMI route (cvxpy + Clarabel): analysis, synthesis, certificates of small families
- ``common_lyapunov`` common periodic Lyapunov certificates for large families
- ``random_plants``   random periodic plants for tests, benchmarks and experiments

Nothing here knows of the multi-rate structure, the rotorcraft or a flight (tests/project/test_layout.py).

The public names below (``__all__``) are imported from their modules on first use (core.faces):
``import core.periodic`` stays cheap. docs/api.md shows each of them.
"""

from core.faces import lazy_face

#: module (relative to this package) -> the public names it defines
_FROM = {
    "systems": ("PeriodicSS", "h2norm", "gramian", "is_stabilizable", "is_detectable", "series", "parallel", "feedback", "lft"),
    "h2": ("h2syn", "h2syns", "H2Result", "optimal_norm"),
    "riccati": ("solve_control_riccati", "solve_filter_riccati"),
    "lti_h2": ("lti_h2_controller",),
    "lmi": ("h2norm_lmi", "h2syn_lmi", "certify_family"),
    "common_lyapunov": ("common_certificate",),
    "random_plants": ("random_h2_plant", "paper_sized_plant"),
}

__all__ = [name for names in _FROM.values() for name in names]
__getattr__, __dir__ = lazy_face(__name__, _FROM)
