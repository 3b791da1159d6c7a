"""What the command line prints says what was computed: labels follow the arguments, help texts agree
with the code, actuators and worst cases are named, a long step is never silent."""

from __future__ import annotations

import time

from app.cli import main

SEG = '[[segment]]\nkind = "line"\nduration = 4.0\nspeed = 1.0\n'


def test_the_table1_ratio_is_labelled_with_the_periods_it_divides():
    from core.report.payloads import ratio_text

    paper = {"t_sp": [0.02, 0.1, 0.4], "ratio_last_first": 1.2}
    assert ratio_text(paper) == "ratio h2(0.4)/h2(0.02) = 1.200 (paper 1.372)"
    slow = {"t_sp": [0.02, 0.4, 1.0], "ratio_last_first": 1.6432}
    assert ratio_text(slow, 4) == "ratio h2(1)/h2(0.02) = 1.6432 (paper h2(0.4)/h2(0.02) = 1.3721)"


def test_the_batch_help_says_the_codes_default(capsys):
    from core.studies.campaign.execute import DEFAULT_BATCH

    try:
        main(["campaign", "--help"])
    except SystemExit:
        pass
    assert f"(default {DEFAULT_BATCH})" in " ".join(capsys.readouterr().out.split())


def test_simulate_names_the_actuators(tmp_path, monkeypatch, capsys):
    from core.rotorcraft.paper import PAPER_INPUT_NAMES

    f = tmp_path / "m.toml"
    f.write_text(SEG)
    assert main(["simulate", "--mission", str(f)]) == 0
    line = next(s for s in capsys.readouterr().out.splitlines() if "actuator" in s)
    assert all(f"{name} " in line for name in PAPER_INPUT_NAMES), line


def test_a_long_step_says_what_it_does_and_how_long_it_took(capsys):
    from app.cli.common import slow_notice

    with slow_notice("compiling", after_s=0.1):
        time.sleep(0.4)  # deliberate: a step longer than after_s
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "compiling ..." and err[1].startswith("compiling: done in 0.")
    with slow_notice("quick", after_s=0.5):
        pass
    time.sleep(0.6)  # deliberate: past after_s, a quick step's notice must still not appear
    assert capsys.readouterr().err == ""


def test_campaign_report_worst_cases_list_their_factors(tmp_path, capsys):
    from tests.support.campaigns import folder

    out = folder(tmp_path)
    assert main(["campaign-report", str(out)]) == 0
    worst = [s for s in capsys.readouterr().out.splitlines() if "campaign-fly" in s]
    assert worst and all("wind_mps " in s and "seed " in s for s in worst), worst


def test_every_option_of_serve_says_what_it_does(capsys):
    """`mrtrack serve --help` gives a text for every option (--host, --port and --export-dir had none)."""
    import re

    try:
        main(["serve", "--help"])
    except SystemExit:
        pass
    out = capsys.readouterr().out
    options = re.findall(r"^  (--[a-z-]+)( [A-Z_]+)?(.*)$", out, flags=re.M)
    assert {o for o, _, _ in options} >= {"--host", "--port", "--export-dir", "--memory-budget", "--max-sessions"}
    helped = set(re.findall(r"^  (--[a-z-]+)(?: [A-Z_]+)?\s{2,}\S", out, flags=re.M))
    wrapped = set(re.findall(r"^  (--[a-z-]+)(?: [A-Z_]+)?\n {10,}\S", out, flags=re.M))
    assert {o for o, _, _ in options} <= helped | wrapped, out


def test_a_mistyped_command_gets_the_closest_one_in_one_line(capsys):
    assert main(["simualte", "--mission", "paper-ramp"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mrtrack: error: 'simualte' is not a command: did you mean simulate?"]
    assert main(["zzz"]) == 2
    err = capsys.readouterr().err.strip()
    assert "'zzz' is not a command (the commands: serve, warm, trim," in err and "\n" not in err


def test_warm_compiles_ahead_and_a_second_run_only_loads(capsys):
    """``mrtrack warm``: the hot path compiled into the cache folder (or found there), then loaded."""
    from core.jit import cache_folder

    assert main(["warm"]) == 0
    first = capsys.readouterr().out.strip().splitlines()
    assert first[-1].startswith("mrtrack warm: compiled ") and str(cache_folder()) in first[-1]
    assert main(["warm"]) == 0
    again = capsys.readouterr().out.strip().splitlines()
    assert again == [f"mrtrack warm: compiled before: loaded from {cache_folder()} in {again[0].rsplit(' in ', 1)[1]}"]
