"""The reproduction commands, run as a user would (app.cli.main), with their JSON."""

import json

import numpy as np
import pytest
import scipy.linalg as sla

from app.cli import main
from core.flight.mission import load_mission
from core.rotorcraft.design import design_for, frozen_closed_loops
from core.rotorcraft.presets import load_weights


def test_table1_json(tmp_path, capsys):
    path = tmp_path / "t1.json"
    assert main(["table1", "--json", str(path)]) == 0
    d = json.loads(path.read_text())
    assert d["t_sp"] == [0.02, 0.04, 0.1, 0.2, 0.4]
    assert np.all(np.diff(d["h2"]) > 0)  # strictly increasing with t_sp
    # t_sp = t_s equals the standard LTI design (core.report.lti_check.lti_h2_norm: scipy DARE on the unlifted plant,
    # python-control's lft and norm): the README's 2e-13 relative (measured 6.3e-14 with `default`,
    # 1.13e-13 with `paper-calibrated`, flown here)
    assert abs(d["h2"][0] - d["lti_h2"]) <= 2e-13 * d["lti_h2"]
    assert "ratio h2(0.4)/h2(0.02)" in capsys.readouterr().out


def test_simulate_json_and_run_files(tmp_path):
    js, out = tmp_path / "s.json", tmp_path / "run.npz"
    assert main(["simulate", "--mission", "paper-ramp", "--out", str(out), "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert d["status"] == "ok" and len(d["segments"]) == 3
    # README, Flights: every segment ends with |p_e| < 1e-4 m (measured: at most 2.9e-5 m on paper-ramp);
    # the heading error measured at most 4e-4 deg, bounded at 0.01 deg
    assert all(s["p_e_m"] < 1e-4 and s["psi_e_deg"] < 0.01 for s in d["segments"])
    # README, Flights: peak actuator use stays below 70 % of any limit (measured: 60 %, the collective);
    # the controller clips at the limits, so a bound of 1 could never fail
    assert len(d["peak_actuator_fraction"]) == 4 and max(d["peak_actuator_fraction"]) < 0.70 and d["simulate_s"] > 0
    assert out.is_file() and out.with_suffix(".json").is_file()


def test_check_json(tmp_path):
    js = tmp_path / "c.json"
    assert main(["check", "--json", str(js)]) == 0
    d = json.loads(js.read_text())
    assert len(d["theorem_iii3"]) == 11
    assert all(all(r["conditions"].values()) for r in d["theorem_iii3"])
    assert d["dense_grid_max_multiplier"] < 1
    assert d["linearization_mismatch"] <= 1e-6 and d["naive_linearization_mismatch"] >= 1e-3
    res = d["riccati_residuals"]  # the Riccati residuals of every grid point's synthesis
    assert [r["alpha_deg"] for r in res] == [r["alpha_deg"] for r in d["theorem_iii3"]]
    assert all(len(r["control"]) == 20 and max(r["control"] + r["filter"]) == max(r["control_max"], r["filter_max"]) < 1e-10
               and r["warnings"] == [] for r in res)


@pytest.mark.slow  # the certificate search over 21 frozen loops: minutes
def test_check_certify_finds_the_lifted_certificate_and_it_checks_out(tmp_path, capsys):
    js = tmp_path / "c.json"
    assert main(["check", "--certify", "--weights", "default", "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "certificate search over 21 frozen loops (core.periodic.common_lyapunov): common Lyapunov certificate" in out
    assert "none exists with rho <" in out
    cert = json.loads(js.read_text())["certificate"]
    assert cert["found"] is True and cert["states"] == 56 and cert["systems"] == 21 and cert["blocks"] == 1
    assert cert["lower_bound"] <= cert["excluded_below"] < cert["rho"] < 1 and cert["margin"] > 0
    assert cert["rho"] - cert["excluded_below"] <= 1e-4  # the bisection's bracket, proven on both sides
    # independent check of the claim, with scipy's generalized eigenvalues on freshly built loops:
    # Phi' P Phi <= rate^2 P for every frozen loop's monodromy, rate = rho^h
    design = design_for(load_mission("paper-ramp"), "multi", weights=load_weights("default"))  # as --weights default
    P = np.asarray(cert["P"])[0]
    loops = frozen_closed_loops(design, np.radians(cert["alphas_deg"]))
    worst = 0.0
    for loop in loops:
        Phi = np.linalg.multi_dot([loop.A[k] for k in reversed(range(loop.h))])
        worst = max(worst, sla.eigh(Phi.T @ P @ Phi, P, eigvals_only=True)[-1])
    assert np.sqrt(worst) == pytest.approx(cert["rate"], rel=1e-8)
    assert max(loop.spectral_radius() for loop in loops) <= cert["rate"]


def test_bad_mission_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "m.toml"
    bad.write_text('[[segment]]\nkind = "line"\nduration = 0\nspeed = 1\n')
    assert main(["simulate", "--mission", str(bad)]) == 2
    assert "duration = 0.0 s must be positive" in capsys.readouterr().err
