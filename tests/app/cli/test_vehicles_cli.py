"""`mrtrack vehicles` and `mrtrack simulate --vehicle hummingbird`: the vehicles listed from their own parameters,
the quadrotor flown from the command line exactly as the library flies it, and bad input one error line with exit
status 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from core.flight.simulate import SimSettings, simulate
from core.quadrotor.family import QuadDesignConfig, design_family
from core.quadrotor.missions import mission
from core.quadrotor.params import DEFAULT_PARAMS as QUAD
from core.rotorcraft.params import DEFAULT_PARAMS as HELI


def test_the_vehicles_are_listed_with_their_inputs_missions_and_suites(tmp_path, capsys):
    out = tmp_path / "v.json"
    assert main(["vehicles", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "hummingbird: AscTec Hummingbird quadrotor" in text and "xcell60: X-Cell 60 helicopter" in text
    got = {v["name"]: v for v in json.loads(out.read_text())["vehicles"]}
    assert [(u["min"], u["max"]) for u in got["xcell60"]["inputs"]] == [(-u, u) for u in HELI.u_max]
    assert {(u["min"], u["max"]) for u in got["hummingbird"]["inputs"]} == {(QUAD.rotor_speed_min, QUAD.rotor_speed_max)}
    assert got["hummingbird"]["missions"] == ["quad-ramp", "quad-helix"] and got["hummingbird"]["base_period_s"] == 0.01
    assert {s["name"]: s["period_s"] for s in got["hummingbird"]["sensors"]}["gps"] == 0.2


def test_simulate_vehicle_hummingbird_flies_what_the_library_flies(tmp_path, capsys):
    out = tmp_path / "run.json"
    assert main(["simulate", "--vehicle", "hummingbird", "--noise", "--seed", "2", "--out", str(tmp_path / "q"),
                 "--json", str(out)]) == 0
    said = capsys.readouterr().out
    assert "quad-helix on the AscTec Hummingbird quadrotor, GPS every 0.2 s, noise: status ok" in said
    payload = json.loads(out.read_text())
    fam = design_family(QuadDesignConfig(speed=2.0))
    run = simulate(fam, mission("quad-helix"), SimSettings(noise=True, seed=2, noise_std=fam.config.sensor_noise))
    assert payload["vehicle"] == "hummingbird" and payload["status"] == run.status == "ok"
    assert payload["peak_p_E_m"] == float(np.linalg.norm(run.p_E, axis=1).max())
    saved = np.load(tmp_path / "q.npz")
    np.testing.assert_array_equal(saved["x"], run.x)


@pytest.mark.parametrize("argv, said", [
    (["--vehicle", "humming"], "vehicle 'humming' is unknown; did you mean hummingbird?"),
    (["--vehicle", "hummingbird", "--mission", "paper-ramp"], "--mission 'paper-ramp' is the xcell60's"),
    (["--vehicle", "hummingbird", "--position-period", "0.015"],
     "sensor gps: period = 0.015 s is not an integer multiple of the base tick of 0.01 s (1.5 ticks)"),
    (["--vehicle", "hummingbird", "--weights", "paper-helix"], "weights 'paper-helix' is neither a preset (default) "
     "nor a readable .toml file"),
    (["--vehicle", "hummingbird", "--model-error", "S_x=+10%"], "model error: unknown parameter 'S_x': valid parameters "
     "are mass, Ixx, Iyy, Izz, k_eta, k_m, k_d, k_z, c_Dx, c_Dy, c_Dz, tau_m"),
    (["--vehicle", "hummingbird", "--model-error", "k_eta=-60%"], "model error: k_eta -60% is beyond the +-50% accepted"),
])
def test_bad_vehicle_input_is_one_line_and_exit_2(argv, said, capsys):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0], err


def test_sweep_vehicle_hummingbird_shows_what_the_gps_period_costs(tmp_path, capsys):
    from core.flight.metrics import flight_metrics

    out = tmp_path / "sweep.json"
    assert main(["sweep", "--vehicle", "hummingbird", "--periods", "0.01,0.2", "--json", str(out)]) == 0
    payload = json.loads(out.read_text())
    assert payload["vehicle"] == "hummingbird" and payload["mission"] == "quad-helix" and payload["base_period_s"] == 0.01
    at_tick, slow = payload["rows"]
    # the GPS at the tick is the single-rate twin itself; every 0.2 s it costs H2 norm
    assert at_tick["multi"]["h2_norm"] == pytest.approx(at_tick["single"]["h2_norm"], rel=1e-12)
    assert slow["multi"]["h2_norm"] > 1.15 * at_tick["multi"]["h2_norm"]
    fam = design_family(QuadDesignConfig(speed=2.0).with_position_period(0.2))
    m = flight_metrics(simulate(fam, mission("quad-helix")), QUAD.rotor_speed_max, mission("quad-helix").duration)
    assert slow["multi"]["rms_p_E_m"]["mean"] == m.rms_p_E_m
    assert "quad-helix, weights default, sensors multi, noise-free" in capsys.readouterr().out


@pytest.fixture(scope="module")
def quad_export(tmp_path_factory):
    out = tmp_path_factory.mktemp("quad-export") / "ctrl"
    assert main(["export-controller", "--vehicle", "hummingbird", "--out", str(out)]) == 0
    return out


def test_the_quadrotors_c_controller_flies_as_the_python_one(quad_export, tmp_path, capsys):
    """`export-controller --vehicle hummingbird`, then `simulate --controller DIR --compare` (the vehicle read from
    the export): the C controller in our loop flies the Python one's path, noise-free and noisy, to 1e-9 m."""
    rec = json.loads((quad_export / "coefficients.json").read_text())
    assert rec["vehicle"] == rec["design"]["vehicle"] == "hummingbird" and rec["u_unit"] == "rad/s"
    assert rec["u_min"] == [QUAD.rotor_speed_min] * 4 and rec["u_max"] == [QUAD.rotor_speed_max] * 4
    readme = (quad_export / "README.md").read_text()
    assert "| 0 | w_fl | rad/s | front-left rotor speed command |" in readme and "[0, 0, 0, 0] to [1500" in readme
    for extra in ([], ["--noise", "--seed", "4"]):
        out = tmp_path / f"run{len(extra)}.json"
        assert main(["simulate", "--controller", str(quad_export), "--compare", "--json", str(out), *extra]) == 0
        payload = json.loads(out.read_text())
        c = payload["controller"]
        assert payload["vehicle"] == "hummingbird" and payload["status"] == "ok" and c["same_as_python_design"]
        assert c["python_ticks"] == c["c_ticks"] == 5001 and c["max_position_difference_m"] <= 1e-9, c
    capsys.readouterr()


