"""The reproduction commands, run as a user would (core.cli.main), with their JSON."""

import json

import numpy as np

from core.cli import main


def test_table1_json(tmp_path, capsys):
    path = tmp_path / "t1.json"
    assert main(["table1", "--json", str(path)]) == 0
    d = json.loads(path.read_text())
    assert d["t_sp"] == [0.02, 0.04, 0.1, 0.2, 0.4]
    assert np.all(np.diff(d["h2"]) > 0)  # strictly increasing with t_sp
    assert abs(d["h2"][0] - d["lti_h2"]) <= 1e-6 * d["lti_h2"]  # t_sp = t_s equals the LTI solution
    assert "ratio h2(0.4)/h2(0.02)" in capsys.readouterr().out


def test_simulate_json_and_run_files(tmp_path):
    js, out = tmp_path / "s.json", tmp_path / "run.npz"
    assert main(["simulate", "--mission", "paper-ramp", "--out", str(out), "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert d["status"] == "ok" and len(d["segments"]) == 3
    assert all(s["p_e_m"] < 0.01 and s["psi_e_deg"] < 0.1 for s in d["segments"])
    assert max(d["peak_actuator_fraction"]) < 1 and d["simulate_s"] > 0
    assert out.is_file() and out.with_suffix(".json").is_file()


def test_check_json(tmp_path):
    js = tmp_path / "c.json"
    assert main(["check", "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert len(d["theorem_iii3"]) == 11
    assert all(all(r["conditions"].values()) for r in d["theorem_iii3"])
    assert d["dense_grid_max_multiplier"] < 1
    assert d["linearization_mismatch"] <= 1e-6 and d["naive_linearization_mismatch"] >= 1e-3


def test_check_certify_reports_plainly_when_not_attempted(tmp_path):
    js = tmp_path / "c.json"
    assert main(["check", "--certify", "--json", str(js)]) == 0
    cert = json.loads(js.read_text())["certificate"]
    assert cert["attempted"] is False and cert["states"] == 56 and cert["systems"] == 21
    assert "not attempted" in cert["message"]


def test_bad_mission_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "m.toml"
    bad.write_text('[[segment]]\nkind = "line"\nduration = 0\nspeed = 1\n')
    assert main(["simulate", "--mission", str(bad)]) == 2
    assert "duration = 0.0 s must be positive" in capsys.readouterr().err
