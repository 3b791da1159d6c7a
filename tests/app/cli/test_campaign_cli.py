"""The campaign commands' errors (one line, exit status 2, before any cluster starts) and Ctrl-C on a
running ``mrtrack campaign`` (a real SIGINT to its process group: the written parts stay valid, the
same command resumes)."""

import os
import signal
import subprocess
import sys
import time

import pytest

from app.cli import main
from core.studies.campaign.store import read_results
from tests.support.paths import ROOT

SPEC = """name = "cli"
missions = ["paper-ramp"]
[factors]
seeds = {seeds}
"""


@pytest.mark.parametrize("argv, match", [
    (["campaign", "{missing}", "--out", "{out}"], "not a readable file"),
    (["campaign", "{spec}", "--out", "{file}"], "is a file, not a folder"),
    (["campaign", "{spec}", "--out", "{out}", "--workers", "0"], "--workers 0 is outside [1, 256]"),
    (["campaign", "{spec}", "--out", "{out}", "--workers", "2", "--scheduler", "tcp://a:1"], "exclude each other"),
    (["campaign", "{spec}", "--out", "{out}", "--scheduler", "http://x"], "must be an address like tcp://HOST:8786"),
    (["campaign", "{spec}", "--out", "{out}", "--batch", "0"], "--batch 0 is outside"),
    (["campaign", "{bad}", "--out", "{out}"], "[factors] unknown key 'wind'"),
    (["campaign-report", "{out}"], "not a campaign folder"),
    (["campaign-fly", "{out}", "--case", "xyz"], "must be a case id"),
    (["campaign-fly", "{out}", "--case", "0123456789abcdef"], "not a campaign folder"),
])
def test_campaign_errors_are_one_line_with_status_2(tmp_path, capsys, argv, match):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.format(seeds=2))
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.format(seeds=2) + "wind = [1.0]\n")
    (tmp_path / "f").write_text("x")
    names = {"missing": tmp_path / "nope.toml", "out": tmp_path / "out", "file": tmp_path / "f", "spec": spec, "bad": bad}
    assert main([a.format(**names) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1 and err.startswith("mrtrack campaign")


@pytest.mark.cluster  # mrtrack campaign on a LocalCluster, twice
@pytest.mark.slow  # two campaign processes, each starting its cluster: 27 to 40 s measured
def test_ctrl_c_leaves_valid_parts_and_the_same_command_resumes(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.format(seeds=300))  # 300 flights in batches of 10
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "app.cli", "campaign", str(spec), "--out", str(out), "--workers", "1", "--batch", "10"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    table = out / "results.parquet"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and len(list(table.glob("part-*.parquet"))) < 2:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C at a terminal: the whole process group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "run the same command again to resume" in err
    first = read_results(out).column("case_id").to_pylist()
    assert 0 < len(first) < 300 and len(set(first)) == len(first)
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    assert f"{len(first)} already written" in done.stdout
    ids = read_results(out).column("case_id").to_pylist()
    assert len(ids) == 300 and len(set(ids)) == 300 and set(first) <= set(ids)
