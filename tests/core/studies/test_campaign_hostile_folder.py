"""Hostile campaign results folders, part two: two writers on one folder (a lock), string columns that
expand past their byte limits, parts that are FIFOs, devices or folders, duplicated parts, and spec text
printed to a terminal. Each refusal is one line on stderr with exit status 2, run as a user runs it."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from app.cli import main
from core.studies.campaign import store
from core.studies.campaign.store import read_results
from tests.support.campaigns import SPEC, first_part, folder, measured, one_line
from tests.support.paths import ROOT

ENV = dict(os.environ, PYTHONPATH=str(ROOT))
LOCK = "campaign.lock"


def cli(*argv: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """``mrtrack argv`` as its own process, as a user runs it (a hang is a TimeoutExpired failure)."""
    return subprocess.run([sys.executable, "-m", "app.cli", *argv], cwd=ROOT, env=ENV, capture_output=True,
                          text=True, timeout=timeout)


def refused(proc: subprocess.CompletedProcess, *words: str) -> str:
    """The one stderr line of a refusal (exit status 2), checked to hold ``words``."""
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, err[-2000:])
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, err
    return err


def spec_file(tmp_path: Path, text: str = SPEC) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


# -- 1. one writer at a time -------------------------------------------------------------------------

def hold_lock(out: Path) -> int:
    """The folder's lock taken as a running campaign holds it (another open file description)."""
    fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return fd


def test_a_campaign_on_a_folder_another_campaign_writes_is_refused_before_any_cluster(tmp_path):
    out = folder(tmp_path)
    before = sorted(p.name for p in (out / "results.parquet").iterdir())
    fd = hold_lock(out)
    try:
        t0 = time.perf_counter()
        proc = cli("campaign", str(spec_file(tmp_path)), "--out", str(out), "--workers", "1", "--batch", "3")
        wall = time.perf_counter() - t0
    finally:
        os.close(fd)
    err = refused(proc, str(out), "another campaign is writing this folder")
    assert "one writer at a time" in err
    assert wall < 20, wall  # refused before a cluster starts
    assert sorted(p.name for p in (out / "results.parquet").iterdir()) == before


def test_the_lock_is_released_when_the_run_ends_and_readers_take_none(tmp_path, capsys):
    out = folder(tmp_path)
    with store.writer_lock(out):
        with store.writer_lock(out):  # re-entered by the same process (the CLI, then run_campaign)
            pass
        fd = os.open(out / LOCK, os.O_RDWR | os.O_NOFOLLOW)
        with pytest.raises(BlockingIOError):
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.close(fd)
        # a reader needs no lock: the report of a folder being written shows its complete parts
        assert main(["campaign-report", str(out), "--report-dir", str(tmp_path / "r")]) == 0
        assert "8 of 8 cases" in capsys.readouterr().out
    fd = hold_lock(out)  # released: another campaign may now take it
    os.close(fd)


@pytest.mark.parametrize("kind", ["symlink", "fifo"])
def test_a_lock_file_that_is_a_link_or_a_fifo_is_refused(tmp_path, kind):
    out = folder(tmp_path)
    victim = tmp_path / "victim"
    victim.write_text("precious\n")
    if kind == "symlink":
        (out / LOCK).symlink_to(victim)
    else:
        os.mkfifo(out / LOCK)
    proc = cli("campaign", str(spec_file(tmp_path)), "--out", str(out), "--workers", "1", timeout=30)
    refused(proc, LOCK, "symbolic link" if kind == "symlink" else "not a regular file")
    assert victim.read_text() == "precious\n"


@pytest.mark.cluster  # two mrtrack campaign processes on one folder, as the audit ran them
@pytest.mark.slow  # one LocalCluster start: 15 to 30 s
def test_two_campaigns_on_one_folder_the_second_is_refused_and_the_first_is_whole(tmp_path):
    spec = spec_file(tmp_path, SPEC.replace("seeds = 4", "seeds = 150"))  # 300 cases
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "app.cli", "campaign", str(spec), "--out", str(out),
                              "--workers", "1", "--batch", "10"], cwd=ROOT, env=ENV, start_new_session=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        table, deadline = out / "results.parquet", time.monotonic() + 150
        while time.monotonic() < deadline and first.poll() is None and not (
                table.is_dir() and any(table.glob("part-*.parquet"))):
            time.sleep(0.05)
        assert first.poll() is None, first.communicate()
        second = cli("campaign", str(spec), "--out", str(out), "--workers", "1", "--batch", "7")
        refused(second, str(out), "another campaign is writing this folder")
        os.killpg(first.pid, signal.SIGINT)
        _, err = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.wait()
    assert first.returncode == 130, err
    ids = read_results(out).column("case_id").to_pylist()
    assert 0 < len(ids) < 300 and len(set(ids)) == len(ids)


