"""One set of defaults: the weights preset a mission is designed with, read from one function
(core.rotorcraft.presets.preset_for) by the library, the command line and the dashboard's start settings;
``export-controller --mission paper-helix`` designs with the paper-helix preset and says so in its files."""

from __future__ import annotations

import json

import pytest

from app.cli import build_parser, main
from app.cli.common import weights_of
from app.model.state import Settings
from core.flight.mission import builtin_mission
from core.rotorcraft.design import DesignConfig
from core.rotorcraft.presets import load_weights, preset_for

#: every command that designs with --weights, and the mission its default is the preset of
WEIGHTED = {
    "simulate": ["simulate"], "sweep": ["sweep"], "check": ["check"], "table1": ["table1"],
    "figures": ["figures", "--out", "x"], "export-controller": ["export-controller", "--out", "x"],
}


@pytest.mark.parametrize("mission", ["paper-ramp", "paper-helix"])
def test_the_library_the_command_line_and_the_dashboard_start_from_one_preset(mission):
    m = builtin_mission(mission)
    expected = load_weights(preset_for(m))
    # the library: a mission's configuration
    assert DesignConfig.for_mission(m).weights == expected
    # the dashboard: its start settings are the library's configuration of the start mission
    start = Settings.initial(mission)
    assert start.design == DesignConfig.for_mission(m)
    # the command line: --weights left out means the mission's preset, named in the output
    parser = build_parser()
    for command, argv in WEIGHTED.items():
        args = parser.parse_args(argv)
        assert args.weights is None, command
        assert weights_of(args, m) == expected and args.weights == preset_for(m), command
    args = parser.parse_args(["simulate", "--weights", "default"])
    assert weights_of(args, m) == load_weights("default") and args.weights == "default"  # given: as given


def test_export_controller_of_paper_helix_designs_with_the_paper_helix_preset(tmp_path, capsys):
    out = tmp_path / "helix"
    assert main(["export-controller", "--mission", "paper-helix", "--out", str(out), "--no-compile",
                 "--json", str(tmp_path / "e.json")]) == 0
    assert "paper-helix, weights paper-helix:" in capsys.readouterr().out
    assert json.loads((tmp_path / "e.json").read_text())["weights"] == "paper-helix"
    record = json.loads((out / "coefficients.json").read_text())
    assert record["design"]["weights_name"] == "paper-helix"
    from core.codegen import design_config_from_record

    assert design_config_from_record(record["design"]).weights == load_weights("paper-helix")
    assert "weights paper-helix" in (out / "mrtrack_controller.h").read_text()
