"""Component forces and moments of the X-Cell 60 (Gavrilets 2015, ch. 15, Sect. 15.4).

Scalar code compiled by numba (core.jit): these functions sit in the inner loop of
the truth-model integrator, the trim and the finite-difference Jacobians. They
are the only implementation of the loads; Python callers reach them through
core.rotorcraft.model. The constants come as ``XCellParams.packed`` (a float64
vector indexed by core.rotorcraft.params.K).

Signs (the chapter's text extraction drops every minus sign; each sign below is
taken from the physics and confirmed by the trim checks of tests/core/rotorcraft/test_rotorcraft_trim.py):

* main-rotor inflow ``mu_z = w_a / (Omega R)`` is positive for a descending
  rotor (flow from below raises the blade angle of attack, hence thrust);
* the main-rotor downwash moves the air *down* through the fuselage and the
  tail surfaces: the fuselage sees ``w_a - V_imr`` (Sect. 15.4.3, download
  at hover), the tail ``w_a + l q - K_lambda V_imr`` (Eqs. 15.37, 15.39);
* drag and lift forces oppose the air-relative velocity (fuselage, fin,
  stabilizer); the stabilizer's lift opposes ``w_ht``;
* the tail-rotor thrust points to -y (it must cancel the reaction torque
  ``-Q_e`` of the clockwise-turning main rotor): ``Y_tr < 0``,
  ``N_tr = -Y_tr l_tr > 0``; its induced flow blows +y over the fin,
  ``v_vf = v_a - eps V_itr - l_tr r`` (Eq. 15.36).

The tail rotor thrust is computed with the same thrust-inflow iteration as the
main rotor (Eqs. 15.4-15.6 with the tail-rotor parameters, blade pitch
``dr_cmd + dr_trim`` of Eq. 15.51, normal flow ``v_tr``), reduced by the fin
blockage factor f_t; the chapter's Eq. 15.47 is the linearization of exactly
this about the no-sideslip trim.
"""

from __future__ import annotations

import math

from core.jit import jit
from core.rotorcraft.params import K

#: Newton iterations of the inflow solve: the first ``N_RELAX`` steps use the
#: chapter's relaxation f_j (Padfield), the rest full Newton steps (quadratic
#: convergence, so a trim can be exact to ~1e-15 and finite differences smooth).
#: The iteration stops after a full step below ``TOL``, or below ``TOL_FAST`` when
#: that step is also under ``FAST_RATIO`` times the one before it: convergence is
#: then quadratic and the error left is of order TOL_FAST^2 (at most 3e-17 on 20,000
#: random operating points), one step less than waiting for 1e-15. Near zero thrust
#: in hover Newton converges only linearly; the ratio test then keeps iterating to
#: TOL. This solve is the truth model's most frequent inner loop.
N_RELAX = 2
MAX_ITER = 30
TOL = 1e-15
TOL_FAST = 1e-9
FAST_RATIO = 1e-4
#: Momentum-theory denominator separated from zero (vortex ring, Sect. 15.4.1.1).
LAMBDA_MIN = 1e-10