# -- 2. string columns have byte limits ------------------------------------------------------------

def _big_strings(out: Path, column: str, value_bytes: int, rows: int) -> int:
    """The part rewritten as ``rows`` rows whose ``column`` is one string of ``value_bytes`` bytes
    (dictionary encoded, zstd: a small file; built as a dictionary here, so that this process stays
    small: a child's peak memory counts its parent's pages until the exec); returns the file's size."""
    one = pq.read_table(first_part(out)).slice(0, 1)
    table = pa.concat_tables([one] * rows)
    values = pa.DictionaryArray.from_arrays(pa.array(np.zeros(rows, dtype=np.int32)), pa.array(["x" * value_bytes]))
    table = table.set_column(table.schema.get_field_index(column), column, values)
    path = first_part(out)
    pq.write_table(table, path, compression="zstd", store_schema=False)  # read back as plain strings
    assert pq.read_schema(path).field(column).type == pa.string()
    return path.stat().st_size


def clean_rss_mb(tmp_path: Path) -> float:
    """The peak memory [MB] of ``mrtrack campaign-report`` on a clean folder: the baseline (imports,
    figures, and this process's pages counted until the exec)."""
    rc, err, _wall, rss_mb = measured(["campaign-report", str(folder(tmp_path / "clean"))], tmp_path)
    assert rc == 0, err
    return rss_mb


def test_ten_megabyte_strings_are_refused_from_the_footer(tmp_path):
    base = clean_rss_mb(tmp_path)
    out = folder(tmp_path)
    size = _big_strings(out, "error", 10_000_000, 40)  # 400 MB once decoded
    assert size < 100_000, size
    rc, err, wall, rss_mb = measured(["campaign-report", str(out)], tmp_path)
    assert rc == 2, err[-2000:]
    err = err.strip()
    assert len(err.splitlines()) == 1 and "column error" in err and first_part(out).name in err, err
    assert f"the limit is {store.STRING_LIMITS['error']} bytes" in err, err
    assert "refused before decoding" in err, err
    assert wall < 30 and rss_mb < base + 100, (wall, rss_mb, base)


def test_a_long_string_repeated_past_the_footer_check_is_refused_before_it_expands(tmp_path):
    base = clean_rss_mb(tmp_path)
    out = folder(tmp_path)
    # 20,000 rows of one 10 kB sensors value: the footer's sizes pass (the dictionary holds it once),
    # the dense column would be 200 MB; the dictionary is read and its values measured instead
    _big_strings(out, "sensors", 10_000, 20_000)
    rc, err, wall, rss_mb = measured(["campaign-report", str(out)], tmp_path)
    assert rc == 2, err[-2000:]
    err = err.strip()
    assert len(err.splitlines()) == 1 and "column sensors" in err, err
    assert f"the limit is {store.STRING_LIMITS['sensors']} bytes" in err, err
    assert wall < 30 and rss_mb < base + 100, (wall, rss_mb, base)


def test_the_rows_a_campaign_writes_fit_the_limits(tmp_path):
    from core.studies.campaign.execute import case_row
    from core.studies.campaign.spec import spec_from_toml

    case = spec_from_toml(SPEC).cases()[0]
    row = case_row(case, None, None, None, 0.0, "SynthesisError: " + "evidence " * 10_000)
    assert len(row["error"].encode()) <= store.STRING_LIMITS["error"]
    out = folder(tmp_path, edit=lambda rows: rows[0].update(error=row["error"]))
    assert read_results(out).num_rows == 8


def test_strings_at_their_limits_are_read(tmp_path):
    """The byte limits refuse no table a campaign could write: 2000 rows, each string at its limit."""
    out = folder(tmp_path)
    one = pq.read_table(first_part(out)).slice(0, 1).to_pylist()[0]
    rows = []
    for i in range(2000):
        row = dict(one)
        for column, limit in store.STRING_LIMITS.items():
            row[column] = (f"{i:06d}" + os.urandom(limit).hex())[:limit]  # distinct values: no dictionary help
        rows.append(row)
    pq.write_table(pa.Table.from_pylist(rows, schema=pq.read_schema(first_part(out))), first_part(out))
    table = read_results(out)
    assert table.num_rows == 2000 and table.schema.field("error").type == pa.string()


