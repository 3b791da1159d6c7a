"""The paper's constants for its rotorcraft application (Sec. V): the sensor suite and its channel
names, and Table 1 as printed. The plant-agnostic modules (core.multirate.structure, core.periodic.h2) know none of this."""

from __future__ import annotations

from core.multirate.sampling import Schedule

__all__ = ["PAPER_OUTPUT_NAMES", "PAPER_INPUT_NAMES", "TABLE1_PERIODS", "PAPER_TABLE1", "paper_schedule"]

#: y_m = x_e = [v; omega; p; lambda] (12), then y_r = [p_e; psi_e] (4) (Sec. V.C)
PAPER_OUTPUT_NAMES = (
    "u_B", "v_B", "w_B", "p_B", "q_B", "r_B", "x", "y", "z", "phi", "theta", "psi",
    "x_e", "y_e", "z_e", "psi_e",
)
#: collective, longitudinal and lateral cyclic, tail-rotor collective [rad]
PAPER_INPUT_NAMES = ("theta_0", "theta_1s", "theta_1c", "theta_0t")

#: Table 1's GPS periods [s] and closed-loop H2 norms, as printed in the paper
TABLE1_PERIODS = (0.02, 0.04, 0.1, 0.2, 0.4)
PAPER_TABLE1 = (10.40, 11.08, 12.18, 13.15, 14.27)


def paper_schedule(position_period: float = 0.4, base_period: float = 0.02) -> Schedule:
    """The paper's sensor suite (Sec. V.C): t_s = 0.02 s, position at t_sp, all else and inputs at t_s.

    Outputs y = [y_m; y_r] with y_m = x_e = [v(3); omega(3); p(3); lambda(3)] and
    y_r = [p_e(3); psi_e]; so Gamma_mk = I_12 at k = 0, else diag(1_3, 1_3, 0_3, 1_3),
    and Gamma_rk = I_4 at k = 0, else diag(0_3, 1) (for t_sp = 0.4 s, h = 20).
    """
    f, s = base_period, position_period
    return Schedule(
        base_period,
        output_periods=(f,) * 6 + (s,) * 3 + (f,) * 3 + (s,) * 3 + (f,),
        input_periods=(f,) * 4,
        n_regulated=4,
        output_names=PAPER_OUTPUT_NAMES,
        input_names=PAPER_INPUT_NAMES,
    )
