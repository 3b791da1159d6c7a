"""The trade-off commands as a user runs them (app.cli.main): weight presets, the GPS-period sweep,
calibration, and the multi-rate vs single-rate ordering under the calibrated preset."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from core.rotorcraft.paper import PAPER_TABLE1
from core.rotorcraft.presets import load_weights

SHORT = """name = "short"
design_speed = 2.0
[[segment]]
kind = "line"
duration = 6.0
speed = 2.0
[[segment]]
kind = "line"
duration = 6.0
speed = 2.0
gamma_deg = 20.0
"""


def test_table1_with_the_calibrated_preset_follows_the_papers_trend(tmp_path, capsys):
    js = tmp_path / "t1.json"
    assert main(["table1", "--weights", "paper-calibrated", "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    paper = np.asarray(PAPER_TABLE1) / PAPER_TABLE1[0]
    ours = np.asarray(d["h2"]) / d["h2"][0]
    assert np.all(np.abs(ours / paper - 1) < 0.02)  # within 2 % of the paper at every t_sp
    assert d["trend_max_relative_error"] == pytest.approx(np.max(np.abs(ours / paper - 1)))
    assert abs(d["h2"][0] - d["lti_h2"]) <= 1e-6 * d["lti_h2"]  # t_sp = t_s is the LTI problem
    assert d["weights"] == "paper-calibrated"
    # the default preset is flat: the reason the calibrated one exists
    assert main(["table1", "--weights", "default", "--json", str(js)]) == 0
    assert json.loads(js.read_text())["ratio_last_first"] < 1.01


def test_table1_marks_and_adds_the_position_period(tmp_path, capsys):
    js = tmp_path / "t1.json"
    assert main(["table1", "--position-period", "1.0", "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert d["t_sp"] == [0.02, 0.04, 0.1, 0.2, 0.4, 1.0] and d["h2"][-1] > d["h2"][-2]
    assert "1.00" in capsys.readouterr().out.split("<- --position-period")[0].splitlines()[-1]
    assert main(["table1", "--position-period", "0.03"]) == 2
    assert "0.03" in capsys.readouterr().err


def test_bad_weights_file_exits_2_naming_the_key(tmp_path, capsys):
    bad = tmp_path / "w.toml"
    bad.write_text("input_rat = 3.0\n")
    assert main(["table1", "--weights", str(bad)]) == 2
    assert "did you mean input_rate?" in capsys.readouterr().err
    assert main(["simulate", "--weights", "nope"]) == 2
    assert "neither a preset" in capsys.readouterr().err


@pytest.mark.parametrize("mission", ["paper-ramp", "paper-helix"])
def test_calibrated_preset_shows_figure_6s_degradation(tmp_path, mission, capsys):
    """Noise-free, the multi-rate run tracks worse than the single-rate one (the paper's Fig. 6),
    both fly with status ok and reach steady state. The first segment starts on its reference: its steady
    error is round-off, written and printed as 0 (core.flight.metrics.ROUND_OFF), never as 4.741e-14."""
    from core.flight.metrics import ROUND_OFF

    out = {}
    for flag in ([], ["--single-rate"]):
        js = tmp_path / "s.json"
        capsys.readouterr()
        assert main(["simulate", "--mission", mission, "--weights", "paper-calibrated", "--json", str(js)] + flag) == 0
        out[bool(flag)] = d = json.loads(js.read_text())
        assert d["status"] == "ok" and all(s["p_e_m"] < 0.01 for s in d["segments"])
        printed = capsys.readouterr().out
        assert d["round_off"] == ROUND_OFF and d["segments"][0]["p_e_m"] == d["segments"][0]["psi_e_deg"] == 0.0
        assert "segment 1 (line): |p_e| 0 m, |psi_e| 0 deg" in printed and "e-1" not in printed
        assert f"0: at most {ROUND_OFF:g}, the computation's round-off" in printed
        assert all(s["p_e_m"] > 0 for s in d["segments"][1:])  # the later segments' errors as they are
    assert out[False]["sensors"] == "multi" and out[True]["sensors"] == "single"
    assert out[False]["peak_p_E_m"] > out[True]["peak_p_E_m"]


def test_check_passes_with_the_calibrated_preset(tmp_path):
    js = tmp_path / "c.json"
    assert main(["check", "--weights", "paper-calibrated", "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert all(all(r["conditions"].values()) for r in d["theorem_iii3"])
    assert d["dense_grid_max_multiplier"] < 1 and d["linearization_mismatch"] <= 1e-6


def test_sweep_json_and_figure(tmp_path, capsys):
    m = tmp_path / "short.toml"
    m.write_text(SHORT)
    js, fig = tmp_path / "sw.json", tmp_path / "sw.png"
    assert main(["sweep", "--mission", str(m), "--position-periods", "0.02,1.0", "--noise", "--seeds", "2",
                 "--json", str(js), "--figure", str(fig)]) == 0
    d = json.loads(js.read_text())
    assert [r["position_period_s"] for r in d["rows"]] == [0.02, 1.0]
    assert d["noise"] and d["seeds"] == 2
    r0, r1 = d["rows"]
    for r in d["rows"]:
        for design in ("multi", "single"):
            v = np.asarray(r[design]["rms_p_E_m"]["values"])
            assert v.size == 2 and r[design]["rms_p_E_m"]["mean"] == pytest.approx(v.mean())
            assert r[design]["rms_p_E_m"]["std"] == pytest.approx(v.std())
    # t_sp = t_s is the single-rate design: the same flights
    assert r0["multi"]["rms_p_E_m"]["values"] == pytest.approx(r0["single"]["rms_p_E_m"]["values"], rel=1e-9)
    assert r1["multi"]["rms_p_E_m"]["mean"] > r0["multi"]["rms_p_E_m"]["mean"]  # a slower GPS costs
    assert r1["multi"]["h2_norm"] > r0["multi"]["h2_norm"]
    assert fig.stat().st_size > 10_000
    assert main(["sweep", "--mission", str(m), "--seeds", "3"]) == 2
    assert "without noise" in capsys.readouterr().err
    assert main(["sweep", "--position-periods", "0.4,abc"]) == 2


def test_calibrate_writes_a_preset_that_loads(tmp_path, capsys):
    out, js = tmp_path / "p.toml", tmp_path / "c.json"
    rc = main(["calibrate", "--max-evaluations", "2", "--out", str(out), "--json", str(js)])
    text = capsys.readouterr().out
    assert "eval   1:" in text and "eval   2:" in text
    rep = json.loads(js.read_text())
    assert rep["evaluations"] == 2 and rc == (0 if rep["achieved"]["feasible"] else 1)
    w = load_weights(str(out))
    assert out.read_text().startswith("# Produced by `mrtrack calibrate")
    assert list(w.input_rate) == pytest.approx(rep["weights"]["input_rate"])


def test_simulate_with_a_model_error(tmp_path, capsys):
    js = tmp_path / "s.json"
    assert main(["simulate", "--model-error", "mass=+10%,cg_z=+0.02", "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert d["model_error"] == "mass=+10%,cg_z=+0.02" and d["status"] == "ok"
    assert all(s["p_e_m"] < 1e-3 for s in d["segments"])
    assert "model error mass=+10%,cg_z=+0.02" in capsys.readouterr().out
    assert main(["simulate", "--model-error", "mas=+10%"]) == 2
    assert "did you mean mass?" in capsys.readouterr().err
