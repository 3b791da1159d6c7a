"""The robustness Monte Carlo's factors (core.studies.robustness_factors): each seed's model error and gusts are
drawn within their ranges from the seed alone, written in the vehicle's --model-error syntax and applied as that
text applies; a flight of the Robustness study is the library's flight with those settings; a range past its
limit is a named error."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app.model.state import Settings
from app.session.robustness import factors_line, robustness_study
from app.view.text import md_text
from core.errors import InputError
from core.fleet.registry import vehicle
from core.flight.simulate import SimSettings, simulate
from core.flight.turbulence import Dryden
from core.studies.robustness_factors import FactorRanges, draw_factors, factor_settings


def test_the_draws_stay_within_their_ranges_and_depend_on_the_seed_alone():
    r = FactorRanges(mass_pct=10, inertia_pct=20, drag_pct=30, turbulence_mps=2.0)
    draws = [draw_factors(r, s, "xcell60") for s in range(200)]
    assert all(abs(d["mass"]) <= 10 and all(abs(d[k]) <= 20 for k in ("Ixx", "Iyy", "Izz"))
               and d["S_x"] == d["S_y"] == d["S_z"] and abs(d["S_x"]) <= 30 and 0 <= d["turbulence_mps"] <= 2
               for d in draws)
    assert draw_factors(r, 7, "xcell60") == draw_factors(r, 7, "xcell60") != draw_factors(r, 8, "xcell60")
    masses = np.array([d["mass"] for d in draws])
    assert masses.min() < -8 and masses.max() > 8  # uniform over the range, not stuck at a point
    # one range left at 0 moves no other factor's draw; the quadrotor's drag is its frame drag
    assert draw_factors(dataclasses.replace(r, inertia_pct=0), 7, "xcell60")["mass"] == draw_factors(r, 7, "xcell60")["mass"]
    assert set(draw_factors(r, 7, "hummingbird")) >= {"c_Dx", "c_Dy", "c_Dz"}
    assert draw_factors(FactorRanges(), 7, "xcell60") == {} and not FactorRanges()


@pytest.mark.parametrize("field, value", [("mass_pct", 60.0), ("inertia_pct", -1.0), ("turbulence_mps", 11.0),
                                          ("drag_pct", float("nan"))])
def test_a_range_past_its_limit_is_named(field, value):
    with pytest.raises(InputError, match=field):
        FactorRanges(**{field: value})


@pytest.mark.parametrize("name", ["xcell60", "hummingbird"])
def test_a_seeds_settings_are_its_model_error_text_and_its_gusts(name):
    v = vehicle(name)
    s = Settings.initial(vehicle=name)
    fam = v.family(s.design)
    r = FactorRanges(mass_pct=10, inertia_pct=10, turbulence_mps=1.0)
    base = SimSettings(noise=True, noise_std=s.noise_std)
    got, factors = factor_settings(fam, s.mission, base, r, 3)
    text = ",".join(f"{k}={x:+.9g}%" for k, x in factors.items() if k != "turbulence_mps")
    assert got.truth_params == v.model_error(text).apply(fam.trims[0].params)
    p0, p = fam.trims[0].params, got.truth_params
    assert p.m == pytest.approx(p0.m * (1 + factors["mass"] / 100), rel=1e-9)  # the text has 9 digits
    assert got.turbulence == Dryden((factors["turbulence_mps"],) * 3, speed_mps=s.mission.design_speed)
    assert got.seed == 3 and got.noise and got.noise_std == base.noise_std


def test_the_study_flies_each_seed_with_its_factors_and_names_the_worst():
    s = Settings.initial(vehicle="hummingbird")
    r = FactorRanges(mass_pct=20, turbulence_mps=1.5)
    out = robustness_study(lambda f, t: None, s, 8, r)
    v = vehicle("hummingbird")
    fam = v.family(s.design)
    peaks = []
    for seed in range(8):
        settings, _ = factor_settings(fam, s.mission, SimSettings(noise=True, noise_std=s.noise_std), r, seed)
        run = simulate(fam, s.mission, settings)
        peaks.append(float(np.linalg.norm(run.p_E, axis=1).max()))
    assert out["peak_p_E_m"] == pytest.approx(peaks, rel=1e-12)
    w = out["worst"]
    assert w["seed"] == int(np.argmax(peaks)) and w["factors"] == draw_factors(r, w["seed"], "hummingbird")
    line = factors_line(out)
    assert md_text("mass error +- 20") in line and f"worst: seed {w['seed']}" in line and "gusts" in line
    noise_only = robustness_study(lambda f, t: None, s, 8)
    assert factors_line(noise_only) == "" and out["peak_p_E_m"] != pytest.approx(noise_only["peak_p_E_m"])
