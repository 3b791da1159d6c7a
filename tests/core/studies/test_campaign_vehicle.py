"""Campaign specs take a ``vehicle``: the quadrotor's cases are designed with its own configuration, flown on its
truth model with its own model errors, and each row is what the library flies for that case; the helicopter's
specs keep their cases and ids; a foreign mission, weights, model error or unknown vehicle is a named error."""

from __future__ import annotations

import math
import re

import pytest

from core.errors import InputError
from core.flight.metrics import flight_metrics
from core.flight.simulate import SimSettings, simulate
from core.quadrotor.family import QuadDesignConfig, design_family
from core.quadrotor.missions import mission
from core.quadrotor.model_error import QuadModelError
from core.quadrotor.params import DEFAULT_PARAMS as QUAD
from core.studies.campaign.spec import _WIND_STREAM, direction_deg, spec_from_toml

SPEC = '''
name = "quad"
vehicle = "hummingbird"
missions = ["quad-helix"]
[design]
position_period = [0.2, 0.4]
sensors = ["multi", "single"]
[factors]
seeds = 2
wind_mps = [0.0, 1.5]
model_error = ["", "mass=+10%,k_eta=-5%"]
'''


def test_a_quadrotor_spec_expands_on_its_own_suite_tick_and_model_errors():
    spec = spec_from_toml(SPEC)
    assert spec.vehicle == "hummingbird" and spec.base_period == 0.01
    cases = spec.cases()
    # (2 GPS periods + the single-rate design) x 2 winds x 2 model errors x 2 seeds
    assert len(cases) == 3 * 2 * 2 * 2 == len({c.case_id for c in cases})
    configs = {spec.design_config(mission("quad-helix"), c) for c in cases}
    assert configs == {QuadDesignConfig(speed=2.0), QuadDesignConfig(speed=2.0).with_position_period(0.4),
                       QuadDesignConfig(speed=2.0).single_rate()}
    # the same spec without the vehicle line is another campaign (the helicopter's missions refuse it here)
    heli = spec_from_toml(SPEC.replace('vehicle = "hummingbird"\n', "").replace("quad-helix", "paper-ramp")
                          .replace("k_eta=-5%", "Ixx=-5%"))
    assert not {c.case_id for c in heli.cases()} & {c.case_id for c in cases}


def test_a_quadrotor_case_row_is_the_librarys_flight_of_that_case(tmp_path):
    from core.studies.campaign.execute import case_settings, fly_batch

    spec = spec_from_toml(SPEC)
    m = mission("quad-helix")
    case = next(c for c in spec.cases() if c.position_period == 0.4 and c.wind_mps == 1.5 and c.model_error
                and c.seed == 1)
    design = design_family(spec.design_config(m, case))
    row = fly_batch(design, m, [case])[0]
    # the same flight from its parts: the model error, the wind from the seed's direction, the suite's noise
    a = math.radians(direction_deg(1, _WIND_STREAM))
    truth = QuadModelError.parse("mass=+10%,k_eta=-5%").apply(QUAD)
    settings = case_settings(case, m, design)
    assert settings.truth_params == truth and settings.noise and settings.seed == 1
    assert settings.wind_inertial == pytest.approx((1.5 * math.cos(a), 1.5 * math.sin(a), 0.0), abs=1e-15)
    run = simulate(design, m, settings)
    metrics = flight_metrics(run, (QUAD.rotor_speed_max,) * 4, m.duration)
    assert row["status"] == run.status == "ok"
    assert row["rms_p_E_m"] == metrics.rms_p_E_m and row["peak_p_E_m"] == metrics.peak_p_E_m
    assert row["peak_actuator_pct"] == max(metrics.peak_actuator_pct)
    clean = simulate(design, m, SimSettings(noise_std=design.config.sensor_noise))
    assert row["rms_p_E_m"] > flight_metrics(clean, (QUAD.rotor_speed_max,) * 4, m.duration).rms_p_E_m


@pytest.mark.parametrize("edit, match", [
    (('vehicle = "hummingbird"', 'vehicle = "blimp"'), "vehicle 'blimp' is unknown"),
    (("quad-helix", "paper-ramp"), "mission 'paper-ramp' is the xcell60's"),
    (("[design]", '[design]\nweights = "paper-helix"'), "weights 'paper-helix' is neither a preset (default)"),
    (("k_eta=-5%", "S_x=+5%"), "model error: unknown parameter 'S_x'"),
    (("position_period = [0.2, 0.4]", "position_period = [0.015]"), "0.015"),
])
def test_a_bad_quadrotor_spec_gets_a_named_error(edit, match):
    with pytest.raises(InputError, match=re.escape(match)):
        spec_from_toml(SPEC.replace(*edit)).cases()