@jit
def inflow(theta0: float, mu2: float, mu_z: float, k: float, two_eta: float,
           ct_max: float, f_relax: float, tol_fast: float = TOL_FAST) -> tuple[float, float, bool]:
    """Thrust coefficient and inflow ratio, Eqs. 15.4-15.6 (Padfield's scheme).

    ``k = a sigma / 2``, ``two_eta = 2 eta_w``, ``mu2`` the squared advance
    ratio, ``mu_z`` the normal flow ratio. Returns ``(C_T, lambda_0, converged)``.
    ``tol_fast`` is the early-stop threshold (module docstring; 0 keeps iterating to TOL).
    """
    base = k * theta0 * (1.0 / 3.0 + 0.5 * mu2)
    half_k = 0.5 * k
    ct0 = base
    if ct0 > ct_max:
        ct0 = ct_max
    elif ct0 < -ct_max:
        ct0 = -ct_max
    lam = mu_z + ct0 / (two_eta * math.sqrt(mu2 + abs(ct0) / two_eta + 1e-12))
    converged = False
    n_relax, tol, ratio, lam_min = N_RELAX, TOL, FAST_RATIO, LAMBDA_MIN
    prev = math.inf  # the previous full Newton step
    for j in range(MAX_ITER):
        d = lam - mu_z
        big = mu2 + d * d
        if big < lam_min:
            big = lam_min
        s = math.sqrt(big)
        ct = base + half_k * (mu_z - lam)
        dct = -half_k
        if ct > ct_max:
            ct, dct = ct_max, 0.0
        elif ct < -ct_max:
            ct, dct = -ct_max, 0.0
        den = two_eta * s
        g = lam - ct / den
        dg = 1.0 - dct / den + ct * d / (den * big)
        step = g / dg
        if j < n_relax:
            lam -= f_relax * step
        else:
            lam -= step
            a = step if step >= 0.0 else -step
            if a < tol or (a < tol_fast and a < ratio * prev):
                converged = True
                break
            prev = a
    ct = base + half_k * (mu_z - lam)
    if ct > ct_max:
        ct = ct_max
    elif ct < -ct_max:
        ct = -ct_max
    return ct, lam, converged


