"""Hostile campaign folders and hostile text for the command line: each is one line on stderr with
exit status 2 (no traceback), a resume never writes or deletes through a symbolic link, printed
text carries no terminal control characters and its commands are shell-quoted, and a table that
expands past the row limit is refused before decoding, with its time and memory measured."""

from __future__ import annotations

import json
import math
import shlex
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from app.cli import main
from core.studies.campaign.store import MAX_ROWS, SCHEMA
from tests.support.campaigns import SPEC, first_part, folder, measured, one_line


def test_a_clean_folder_reports(tmp_path, capsys):
    out = folder(tmp_path)
    assert main(["campaign-report", str(out)]) == 0
    assert "8 of 8 cases" in capsys.readouterr().out


@pytest.mark.parametrize("damage, words", [
    (lambda out: first_part(out).write_bytes(b"PAR1 not really a parquet file"), "not a Parquet file"),
    (lambda out: pq.write_table(pa.table({"x": [1, 2]}), first_part(out)), "column 'x' is not a campaign column"),
    (lambda out: pq.write_table(pq.read_table(first_part(out)).drop_columns(["status"]), first_part(out)),
     "lacks the column status"),
    (lambda out: pq.write_table(pq.read_table(first_part(out)).set_column(
        SCHEMA.get_field_index("peak_p_E_m") - 2, "peak_p_E_m", pa.array(["big"] * 8)), first_part(out)),
     "column peak_p_E_m is string, not double"),
    (lambda out: (out / "campaign.json").write_text(json.dumps({"name": "x", "spec_dir": ".", "cases": "8"})),
     "cases = '8' is not an integer"),
    (lambda out: (out / "campaign.json").write_text("{not json"), "campaign.json: not JSON"),
    (lambda out: (out / "spec.toml").write_text("x = ["), "spec.toml: not valid TOML"),
    (lambda out: (out / "spec.toml").write_text("x = " + "[" * 3000), "spec.toml: arrays or tables nested deeper"),
])
@pytest.mark.parametrize("command", ["campaign-report", "campaign-fly"])
def test_hostile_result_folders_are_one_line_errors(tmp_path, capsys, damage, words, command):
    out = folder(tmp_path)
    damage(out)
    argv = [command, str(out)] + (["--case", "0123456789abcdef"] if command == "campaign-fly" else [])
    assert main(argv) == 2
    assert words in one_line(capsys)


def test_the_refly_of_a_folder_with_a_text_metric_is_refused(tmp_path, capsys):
    out = folder(tmp_path)
    t = pq.read_table(first_part(out))
    i = t.schema.get_field_index("rms_p_E_m")
    pq.write_table(t.set_column(i, "rms_p_E_m", pa.array(["0.1"] * t.num_rows)), first_part(out))
    case = t.column("case_id")[0].as_py()
    assert main(["campaign-fly", str(out), "--case", case]) == 2
    assert "column rms_p_E_m is string, not double" in one_line(capsys)


def test_a_resume_with_a_spec_toml_that_is_not_toml_is_refused(tmp_path, capsys):
    out = folder(tmp_path)
    (out / "spec.toml").write_bytes(b"\x89PNG\r\n\x1a\n binary")
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    assert "spec.toml: not UTF-8 text" in one_line(capsys)


def test_a_spec_name_with_matplotlib_math_and_control_characters_is_drawn_and_printed_safely(tmp_path, capsys):
    name = "$\\frac{1}{$ \x1b[2J\x1b]0;owned\x07"
    out = folder(tmp_path, SPEC.replace('"hostile"', json.dumps(name)),
                 edit=lambda rows: rows[0].update(case_id="0; touch pwned\x1b[2J", status="diverged",
                                                  peak_p_E_m=math.nan))
    assert main(["campaign-report", str(out), "--json", str(tmp_path / "r.json")]) == 0
    printed = capsys.readouterr().out
    assert "\x1b" not in printed and "\x07" not in printed
    # the re-fly command of the worst case is quoted as one word per argument: pasted, it runs nothing else
    line = next(s for s in printed.splitlines() if "campaign-fly" in s)
    words = shlex.split(line[line.index("mrtrack"):])
    assert words[:3] == ["mrtrack", "campaign-fly", str(out)] and words[3:] == ["--case", "0; touch pwned[2J"]
    assert (out / "report" / "campaign_cdf.png").stat().st_size > 10_000
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["name"] == "$\\frac{1}{$ [2J]0;owned"


