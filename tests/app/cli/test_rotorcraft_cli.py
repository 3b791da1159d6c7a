"""`mrtrack trim` prints the trim and writes the JSON keys."""

from __future__ import annotations

import json
import math

import pytest

from app.cli import main
from core.rotorcraft.trim import trim

KEYS = ["phi_deg", "theta_deg", "collective_deg", "lon_cyclic_deg", "lat_cyclic_deg",
        "tail_collective_deg", "main_rotor_torque_Nm", "induced_velocity_mps", "residual"]


def test_cli_trim_prints_and_writes_json(tmp_path, capsys):
    out = tmp_path / "trim.json"
    rc = main(["trim", "--speed", "5", "--gamma-deg", "10", "--yaw-rate-deg", "5",
               "--psi-ct-deg", "3", "--json", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "collective" in text and "margins" in text
    data = json.loads(out.read_text())
    for k in KEYS:
        assert k in data
    tr = trim(5.0, math.radians(10), math.radians(5), math.radians(3))
    assert data["collective_deg"] == pytest.approx(math.degrees(tr.u_C[0]), rel=1e-9)
    assert data["phi_deg"] == pytest.approx(math.degrees(tr.phi), rel=1e-9)
    assert data["tail_collective_deg"] == pytest.approx(math.degrees(tr.u_C[3]), rel=1e-9)
    assert data["residual"] < 1e-9


def test_cli_trim_error_exit_status(capsys):
    assert main(["trim", "--speed", "nan", "--gamma-deg", "0", "--yaw-rate-deg", "0"]) == 2
    assert "speed" in capsys.readouterr().err
    assert main(["trim", "--speed", "30", "--gamma-deg", "0", "--yaw-rate-deg", "0"]) == 2
    assert "advance ratio" in capsys.readouterr().err
