"""X-Cell 60 SE parameters (Gavrilets, "Dynamic Model for a Miniature Aerobatic
Helicopter", Handbook of UAVs, Springer 2015, ch. 15, Table 15.1).

All values in SI units and radians. Derived constants that the right-hand
sides need on every call are computed once (``consts``) so that the dynamics
do no per-call object construction.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields
from functools import cached_property
from types import SimpleNamespace
from typing import Any

import numpy as np

from core.errors import InputError, check_finite


@dataclass(frozen=True)
class XCellParams:
    """Physical parameters of the MIT X-Cell 60 SE (chapter Table 15.1)."""

    # mass and inertia
    m: float = 8.2  #: mass [kg]
    Ixx: float = 0.18  #: rolling moment of inertia [kg m^2]
    Iyy: float = 0.34  #: pitching moment of inertia [kg m^2]
    Izz: float = 0.28  #: yawing moment of inertia [kg m^2]
    g: float = 9.81  #: gravity [m/s^2]
    rho: float = 1.225  #: air density [kg/m^3] (sea level; not in the table)
    # hub and flapping
    K_beta: float = 54.0  #: hub torsional stiffness [N m/rad]
    gamma_fb: float = 0.8  #: stabilizer-bar Lock number [-]
    B_dlat_nom: float = 4.2  #: lateral cyclic to flap gain at nominal rpm [rad/rad]
    A_dlon_nom: float = 4.2  #: longitudinal cyclic to flap gain at nominal rpm [rad/rad]
    K_mu: float = 0.2  #: scaling of flap response to speed variation [-]
    # main rotor
    Omega_nom: float = 167.0  #: nominal main-rotor speed [rad/s]
    R_mr: float = 0.775  #: main-rotor radius [m]
    c_mr: float = 0.058  #: main-rotor chord [m]
    a_mr: float = 5.5  #: main-rotor blade lift-curve slope [1/rad]
    CD0_mr: float = 0.024  #: main-rotor blade zero-lift drag coefficient [-]
    #: main-rotor max thrust coefficient [-] (Table 15.1; Eq. 15.7 with T_max = 2.5 m g
    #: would give 0.0052 at nominal speed; the table value is used)
    CT_max_mr: float = 0.0055
    I_beta_mr: float = 0.038  #: main-rotor blade flapping inertia [kg m^2]
    eta_w: float = 0.9  #: coefficient of non-ideal wake contraction [-]
    f_relax: float = 0.6  #: Newton relaxation of the inflow iteration [-]
    # tail rotor
    R_tr: float = 0.13  #: tail-rotor radius [m]
    c_tr: float = 0.029  #: tail-rotor chord [m]
    a_tr: float = 5.0  #: tail-rotor blade lift-curve slope [1/rad]
    CD0_tr: float = 0.024  #: tail-rotor blade zero-lift drag coefficient [-]
    CT_max_tr: float = 0.05  #: tail-rotor max thrust coefficient [-]
    eta_w_tr: float = 0.9  #: tail-rotor wake-contraction coefficient [-] (assumed as main rotor)
    n_tr: float = 4.66  #: gear ratio tail rotor / main rotor [-]
    n_es: float = 9.0  #: gear ratio engine shaft / main rotor [-]
    dr_trim: float = 0.1  #: tail-rotor pitch trim offset [rad] (Eq. 15.51)
    # vertical fin
    S_vf: float = 0.012  #: effective vertical-fin area [m^2]
    CLa_vf: float = 2.0  #: vertical-fin lift-curve slope [1/rad]
    eps_vf_tr: float = 0.2  #: fraction of fin area in the tail-rotor wash [-]
    # horizontal stabilizer
    S_ht: float = 0.01  #: horizontal-stabilizer area [m^2]
    CLa_ht: float = 3.0  #: horizontal-stabilizer lift-curve slope [1/rad]
    # engine and governor
    P_idle: float = 0.0  #: engine idle power [W]
    P_max: float = 2000.0  #: engine max power [W]
    K_p: float = 0.01  #: proportional governor gain [s/rad]
    K_i: float = 0.02  #: integral governor gain [1/rad]
    I_rot_over_I_beta: float = 2.5  #: rotating inertia in main-blade inertias [-]
    # fuselage
    S_x: float = 0.1  #: frontal fuselage drag area [m^2]
    S_y: float = 0.22  #: side fuselage drag area [m^2]
    S_z: float = 0.15  #: vertical fuselage drag area [m^2]
    # geometry
    h_mr: float = 0.235  #: main-rotor hub height above c.g. [m]
    l_tr: float = 0.91  #: tail-rotor hub location behind c.g. [m]
    h_tr: float = 0.08  #: tail-rotor hub height above c.g. [m]
    l_ht: float = 0.71  #: horizontal stabilizer location behind c.g. [m]
    # actuator limits (Sect. 15.5)
    d_lat_max: float = 0.096  #: lateral cyclic limit [rad]
    d_lon_max: float = 0.096  #: longitudinal cyclic limit [rad]
    d_col_max: float = 0.183  #: collective limit [rad]
    d_r_cmd_max: float = 0.38  #: tail-rotor pitch command limit [rad]
    # servos (Sect. 15.5), optional in the truth model
    servo_Tz: float = 104.0  #: cyclic/collective servo lead-lag zero [rad/s]
    servo_Tp: float = 33.0  #: cyclic/collective servo lead-lag pole [rad/s]
    servo_wn: float = 36.0  #: cyclic/collective servo natural frequency [rad/s]
    servo_zeta: float = 0.5  #: cyclic/collective servo damping ratio [-]
    servo_tr_wn: float = 2.0 * math.pi * 7.0  #: tail servo natural frequency [rad/s]
    servo_tr_zeta: float = 0.6  #: tail servo damping ratio [-]
    # validity
    mu_max: float = 0.15  #: advance-ratio validity limit [-]

    def __post_init__(self) -> None:
        for f in fields(self):
            check_finite(f"XCellParams.{f.name}", getattr(self, f.name))
        positive = [
            "m", "Ixx", "Iyy", "Izz", "g", "rho", "gamma_fb", "Omega_nom", "R_mr",
            "c_mr", "a_mr", "CT_max_mr", "I_beta_mr", "eta_w", "f_relax", "R_tr",
            "c_tr", "a_tr", "CT_max_tr", "eta_w_tr", "n_tr", "P_max", "I_rot_over_I_beta",
            "d_lat_max", "d_lon_max", "d_col_max", "d_r_cmd_max", "servo_Tz",
            "servo_Tp", "servo_wn", "servo_zeta", "servo_tr_wn", "servo_tr_zeta", "mu_max",
        ]
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise InputError(f"XCellParams.{name} = {getattr(self, name)!r} must be > 0")
        if not 0.0 < self.f_relax <= 1.0:
            raise InputError(f"XCellParams.f_relax = {self.f_relax} must be in (0, 1]")
        if self.l_tr <= self.R_mr + self.R_tr or self.h_tr <= 0.0:
            raise InputError(
                f"XCellParams: tail-rotor geometry l_tr = {self.l_tr} must exceed "
                f"R_mr + R_tr = {self.R_mr + self.R_tr} with h_tr = {self.h_tr} > 0"
            )

    @property
    def u_max(self) -> tuple[float, float, float, float]:
        """Actuator limits in input order [theta_0, theta_1s, theta_1c, theta_0t], in rad."""
        return (self.d_col_max, self.d_lon_max, self.d_lat_max, self.d_r_cmd_max)

    @property
    def I_rot(self) -> float:
        """Rotating inertia referred to the main-rotor speed [kg m^2] (Sect. 15.4.2)."""
        return self.I_rot_over_I_beta * self.I_beta_mr

    @property
    def sigma_mr(self) -> float:
        """Main-rotor solidity 2c/(pi R) (two blades) [-]."""
        return 2.0 * self.c_mr / (math.pi * self.R_mr)

    @property
    def sigma_tr(self) -> float:
        """Tail-rotor solidity 2c/(pi R) [-]."""
        return 2.0 * self.c_tr / (math.pi * self.R_tr)

    @property
    def f_t(self) -> float:
        """Fin blockage factor 1 - 3 S_vf / (4 pi R_tr^2) (chapter, after Eq. 15.46)."""
        return 1.0 - 3.0 * self.S_vf / (4.0 * math.pi * self.R_tr**2)

    @cached_property
    def consts(self) -> SimpleNamespace:
        """Derived constants used by the right-hand sides (computed once per instance)."""
        c = SimpleNamespace(**{f.name: float(getattr(self, f.name)) for f in fields(self)})
        c.A_mr = math.pi * self.R_mr**2
        c.A_tr = math.pi * self.R_tr**2
        c.a_sig_mr = self.a_mr * self.sigma_mr
        c.a_sig_tr = self.a_tr * self.sigma_tr
        c.sigma_mr = self.sigma_mr
        c.sigma_tr = self.sigma_tr
        c.f_t = self.f_t
        c.I_rot = self.I_rot
        c.tau_num = 16.0 / self.gamma_fb  # tau_e = 16 / (gamma_fb Omega), Eq. 15.23
        c.g_i = (self.l_tr - self.R_mr - self.R_tr) / self.h_tr  # wake geometry, Sect. 15.4.6
        c.g_f = (self.l_tr - self.R_mr + self.R_tr) / self.h_tr
        c.half_rho = 0.5 * self.rho
        return c

    @cached_property
    def packed(self) -> np.ndarray:
        """``consts`` as one float64 vector in the order of :data:`K`, the form the compiled model
        (core.rotorcraft.aero, core.rotorcraft.model) takes: ``packed[K.R_mr] == consts.R_mr``.
        Shared by every caller: do not write to it."""
        c = self.consts
        return np.array([getattr(c, name) for name in PACKED_NAMES], dtype=np.float64)


def _index_enum(names: tuple[str, ...]) -> Any:
    """The IntEnum ``K`` of ``names`` -> position. Typed Any: its members are made here at run time, where a
    type checker cannot see them."""
    return enum.IntEnum("K", {name: i for i, name in enumerate(names)}, module=__name__)


#: The order of :attr:`XCellParams.packed`: every parameter, then the derived constants.
PACKED_NAMES = tuple(f.name for f in fields(XCellParams)) + (
    "A_mr", "A_tr", "a_sig_mr", "a_sig_tr", "sigma_mr", "sigma_tr", "f_t", "I_rot", "tau_num", "g_i", "g_f",
    "half_rho")
#: Index of each constant in :attr:`XCellParams.packed` (compiled code reads ``c[K.name]``; numba freezes
#: these integers at compile time, which is why core.jit keys its cache on the source files).
K = _index_enum(PACKED_NAMES)

DEFAULT_PARAMS = XCellParams()