def test_a_quadrotor_export_takes_neither_another_vehicle_nor_its_mission(quad_export, capsys):
    assert main(["simulate", "--controller", str(quad_export), "--vehicle", "xcell60"]) == 2
    assert "flies the hummingbird; drop --vehicle" in capsys.readouterr().err
    assert main(["simulate", "--controller", str(quad_export), "--mission", "paper-helix"]) == 2
    assert "--mission 'paper-helix' is the xcell60's" in capsys.readouterr().err


def test_trim_vehicle_hummingbird_is_the_librarys_trim_and_names_the_envelope(tmp_path, capsys):
    import math

    from core.quadrotor.trim import trim

    out = tmp_path / "trim.json"
    assert main(["trim", "--vehicle", "hummingbird", "--speed", "2", "--gamma-deg", "10", "--yaw-rate-deg", "20",
                 "--json", str(out)]) == 0
    got = json.loads(out.read_text())
    tr = trim(2.0, math.radians(10.0), math.radians(20.0))
    assert got["vehicle"] == "hummingbird" and got["input_unit"] == "rad/s"
    assert list(got["inputs"].values()) == tr.w_C.tolist() and got["phi_deg"] == math.degrees(tr.phi)
    assert got["residual"] <= 1e-10
    capsys.readouterr()
    assert main(["trim", "--vehicle", "hummingbird", "--speed", "40", "--gamma-deg", "0", "--yaw-rate-deg", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs the front-left rotor at 2017 rad/s, outside the motors' range [0, 1500] rad/s" in err[0]


def test_table1_vehicle_hummingbird_matches_an_lti_h2_solve_at_the_base_tick(tmp_path, capsys):
    """`mrtrack table1 --vehicle hummingbird`: the H2 norm against the GPS period at level flight. At the base
    tick (every channel every tick) it equals the textbook LTI H2 problem of the same plant (scipy's DARE,
    the loop closed and normed by python-control), independent of the periodic synthesis; the norm grows
    with the GPS period."""
    import control

    from core.multirate.structure import h2_plant, zoh
    from core.periodic.lti_h2 import lti_h2_controller
    from core.periodic.plant import partition
    from core.quadrotor.linear import error_jacobians
    from core.quadrotor.sensors import default_suite, suite_schedule
    from core.quadrotor.trim import trim
    from core.vehicles.error_space import regulated_output_matrix

    out = tmp_path / "t1.json"
    assert main(["table1", "--vehicle", "hummingbird", "--json", str(out)]) == 0
    assert "<- the design's GPS period" in capsys.readouterr().out
    got = json.loads(out.read_text())
    assert got["t_sp"] == [0.01, 0.02, 0.05, 0.1, 0.2, 0.4] and got["vehicle"] == "hummingbird"
    assert all(a < b for a, b in zip(got["h2"], got["h2"][1:]))
    config = QuadDesignConfig(speed=2.0)
    A_e, B_e = error_jacobians(trim(2.0, 0.0, 0.0, 0.0))
    Ad, Bd = zoh(A_e, B_e, 0.01)
    sch = suite_schedule(default_suite().single_rate())
    P = h2_plant(Ad, Bd, np.eye(12), regulated_output_matrix(), sch, config.weights)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (M[0] for M in partition(P, sch.n_outputs, sch.n_inputs))
    K = control.ss(*lti_h2_controller(A, B1, B2, C1, C2, D12, D21), 0.01)
    plant = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), P.D[0], 0.01)
    lti = float(control.norm(plant.lft(K, ny=sch.n_outputs, nu=sch.n_inputs), 2))
    assert got["h2"][0] == pytest.approx(lti, rel=1e-8)