def _links(tmp_path: Path, out: Path) -> dict[str, Path]:
    """Victim files outside ``out`` and links to them planted in it."""
    victims = {}
    for name in ("campaign.json", "spec.toml"):
        v = tmp_path / f"victim-{name}"
        v.write_text("precious\n")
        (out / name).unlink()
        (out / name).symlink_to(v)
        victims[name] = v
    v = tmp_path / "victim.tmp"
    v.write_text("precious\n")
    (out / "results.parquet" / ".part-x.1.tmp").symlink_to(v)
    victims["tmp"] = v
    return victims


def test_a_resume_never_writes_or_deletes_through_a_link(tmp_path, capsys):
    out = folder(tmp_path)
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    victims = _links(tmp_path, out)
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    assert "is a symbolic link" in one_line(capsys)
    assert all(v.read_text() == "precious\n" for v in victims.values())


def test_a_linked_table_folder_is_refused(tmp_path, capsys):
    out = folder(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    (out / "results.parquet").rename(elsewhere)
    (out / "results.parquet").symlink_to(elsewhere)
    (elsewhere / ".keep.tmp").write_text("precious\n")
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    assert "results.parquet is a symbolic link" in one_line(capsys)
    assert (elsewhere / ".keep.tmp").read_text() == "precious\n"
    assert main(["campaign-report", str(out)]) == 2
    assert "is a symbolic link" in one_line(capsys)


def _expanding_table(out: Path, rows: int) -> int:
    """A part of ``rows`` identical rows written in row groups of 100,000 (constant columns compress
    to almost nothing); returns its size in bytes."""
    one = pq.read_table(first_part(out)).slice(0, 1)
    block = pa.concat_tables([pa.concat_tables([one] * 1000).combine_chunks()] * 100).combine_chunks()
    path = first_part(out)
    with pq.ParquetWriter(path, one.schema, compression="zstd") as w:
        for _ in range(rows // block.num_rows):
            w.write_table(block, row_group_size=block.num_rows)
    return path.stat().st_size


def test_a_table_that_expands_to_3M_rows_is_refused_at_once(tmp_path):
    out = folder(tmp_path)
    size = _expanding_table(out, 3_000_000)
    assert size < 2_000_000, size  # small on disk: the bound is on what it expands to
    rc, err, wall, rss_mb = measured(["campaign-report", str(out)], tmp_path)
    assert rc == 2, err
    err = err.strip()
    assert len(err.splitlines()) == 1 and f"3000000 rows; the limit is {MAX_ROWS}" in err, err
    assert wall < 60 and rss_mb < 1500, (wall, rss_mb)
    print(f"3M-row table ({size} bytes): refused in {wall:.1f} s, peak child RSS {rss_mb:.0f} MB")


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--position-period", "1e308"], "position_period = 1e+308 s is outside 0.02 to 10 s"),
    (["simulate", "--position-period", "199.62"], "the limit is 1 to 500 base ticks"),
    (["table1", "--position-period", "10.02"], "the limit is 1 to 500 base ticks"),
])
def test_design_sizes_past_the_tick_table_are_refused_before_any_design(tmp_path, monkeypatch, capsys, argv, words):
    monkeypatch.setenv("MRTRACK_CACHE", str(tmp_path / "cache"))
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert words in one_line(capsys)
    assert time.perf_counter() - t0 < 2.0
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())


def test_a_spec_of_10000_ticks_per_gps_period_is_refused_at_once(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC + "[design]\nbase_period = 0.005\nposition_period = 50.0\n")
    t0 = time.perf_counter()
    assert main(["campaign", str(spec), "--out", str(tmp_path / "out")]) == 2
    assert "design.position_period = 50.0 must be a number in [0.005, 2.5] s" in one_line(capsys)
    assert time.perf_counter() - t0 < 2.0 and not (tmp_path / "out").exists()


def _deep(n: int = 5000) -> str:
    return "x = " + "[" * n + "]" * n + "\n"


@pytest.mark.parametrize("argv", [
    ["simulate", "--mission", "{f}"],
    ["simulate", "--weights", "{f}"],
    ["calibrate", "--target", "{f}"],
    ["campaign", "{f}", "--out", "{out}"],
])
def test_deeply_nested_toml_is_refused_by_name(tmp_path, capsys, argv):
    f = tmp_path / "deep.toml"
    f.write_text(_deep())
    assert main([a.format(f=f, out=tmp_path / "out") for a in argv]) == 2
    assert "nested deeper than the limit of 8" in one_line(capsys)


def test_a_huge_relative_model_error_is_a_formatted_number(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MRTRACK_CACHE", str(tmp_path / "cache"))
    assert main(["simulate", "--model-error", "mass=+1e308%"]) == 2
    err = one_line(capsys)
    assert "mass +1e+308% is beyond the +-50% accepted" in err and len(err) < 200
