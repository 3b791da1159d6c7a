"""Periodic H2 output-feedback synthesis (paper Sec. V.D, Eq. 32-33).

Plant P, h-periodic, in python-control's partition (the last ``nmeas``
outputs are measurements, the last ``ncon`` inputs are controls):

    x_{k+1} = A_k x_k + B1_k w_k + B2_k u_k
    z_k     = C1_k x_k            + D12_k u_k      (D11 = 0)
    y_k     = C2_k x_k + D21_k w_k                 (D22 = 0)

The optimal controller uses the current measurement, so it has a
feedthrough D_K (current-estimator form, as SLICOT SB10SD does for LTI
plants; Chen & Francis, "Optimal Sampled-Data Control Systems", 1995, ch. 6).
With X_k the control and Y_k the filter Riccati solutions (core.riccati):

    F_k  = -(R_k + B2'X_{k+1}B2)^{-1} (B2'X_{k+1}A + D12'C1),  R_k = D12'D12
    L_k  = (A Y_k C2' + B1 D21') W_k^{-1},                    W_k = D21 D21' + C2 Y_k C2'
    F0_k = (F_k Y_k C2' - (R_k + B2'X_{k+1}B2)^{-1} B2'X_{k+1}B1 D21') W_k^{-1}
    A_K = A + B2 F - (B2 F0 + L) C2,  B_K = B2 F0 + L,  C_K = F - F0 C2,  D_K = F0.

The controller state is the one-step prediction of the plant state, so
controllers designed at different operating points share coordinates and
may be interpolated entry by entry (the paper's Sec. V.D).

Multi-rate sampling: a measurement channel whose row of [C2_k D21_k] is all
zero at tick k is not sampled then. It is dropped from the filter at that
tick (time-varying measurement dimension) and the gains L_k, F0_k get zero
columns for it. No fictitious noise is added: it would change the design.

The method in prose: docs/theory.md, section 3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.errors import InputError, SynthesisError
from core.periodic.plant import check_sizes, partition, sampled_channels
from core.periodic.riccati import ControlRiccati, FilterRiccati, solve_control_riccati, solve_filter_riccati
from core.periodic.systems import PeriodicSS, h2norm, lft

__all__ = ["H2Result", "Residuals", "h2syn", "partition", "sampled_channels"]


@dataclass(frozen=True)
class Residuals:
    """How well the two Riccati solutions satisfy their equations (core.riccati).

    control[k], filter[k]: relative residual of the control equation at tick
    k and of the filter step Y_k -> Y_{k+1} (plain form, normalized by the
    size of the terms; core.riccati.ControlRiccati). control_max, filter_max:
    their maxima. methods: the start each took ("doubling" or "lifted DARE");
    newton_steps: the refinement steps after it. warnings: the text of every
    AccuracyWarning (largest residual above core.riccati.WARN_ABOVE = 1e-8).
    """

    control: np.ndarray
    filter: np.ndarray
    control_max: float
    filter_max: float
    methods: tuple[str, str]
    newton_steps: tuple[int, int]
    warnings: tuple[str, ...]

    def as_dict(self) -> dict:
        """Plain floats and lists, for JSON."""
        return {
            "control_max": self.control_max,
            "filter_max": self.filter_max,
            "control": [float(v) for v in self.control],
            "filter": [float(v) for v in self.filter],
            "methods": {"control": self.methods[0], "filter": self.methods[1]},
            "newton_steps": {"control": self.newton_steps[0], "filter": self.newton_steps[1]},
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class H2Result:
    """Result of :func:`h2syn`.

    controller: PeriodicSS y -> u (state = predicted plant state).
    closed_loop: PeriodicSS w -> z, state [x_P; x_K].
    norm: the closed-loop H2 norm (Eq. 33 convention, core.periodic.h2norm).
    sampled: (h, nmeas) bool, the channels used at each tick.
    F, F0: (h, ncon, n), (h, ncon, nmeas); L: (h, n, nmeas) (zero columns where not sampled).
    control, filter: the Riccati solutions.
    residuals: their relative residuals per tick and maxima (:class:`Residuals`;
    None on the LMI route).
    method: "riccati" or "lmi". The LMI route (core.lmi) has no Riccati
    solutions and its controller is not in observer form: F, F0, L, control
    and filter are None there, and ``lmi`` holds its core.lmi.OutputFeedbackLMI
    (the SDP bound, the LMI variables, solver statistics).
    """

    controller: PeriodicSS
    closed_loop: PeriodicSS
    norm: float
    sampled: np.ndarray
    F: np.ndarray | None = None
    F0: np.ndarray | None = None
    L: np.ndarray | None = None
    control: ControlRiccati | None = None
    filter: FilterRiccati | None = None
    method: str = "riccati"
    lmi: Any = None
    residuals: Residuals | None = None


def h2syn(P: PeriodicSS, nmeas: int, ncon: int, method: str = "riccati") -> H2Result:
    """Optimal periodic H2 output-feedback controller (module docstring).

    method="riccati" (default) solves the two periodic Riccati equations;
    method="lmi" solves the SDP of core.lmi.h2syn_lmi (cvxpy + Clarabel), the
    independent and much slower cross-check; its norm is that of its own
    closed loop, computed here in the same way.

    nmeas, ncon: integer counts (a bool, float or string is refused, as is
    a value out of range: core.plant.check_sizes), for either method.

    The optimal controller exists, and is returned, exactly when both
    Riccati equations have stabilizing solutions (core.riccati: D12 full
    column rank and D21 full row rank on the sampled rows at every tick,
    (A, B2) stabilizable, (C2, A) detectable, and no unit-circle mode hidden
    from the cost or from the noise). Otherwise InputError (bad sizes,
    D11 or D22 != 0) or SynthesisError naming the condition that fails,
    with its evidence. ``residuals`` reports how well each Riccati solution
    satisfies its equation; a residual above core.riccati.WARN_ABOVE after
    Newton refinement is also issued as a core.errors.AccuracyWarning.
    """
    if not isinstance(P, PeriodicSS):
        raise InputError(f"h2syn: P must be a PeriodicSS, got {type(P).__name__}")
    nmeas, ncon = check_sizes(P, nmeas, ncon)  # before either route: h2syn(P, True, 2) is refused by name
    if method == "lmi":
        from core.periodic.lmi import h2syn_lmi  # lazily, because cvxpy is slow to import (no cycle: core.lmi uses core.plant)

        res = h2syn_lmi(P, nmeas, ncon)
        return H2Result(controller=res.controller, closed_loop=res.closed_loop, norm=res.norm,
                        sampled=res.sampled, method="lmi", lmi=res)
    if method != "riccati":
        raise InputError(f"h2syn: method = {method!r}; it must be 'riccati' or 'lmi'")
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    for name, M in (("D11", D11), ("D22", D22)):
        if np.any(M != 0):
            k = int(np.argwhere(M != 0)[0][0])
            raise InputError(
                f"h2syn: requires {name} = 0, but {name} at tick {k} has max |entry| {np.abs(M[k]).max():.3g}"
            )
    h, n = P.h, P.n
    sampled = sampled_channels(C2, D21)
    try:
        ctrl = solve_control_riccati(A, B2, C1, D12)
    except SynthesisError as exc:
        raise SynthesisError(f"h2syn: {exc}".replace("(A, B, C, D)", "(A, B2, C1, D12)").replace("(A, B)", "(A, B2)")
                             .replace("D'D", "D12'D12"), exc.condition) from exc
    try:
        filt = solve_filter_riccati(
            A, B1, [C2[k][sampled[k]] for k in range(h)], [D21[k][sampled[k]] for k in range(h)]
        )
    except SynthesisError as exc:
        raise SynthesisError(f"h2syn: {exc}".replace("(A, B, C, D)", "(A, B1, C2, D21)").replace("(C, A)", "(C2, A)")
                             .replace("D D'", "D21 D21'"), exc.condition) from exc

    F = np.stack(ctrl.F)
    F0 = np.zeros((h, ncon, nmeas))
    L = np.zeros((h, n, nmeas))
    groups: dict[bytes, list[int]] = {}  # ticks with the same sampled channels, batched
    for k in range(h):
        if sampled[k].any():
            groups.setdefault(sampled[k].tobytes(), []).append(k)
    T = lambda M: np.swapaxes(M, 1, 2)  # noqa: E731
    try:
        for ks in groups.values():
            ks = np.asarray(ks)
            s = np.flatnonzero(sampled[ks[0]])
            C2s, D21s = C2[ks][:, s], D21[ks][:, s]
            W = np.stack([filt.W[k] for k in ks])
            Hc = np.stack([ctrl.H[k] for k in ks])
            L[ks[:, None], :, s] = T(np.stack([filt.L[k] for k in ks]))
            rhs = F[ks] @ filt.Y[ks] @ T(C2s) - np.linalg.solve(Hc, T(B2[ks]) @ ctrl.X[(ks + 1) % h] @ B1[ks] @ T(D21s))
            F0[ks[:, None], :, s] = np.linalg.solve(T(W), T(rhs))
    except np.linalg.LinAlgError as exc:  # H_k or W_k singular although both Riccati solutions were accepted
        raise SynthesisError(f"h2syn: the gains F0_k cannot be formed ({exc}): the Riccati solutions are "
                             "inaccurate for this plant", "riccati solver") from None
    BK = B2 @ F0 + L
    AK = A + B2 @ F - BK @ C2
    CK = F - F0 @ C2
    K = PeriodicSS(AK, BK, CK, F0)
    cl = lft(P, K, nmeas, ncon)
    try:
        norm = h2norm(cl)  # InputError when the closed loop is not stable
    except InputError:
        raise SynthesisError(
            f"h2syn: the closed loop is not stable (multiplier modulus {cl.spectral_radius():.6g}): "
            "the Riccati solutions are inaccurate for this plant",
            "closed-loop stability",
        ) from None
    residuals = Residuals(
        control=ctrl.residuals, filter=filt.residuals, control_max=ctrl.residual, filter_max=filt.residual,
        methods=(ctrl.method, filt.method), newton_steps=(ctrl.newton_steps, filt.newton_steps),
        warnings=tuple(w for w in (ctrl.warning, filt.warning) if w),
    )
    return H2Result(
        controller=K, closed_loop=cl, norm=norm, sampled=sampled, F=F, F0=F0, L=L, control=ctrl, filter=filt,
        residuals=residuals,
    )