@pytest.mark.parametrize("argv, words", [
    (["table1", "--vehicle", "hummingbird", "--weights", "paper-calibrated"], "weights 'paper-calibrated' is neither"),
    (["table1", "--vehicle", "hummingbird", "--position-period", "0.015"], "0.015"),
    (["table1", "--vehicle", "blimp"], "vehicle 'blimp' is unknown"),
])
def test_table1_vehicle_bad_input_is_one_line_and_exit_2(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_check_vehicle_hummingbird_reports_the_quadrotors_design_checks(tmp_path, capsys):
    """`mrtrack check --vehicle hummingbird`: Theorem III.3 at each of its 9 grid points, the Riccati residuals,
    the frozen loops' largest multiplier, the linearization property (Eq. 23 against the naive scheduler), as
    the reproduction document states them; the helicopter's velocity-implementation flights are not flown."""
    from core.quadrotor.family import ALPHA_GRID_DEG, dense_check

    out = tmp_path / "check.json"
    assert main(["check", "--vehicle", "hummingbird", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count("Theorem III.3 holds") == len(ALPHA_GRID_DEG) and "velocity implementation" not in text
    got = json.loads(out.read_text())
    assert got["vehicle"] == "hummingbird" and "velocity_implementation" not in got
    assert [r["alpha_deg"] for r in got["theorem_iii3"]] == pytest.approx(list(ALPHA_GRID_DEG), abs=1e-12)
    assert max(max(r["control_max"], r["filter_max"]) for r in got["riccati_residuals"]) < 1e-12
    assert got["linearization_mismatch"] < 1e-5 < 1e-2 < got["naive_linearization_mismatch"]
    fam = design_family(QuadDesignConfig(speed=2.0))
    assert got["dense_grid_max_multiplier"] == dense_check(fam)[1].max() < 1.0
    assert main(["check", "--vehicle", "hummingbird", "--certify", "--per-tick"]) == 2
    assert "--per-tick: not yet for --vehicle hummingbird" in capsys.readouterr().err


def test_simulate_vehicle_hummingbird_flies_its_model_error(tmp_path, capsys):
    """`simulate --vehicle hummingbird --model-error ...`: the truth model is the Hummingbird with those
    parameters changed (checked field by field against HummingbirdParams), flown as the library flies it;
    the integrators absorb a heavier vehicle with weaker rotors (the steady errors back to millimetres)."""
    from dataclasses import replace

    from core.quadrotor.model_error import QuadModelError

    out = tmp_path / "run.json"
    assert main(["simulate", "--vehicle", "hummingbird", "--model-error", "mass=+10%,k_eta=-5%,tau_m=+0.002",
                 "--out", str(tmp_path / "q"), "--json", str(out)]) == 0
    truth = QuadModelError.parse("mass=+10%,k_eta=-5%,tau_m=+0.002").apply(QUAD)
    assert truth == replace(QUAD, m=QUAD.m * 1.1, k_eta=QUAD.k_eta * 0.95, tau_m=QUAD.tau_m + 0.002)
    fam = design_family(QuadDesignConfig(speed=2.0))
    run = simulate(fam, mission("quad-helix"), SimSettings(truth_params=truth, noise_std=fam.config.sensor_noise))
    np.testing.assert_array_equal(np.load(tmp_path / "q.npz")["x"], run.x)
    payload = json.loads(out.read_text())
    assert payload["status"] == "ok" and max(s["p_e_m"] for s in payload["segments"][1:]) < 0.01
    assert run.meta["model_error"]["m"] == [QUAD.m, QUAD.m * 1.1]


def test_margins_vehicle_hummingbird_are_the_multipliers_bounds(tmp_path, capsys):
    """`mrtrack margins --vehicle hummingbird`: one point per grid point for both families, channels named by the
    quadrotor's inputs and measured channels; at the level grid point each reported sensor gain and delay margin
    is stable just inside and unstable just outside, by the periodic closed loop's multipliers."""
    from core.multirate.structure import local_controller
    from core.periodic.margins import break_loop, closed_multipliers, delayed_multipliers
    from core.periodic.systems import PeriodicSS
    from core.quadrotor.family import ALPHA_GRID_DEG, linearize
    from core.quadrotor.margins import OUTPUT_NAMES
    from core.quadrotor.sensors import INPUTS

    out = tmp_path / "m.json"
    assert main(["margins", "--vehicle", "hummingbird", "--json", str(out)]) == 0
    got = json.loads(out.read_text())
    assert got["vehicle"] == "hummingbird" and got["mission"] == "quad-helix"
    for side in ("multi", "single"):
        assert len(got[side]["points"]) == len(ALPHA_GRID_DEG)
        assert list(got[side]["points"][0]["inputs"]) == list(INPUTS)
        assert list(got[side]["points"][0]["sensors"]) == list(OUTPUT_NAMES)
    design = design_family(QuadDesignConfig(speed=2.0))
    i = ALPHA_GRID_DEG.index(0.0)
    point = got["multi"]["points"][i]
    Ad, Bd, Cm, Cr, _ = linearize(design.config, float(design.alphas[i]))
    C = np.vstack([Cm, Cr])
    plant = PeriodicSS.constant(Ad, Bd, C, np.zeros((C.shape[0], Bd.shape[1])))
    K = local_controller(design.controllers[i], design.schedule)
    rho = lambda m: float(np.max(np.abs(m)))  # noqa: E731
    checked = 0
    for j, name in enumerate(OUTPUT_NAMES[:6]):  # the velocity and rate sensors: finite margins
        loop = break_loop(plant, K, "sensor", [j])
        ch = point["sensors"][name]
        lo, up = ch["gain_margin"]
        if up is not None:
            assert rho(closed_multipliers(loop, up * (1 - 1e-3))) < 1 < rho(closed_multipliers(loop, up * (1 + 1e-3)))
            checked += 1
        if lo is not None and lo > 1e-3:
            assert rho(closed_multipliers(loop, lo * (1 + 1e-3))) < 1 < rho(closed_multipliers(loop, lo * (1 - 1e-3)))
        d = ch["delay_margin_ticks"]
        if d is not None:
            assert rho(delayed_multipliers(loop, d - 1)) < 1 <= rho(delayed_multipliers(loop, d))
            assert ch["delay_margin_s"] == pytest.approx(d * 0.01)
    assert checked >= 3


@pytest.mark.slow  # the certificate search over the quadrotor's 17 frozen loops: about two minutes
def test_check_vehicle_hummingbird_certify_finds_a_certificate_that_checks_out(tmp_path, capsys):
    """`check --vehicle hummingbird --certify`: the lifted common Lyapunov certificate over the grid and its
    midpoints, checked independently: Phi' P Phi <= rate^2 P for every freshly built frozen loop's monodromy
    (scipy's generalized eigenvalues), the loops built from the quadrotor's own linearization."""
    import scipy.linalg as sla

    from core.multirate.grid_design import frozen_loop
    from core.quadrotor.family import linearize

    js = tmp_path / "c.json"
    assert main(["check", "--vehicle", "hummingbird", "--certify", "--json", str(js)]) == 0
    cert = json.loads(js.read_text())["certificate"]
    assert cert["found"] is True and cert["systems"] == 17 and cert["blocks"] == 1
    assert cert["lower_bound"] <= cert["excluded_below"] < cert["rho"] < 1 and cert["margin"] > 0
    fam = design_family(QuadDesignConfig(speed=2.0))
    P = np.asarray(cert["P"])[0]
    worst = 0.0
    for a in np.radians(cert["alphas_deg"]):
        loop = frozen_loop(tuple(linearize(fam.config, float(a))[:4]), fam.schedule, fam.fit.controller(float(a)))
        Phi = np.linalg.multi_dot([loop.A[k] for k in reversed(range(loop.h))])
        worst = max(worst, sla.eigh(Phi.T @ P @ Phi, P, eigvals_only=True)[-1])
    assert np.sqrt(worst) == pytest.approx(cert["rate"], rel=1e-8)
