"""H2 weight presets: the shipped files, the loader's named errors, the round trip."""

from __future__ import annotations

import pytest

from core.errors import InputError
from core.multirate.structure import H2Weights
from core.rotorcraft.design import DEFAULT_WEIGHTS, DesignConfig
from core.rotorcraft.presets import CHANNELS, load_weights, preset_names, weights_from_toml, weights_to_toml


def test_shipped_presets_load_and_every_one_says_where_it_comes_from():
    names = preset_names()
    assert names[0] == "default" and "paper-calibrated" in names
    from importlib import resources
    for name in names:
        text = (resources.files("core.rotorcraft") / "weight_presets" / f"{name}.toml").read_text()
        assert text.lstrip().startswith("#"), f"preset {name} has no comment saying where it comes from"
        w = load_weights(name)
        assert isinstance(w, H2Weights)
        DesignConfig(weights=w)  # the sizes fit the helicopter plant


def test_default_preset_is_the_field_default_of_a_configuration_without_a_mission():
    assert load_weights("default") == DEFAULT_WEIGHTS == DesignConfig().weights


def test_one_function_says_which_preset_a_mission_is_designed_with():
    from core.flight.mission import builtin_mission
    from core.rotorcraft.presets import MISSION_PRESETS, START_PRESET, preset_for, weights_for

    assert preset_for("paper-helix") == preset_for(builtin_mission("paper-helix")) == "paper-helix"
    assert preset_for("paper-ramp") == preset_for(None) == preset_for("my upload") == START_PRESET
    assert preset_for("paper-helix (edited)") == START_PRESET  # an edited mission is no longer the paper's flight
    assert set(MISSION_PRESETS.values()) <= set(preset_names())
    for name in ("paper-ramp", "paper-helix"):
        m = builtin_mission(name)
        # the library's mission-level entry points read it (design_for builds DesignConfig.for_mission's config)
        assert DesignConfig.for_mission(m).weights == weights_for(m) == load_weights(preset_for(name))
        assert DesignConfig.for_mission(m, "single").weights == weights_for(m)
    assert DesignConfig.for_mission(builtin_mission("paper-helix")).weights != DesignConfig.for_mission(
        builtin_mission("paper-ramp")).weights


def test_round_trip_through_toml(tmp_path):
    w = H2Weights(state=tuple(range(1, 13)), input_rate=(7.0, 8.0, 9.0, 10.0), integrator_noise=3e-5)
    path = tmp_path / "mine.toml"
    path.write_text(weights_to_toml(w, "made by a test\nsecond line"))
    assert path.read_text().startswith("# made by a test\n# second line\n")
    assert load_weights(str(path)) == w


@pytest.mark.parametrize("text, words", [
    ("input_rat = 3.0", ["unknown key 'input_rat'", "did you mean input_rate?"]),
    ("zzz = 3.0", ["unknown key 'zzz'", "valid keys are state"]),
    ("state = [1.0, 2.0]", ["state has 2 entries", "needs 12"]),
    ("input_rate = [1.0, 2.0, 3.0, 4.0, 5.0]", ["input_rate has 5 entries", "needs 4"]),
    ("input_rate = -1.0", ["input_rate[0] = -1", "positive"]),
    ("state = [-1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]", ["state[0] = -1", "non-negative"]),
    ("integrator_noise = 0.0", ["integrator_noise[0] = 0", "positive"]),
    ('state = "big"', ["state = 'big'", "must be a number or an array of numbers"]),
    ("state = true", ["must be a number"]),
    ("state = [", ["not valid TOML"]),
])
def test_bad_preset_files_get_named_errors(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text + "\n")
    with pytest.raises(InputError) as exc:
        load_weights(str(path))
    msg = str(exc.value)
    assert str(path) in msg
    for w in words:
        assert w in msg, msg


def test_unknown_names_and_other_files_are_refused(tmp_path):
    with pytest.raises(InputError, match="neither a preset"):
        load_weights("no-such-preset")
    other = tmp_path / "weights.txt"
    other.write_text("state = 1.0\n")
    with pytest.raises(InputError, match="neither a preset"):
        load_weights(str(other))
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00\x01" * 10)
    with pytest.raises(InputError, match="bin.toml"):
        load_weights(str(binary))


def test_channel_table_matches_the_plant():
    # every field of H2Weights is covered, with the helicopter's sizes (12 states, 4 inputs, 4 regulated)
    from dataclasses import fields
    assert set(CHANNELS) == {f.name for f in fields(H2Weights)}
    weights = weights_from_toml("\n".join(f"{k} = [{', '.join(['1.0'] * n)}]" for k, n in CHANNELS.items()))
    DesignConfig(weights=weights)


def test_every_shipped_preset_lies_in_the_weight_ranges_and_the_sliders_inside_them():
    """The ranges refuse nothing a preset or a slider gives (the sliders' values, in their shown unit,
    converted to SI, lie in the field's range)."""
    from app.model.weight_sliders import GROUPS, SHOWN_FACTOR
    from core.rotorcraft.presets import WEIGHT_RANGES, check_weights, load_weights, preset_names

    for name in preset_names():
        check_weights(load_weights(name))
    for _, sliders in GROUPS:
        for spec in sliders:
            lo, hi = WEIGHT_RANGES[spec.field]
            for c in spec.channels:
                for v in spec.value_range:
                    assert lo <= v / SHOWN_FACTOR[spec.field][c] <= hi * (1 + 1e-12), (spec.label, v)


def test_the_per_channel_box_refuses_what_the_ranges_refuse_in_its_unit():
    from app.model.weight_sliders import with_vector

    w = load_weights("paper-calibrated")
    with pytest.raises(InputError, match=r"weight state = 1e\+308 is outside the allowed range \[0, 1000\]"):
        with_vector(w, "state", "1e308")
    with pytest.raises(InputError, match=r"weight measurement_noise_std\[3\] = 600 is outside the allowed range "
                                         r"\[5\.72958e-05, 572\.958\]"):  # degrees for lambda: the box's unit
        with_vector(w, "measurement_noise_std", "0.02,0.02,0.02,600,0.3,0.3,0.1,0.1,0.1,0.5,0.5,0.5")
    assert with_vector(w, "state", "1000").state == (1000.0,)


def test_a_synthesis_that_fails_in_its_arithmetic_is_a_synthesis_error_naming_the_weight():
    """Weights past the ranges (the library takes any H2Weights) overflow the synthesis: a SynthesisError
    naming the largest weight, not numpy's bare ValueError."""
    import dataclasses

    from core.errors import SynthesisError
    from core.rotorcraft.design import DesignConfig, design_family

    w = dataclasses.replace(load_weights("paper-calibrated"), state=1e308)
    cfg = DesignConfig(weights=w, alpha_grid_deg=(-10.0, 0.0, 10.0))
    with pytest.raises(SynthesisError, match=r"failed numerically .*the largest weight is state = 1e\+308") as exc:
        design_family(cfg, cache=False)
    assert exc.value.condition == "numerics"
