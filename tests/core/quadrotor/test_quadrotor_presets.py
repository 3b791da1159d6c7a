"""The Hummingbird's weight presets: its shipped default is core.quadrotor.weights' to the bit, a preset file is
read in the format every vehicle shares and held to the quadrotor's ranges (rotor-speed units), and the
command line's --weights designs with it exactly as the library does."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from app.cli import main
from core.errors import InputError
from core.multirate.weight_book import weights_to_toml
from core.quadrotor.family import QuadDesignConfig, design_family
from core.quadrotor.presets import WEIGHT_RANGES, load_weights, preset_names
from core.quadrotor.weights import DEFAULT_WEIGHTS, INPUT_SCALE
from core.rotorcraft.presets import load_weights as heli_weights


def test_the_shipped_default_is_the_modules_weights_and_within_its_ranges():
    assert preset_names() == ("default",)
    assert load_weights("default") == DEFAULT_WEIGHTS
    # the helicopter's ranges refuse it (a rotor-speed increment weight of 0.13): the quadrotor's take it
    lo, hi = WEIGHT_RANGES["input_rate"]
    assert (lo, hi) == pytest.approx((1 / INPUT_SCALE, 1e4 / INPUT_SCALE))
    assert lo <= DEFAULT_WEIGHTS.input_rate[0] <= hi


def test_a_preset_file_round_trips_and_a_value_past_the_range_is_named(tmp_path):
    w = dataclasses.replace(DEFAULT_WEIGHTS, input_rate=(0.5,) * 4)
    f = tmp_path / "mine.toml"
    f.write_text(weights_to_toml(w, "a slower quadrotor"))
    assert load_weights(str(f)) == w
    f.write_text(weights_to_toml(dataclasses.replace(DEFAULT_WEIGHTS, input_rate=(5.0,) * 4)))
    with pytest.raises(InputError, match=r"input_rate\[0\] = 5 is outside the allowed range \[0\.000133333, 1\.33333\]"):
        load_weights(str(f))
    with pytest.raises(InputError, match="neither a preset"):
        load_weights("paper-helix")  # the helicopter's preset is not the quadrotor's
    assert heli_weights("default") != DEFAULT_WEIGHTS


def test_simulate_weights_file_designs_as_the_library_does(tmp_path, capsys):
    w = dataclasses.replace(DEFAULT_WEIGHTS, input_rate=(0.5,) * 4)
    f = tmp_path / "mine.toml"
    f.write_text(weights_to_toml(w))
    out = tmp_path / "r.json"
    assert main(["simulate", "--vehicle", "hummingbird", "--weights", str(f), "--out", str(tmp_path / "q"),
                 "--json", str(out)]) == 0
    from core.flight.simulate import SimSettings, simulate
    from core.quadrotor.missions import mission

    fam = design_family(QuadDesignConfig(speed=2.0, weights=w))
    run = simulate(fam, mission("quad-helix"), SimSettings(noise_std=fam.config.sensor_noise))
    np.testing.assert_array_equal(np.load(tmp_path / "q.npz")["x"], run.x)
    assert json.loads(out.read_text())["status"] == "ok"
