"""The Analysis tab's margins (app.runtime.jobs.level_margins): each plant input's gain and delay margin at level
flight, multi-rate beside single-rate, checked on the periodic closed loop's multipliers: stable just inside each
reported margin, unstable just outside. The table the tab shows names the worst input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.model.state import Settings
from app.runtime.jobs import level_margins
from app.session.analysis_panel import margins_text
from app.view.text import md_text
from core.fleet.registry import vehicle
from core.periodic.margins import break_loop, closed_multipliers, delayed_multipliers
from core.periodic.systems import PeriodicSS


def _rho(m) -> float:
    return float(np.max(np.abs(m)))


@pytest.mark.parametrize("name", ["xcell60", "hummingbird"])
def test_each_reported_input_margin_is_the_edge_of_stability(name):
    v = vehicle(name)
    s = Settings.initial(vehicle=name)
    fam, twin = v.family(s.design), v.family(s.single_rate_design())
    m = level_margins(v, fam, twin)
    assert m["alpha"] == 0.0 and [c["name"] for c in m["multi"]] == list(v.inputs)
    for key, f in (("multi", fam), ("single", twin)):
        Ad, Bd, Cm, Cr, *_ = v.linearize(f.config, 0.0)
        C = np.vstack([Cm, Cr])
        plant = PeriodicSS.constant(Ad, Bd, C, np.zeros((C.shape[0], Bd.shape[1])))
        K = f.local_controller(0.0)
        for j, ch in enumerate(m[key]):
            loop = break_loop(plant, K, "input", [j])
            lo, up = ch["gain"]
            if math.isfinite(up):
                assert _rho(closed_multipliers(loop, up * (1 - 1e-3))) < 1 < _rho(closed_multipliers(loop, up * (1 + 1e-3)))
            if lo > 1e-3:
                assert _rho(closed_multipliers(loop, lo * (1 + 1e-3))) < 1 < _rho(closed_multipliers(loop, lo * (1 - 1e-3)))
            d = ch["delay_ticks"]
            if math.isfinite(d):
                d = int(d)
                assert _rho(delayed_multipliers(loop, d - 1)) < 1 <= _rho(delayed_multipliers(loop, d))
                assert ch["delay_s"] == pytest.approx(d * f.config.base_period)
    text = margins_text(m)
    worst = min(m["multi"], key=lambda c: c["disk"])["name"]
    assert f"<span id='worst-input'>{md_text(worst)}</span>" in text and text.count("\n| ") == len(v.inputs) + 1
