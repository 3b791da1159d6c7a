"""The loop's frequency responses (core.periodic.responses): the return ratio of the lifted broken loop equals
python-control's frequency response of the same lifted system (multi-rate, and single-rate at h = 1), and S and T
are the sensitivities of the loop closed with positive feedback, (I - G)^-1 and G (I - G)^-1, of that response."""

from __future__ import annotations

import control
import numpy as np
import pytest

from app.model.state import Settings
from core.errors import InputError
from core.fleet.registry import vehicle
from core.multirate.grid_margins import frozen_parts, frozen_responses
from core.periodic.margins import break_loop
from core.periodic.responses import frequency_grid, loop_response


@pytest.mark.parametrize("single", [False, True])
def test_the_return_ratio_is_python_controls_frequency_response_of_the_lift(single):
    v = vehicle("xcell60")
    s = Settings.initial()
    fam = v.family(s.single_rate_design() if single else s.design)
    plant, K = frozen_parts(fam, v.linearize, 0.0)
    loop = break_loop(plant, K, "input", range(plant.ninputs))
    ts = fam.config.base_period
    omegas = frequency_grid(loop.h, ts, 40)
    r = loop_response(loop, omegas, ts)
    lifted = control.ss(loop.Phi, loop.Bw, loop.Cv, loop.Dv, loop.h * ts)
    fr = control.frequency_response(lifted, omegas)
    G = np.moveaxis(np.asarray(fr.complex), -1, 0)  # (outputs, inputs, F) -> (F, outputs, inputs)
    np.testing.assert_allclose(r["G"], G, rtol=1e-9, atol=1e-12)
    # S and T of the positive-feedback loop: S = (I - G)^-1, T = G S
    eye = np.eye(G.shape[1])
    S = np.linalg.inv(eye - G)
    assert r["S_max"] == pytest.approx(np.linalg.norm(S, 2, axis=(1, 2)), rel=1e-8)  # S of the G checked above
    assert r["T_max"] == pytest.approx(np.linalg.norm(G @ S, 2, axis=(1, 2)), rel=1e-8)  # S - I against G S


def test_the_family_responses_and_their_bounds():
    v = vehicle("hummingbird")
    fam = v.family(Settings.initial(vehicle="hummingbird").design)
    w = frequency_grid(fam.schedule.h, fam.config.base_period, 30)
    assert w[-1] == pytest.approx(np.pi / (20 * 0.01)) and np.all(np.diff(w) > 0)
    r = frozen_responses(fam, v.linearize, 0.0, w, sides=("input",))
    assert set(r) == {"input"} and r["input"]["sigma"].shape == (30, 4 * 20)
    with pytest.raises(InputError, match="points"):
        frequency_grid(20, 0.01, 1)
    with pytest.raises(InputError, match="frequencies"):
        loop_response(break_loop(*frozen_parts(fam, v.linearize, 0.0), "input", [0]), np.array([-1.0]), 0.01)