@jit
def loads(c, ua: float, va: float, wa: float, p: float, q: float, r: float,
          Om: float, col: float, dr_cmd: float) -> tuple:
    """Every force, moment and rotor quantity that does not depend on a1, b1.

    ``c`` is ``XCellParams.packed``; velocities are air-relative body axes.
    Returns ``(T, lam0, Q_mr, Q_tr, da1_dmu, da1_dmuz, X, Y, Z, L, M, N, conv)``
    where X..N exclude the flapping terms of the main rotor (``X_mr = -T a1``,
    ``Y_mr = T b1``, ``L_mr``, ``M_mr``) and the engine torque; Z contains
    ``Z_mr = -T``.
    """
    A_mr, A_tr, CD0_mr, CD0_tr = c[K.A_mr], c[K.A_tr], c[K.CD0_mr], c[K.CD0_tr]
    CLa_ht, CLa_vf, CT_max_mr, CT_max_tr = c[K.CLa_ht], c[K.CLa_vf], c[K.CT_max_mr], c[K.CT_max_tr]
    K_mu, R_mr, R_tr, S_ht, S_vf = c[K.K_mu], c[K.R_mr], c[K.R_tr], c[K.S_ht], c[K.S_vf]
    S_x, S_y, S_z, a_sig_mr, a_sig_tr = c[K.S_x], c[K.S_y], c[K.S_z], c[K.a_sig_mr], c[K.a_sig_tr]
    dr_trim, eps_vf_tr, eta_w, eta_w_tr = c[K.dr_trim], c[K.eps_vf_tr], c[K.eta_w], c[K.eta_w_tr]
    f_relax, f_t, g_f, g_i, h_tr = c[K.f_relax], c[K.f_t], c[K.g_f], c[K.g_i], c[K.h_tr]
    half_rho, l_ht, l_tr, n_tr, rho = c[K.half_rho], c[K.l_ht], c[K.l_tr], c[K.n_tr], c[K.rho]
    sigma_mr, sigma_tr = c[K.sigma_mr], c[K.sigma_tr]
    OmR = Om * R_mr
    # --- main rotor thrust and inflow (Eqs. 15.3-15.7)
    mu2 = (ua * ua + va * va) / (OmR * OmR)
    mu_z = wa / OmR
    ct, lam0, conv_mr = inflow(col, mu2, mu_z, 0.5 * a_sig_mr, 2.0 * eta_w,
                               CT_max_mr, f_relax, TOL_FAST)
    qdyn = rho * OmR * OmR * A_mr
    T = ct * qdyn
    Vi = lam0 * OmR
    # --- main rotor torque (Eqs. 15.11-15.12)
    cq = ct * (lam0 - mu_z) + CD0_mr * sigma_mr / 8.0 * (1.0 + 7.0 / 3.0 * mu2)
    Q_mr = cq * qdyn * R_mr
    # --- flapping derivatives (Eqs. 15.25, 15.27); mu^2 sign(mu) -> mu mu_x (smooth)
    mu = math.sqrt(mu2)
    mu_x = ua / OmR
    da1_dmu = 2.0 * K_mu * (4.0 * col / 3.0 - lam0)
    da1_dmuz = K_mu * 16.0 * mu * mu_x / ((1.0 - 0.5 * mu2) * (8.0 * mu + a_sig_mr))
    # --- fuselage (Sect. 15.4.3): drag on air-relative velocity plus downwash
    wf = wa - Vi
    Vinf = math.sqrt(ua * ua + va * va + wf * wf)
    hr = half_rho
    X_fus = -hr * S_x * ua * Vinf
    Y_fus = -hr * S_y * va * Vinf
    Z_fus = -hr * S_z * wf * Vinf
    # --- wake intensity factor at the tail (Eqs. 15.48-15.49)
    den = Vi - wa
    if den <= 0.0:
        K_lam = 0.0
    else:
        ratio = ua / den
        if ratio <= g_i:
            K_lam = 0.0
        elif ratio >= g_f:
            K_lam = 1.5
        else:
            K_lam = 1.5 * (ratio - g_i) / (g_f - g_i)
    # --- tail rotor (Sect. 15.4.6)
    Om_tr = n_tr * Om
    OmR_tr = Om_tr * R_tr
    w_tr = wa + l_tr * q - K_lam * Vi
    v_tr = va - l_tr * r + h_tr * p
    mu2_tr = (ua * ua + w_tr * w_tr) / (OmR_tr * OmR_tr)
    mu_z_tr = v_tr / OmR_tr
    ct_tr, lam_tr, conv_tr = inflow(dr_cmd + dr_trim, mu2_tr, mu_z_tr, 0.5 * a_sig_tr,
                                    2.0 * eta_w_tr, CT_max_tr, f_relax, TOL_FAST)
    qdyn_tr = rho * OmR_tr * OmR_tr * A_tr
    Y_tr = -f_t * ct_tr * qdyn_tr
    cq_tr = ct_tr * (lam_tr - mu_z_tr) + CD0_tr * sigma_tr / 8.0 * (1.0 + 7.0 / 3.0 * mu2_tr)
    Q_tr = cq_tr * qdyn_tr * R_tr
    Vi_tr = lam_tr * OmR_tr
    # --- vertical fin (Eqs. 15.35-15.38)
    v_vf = va - eps_vf_tr * Vi_tr - l_tr * r
    Vinf_tr = math.sqrt(ua * ua + w_tr * w_tr)
    Y_vf = -hr * S_vf * (CLa_vf * Vinf_tr + abs(v_vf)) * v_vf
    ymax = hr * S_vf * (Vinf_tr * Vinf_tr + v_vf * v_vf)
    if Y_vf > ymax:
        Y_vf = ymax
    elif Y_vf < -ymax:
        Y_vf = -ymax
    # --- horizontal stabilizer (Eqs. 15.39-15.42)
    w_ht = wa + l_ht * q - K_lam * Vi
    Z_ht = -hr * S_ht * (CLa_ht * abs(ua) * w_ht + abs(w_ht) * w_ht)
    zmax = hr * S_ht * (ua * ua + w_ht * w_ht)
    if Z_ht > zmax:
        Z_ht = zmax
    elif Z_ht < -zmax:
        Z_ht = -zmax
    X = X_fus
    Y = Y_fus + Y_tr + Y_vf
    Z = -T + Z_fus + Z_ht
    L = (Y_vf + Y_tr) * h_tr
    M = Z_ht * l_ht
    N = -(Y_vf + Y_tr) * l_tr
    return (T, lam0, Q_mr, Q_tr, da1_dmu, da1_dmuz, X, Y, Z, L, M, N, conv_mr and conv_tr)