# -- 3. a part that is not a regular file ------------------------------------------------------------

@pytest.mark.parametrize("command", ["campaign-report", "campaign-fly", "campaign"])
def test_a_fifo_part_is_refused_by_type_and_hangs_nothing(tmp_path, command):
    out = folder(tmp_path)
    os.mkfifo(out / "results.parquet" / "part-fifo.parquet")
    argv = {"campaign-report": [str(out)], "campaign-fly": [str(out), "--case", "0123456789abcdef"],
            "campaign": [str(spec_file(tmp_path)), "--out", str(out), "--workers", "1"]}[command]
    t0 = time.perf_counter()
    proc = cli(command, *argv, timeout=30)
    refused(proc, "part-fifo.parquet", "is a FIFO", "not a regular file")
    assert time.perf_counter() - t0 < 20  # the resume too: refused before a cluster starts


@pytest.mark.parametrize("make, words", [
    (lambda p: p.mkdir(), "is a folder"),
    (lambda p: os.symlink("/dev/zero", p), "symbolic link"),
])
def test_a_folder_or_a_device_link_as_a_part_is_refused(tmp_path, capsys, make, words):
    out = folder(tmp_path)
    make(out / "results.parquet" / "part-odd.parquet")
    assert main(["campaign-report", str(out)]) == 2
    assert words in one_line(capsys)


@pytest.mark.parametrize("record", ["spec.toml", "campaign.json"])
def test_a_fifo_record_is_refused(tmp_path, record):
    out = folder(tmp_path)
    (out / record).unlink()
    os.mkfifo(out / record)
    if record == "spec.toml":  # a resume reads it before anything else (campaign.json it replaces)
        proc = cli("campaign", str(spec_file(tmp_path)), "--out", str(out), "--workers", "1", timeout=30)
        refused(proc, record, "not a regular file")
    report = cli("campaign-report", str(out), timeout=30)
    refused(report, record)


# -- 4. duplicated parts --------------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["campaign-report", "campaign"])
def test_a_part_copied_under_another_name_is_refused(tmp_path, command):
    out = folder(tmp_path)
    part = first_part(out)
    copy = part.with_name("part-copy.parquet")
    shutil.copyfile(part, copy)
    case = pq.read_table(part).column("case_id")[0].as_py()
    argv = [str(out)] if command == "campaign-report" else [str(spec_file(tmp_path)), "--out", str(out),
                                                            "--workers", "1"]
    proc = cli(command, *argv, timeout=120)
    err = refused(proc, part.name, copy.name, "case")
    assert any(cid in err for cid in pq.read_table(part).column("case_id").to_pylist()), (case, err)


def test_a_case_twice_in_one_part_is_refused(tmp_path, capsys):
    out = folder(tmp_path, edit=lambda rows: rows[1].update(case_id=rows[0]["case_id"]))
    assert main(["campaign-report", str(out)]) == 2
    err = one_line(capsys)
    assert "twice" in err and first_part(out).name in err


# -- 5. spec text printed to a terminal ------------------------------------------------------------------

HOSTILE_NAME = "evil \x1b[2J\x1b]0;owned\x07 \u202eexe.txt"


class _FakeClient:
    def __init__(self, *a, **k):
        pass

    def close(self):
        pass


def test_the_campaign_command_prints_a_spec_name_without_control_characters(tmp_path, capsys, monkeypatch):
    import distributed

    from core.studies.campaign import execute

    text = SPEC.replace('"hostile"', json.dumps(HOSTILE_NAME))
    out = folder(tmp_path, text)  # every case written: the run flies nothing, a client is never used
    monkeypatch.setattr(distributed, "Client", _FakeClient)
    monkeypatch.setattr(distributed, "as_completed", iter)  # no batch to wait for
    monkeypatch.setattr(execute, "local_cluster", lambda workers=None: _FakeClient())
    assert main(["campaign", str(spec_file(tmp_path, text)), "--out", str(out), "--workers", "1"]) == 0
    cap = capsys.readouterr()
    printed = cap.out + cap.err
    assert "evil" in printed and "8 already written" in printed
    for bad in ("\x1b", "\x07", "\u202e"):
        assert bad not in printed, repr(printed)
