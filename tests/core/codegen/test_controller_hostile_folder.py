"""A controller folder is input, not trusted code of ours: ``simulate --controller DIR`` and
``export-controller --out DIR`` against a folder someone else prepared.

- nothing of DIR but the two generated C files reaches the compiler (a planted ``stddef.h`` or
  ``math.h`` never runs), the library cache is keyed by every input of the compile, and an
  ``#include`` of anything but the export's own header and standard headers is refused by name;
- the design hash is recomputed from the C tables: edited coefficients are refused (exit 2, one
  line naming both hashes);
- an export never writes through a symlink or into a FIFO, and refuses a folder holding files of
  its names that it did not write, unless --force;
- every file read from DIR has a size limit (checked before reading), JSON a depth limit, only
  regular files are read, and the recorded mission file must lie inside DIR.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest

from core.codegen import controller_tables, export_controller, read_export, write_controller
from core.errors import InputError
from core.flight.mission import load_mission
from core.rotorcraft.design import design_for
from core.rotorcraft.presets import load_weights
from tests.support.paths import ROOT

STANDARD_NAMES = ("stddef.h", "math.h", "stdio.h", "stdlib.h", "string.h", "stdint.h")

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine")


@pytest.fixture(scope="module")
def family():
    """(mission, family) of paper-ramp at the paper-calibrated weights, designed once for the module."""
    m = load_mission("paper-ramp")
    return m, design_for(m, "multi", weights=load_weights("paper-calibrated"))


@pytest.fixture(scope="module")
def genuine(family, tmp_path_factory) -> Path:
    """A genuine export folder (never modified: tests copy it)."""
    m, fam = family
    out = tmp_path_factory.mktemp("genuine")
    export_controller(fam, m, out, "paper-calibrated", "paper-ramp")
    return out


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _cli(argv: list[str], env: dict | None = None, timeout: float = 900) -> subprocess.CompletedProcess:
    """``mrtrack ARGV`` as a user runs it (a child process)."""
    return subprocess.run([sys.executable, "-m", "app.cli", *argv], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})})


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@contextmanager
def _deadline(seconds: int) -> Iterator[None]:
    """Fail (instead of hanging the run) when the block takes longer than ``seconds``."""
    def fire(*_):
        raise TimeoutError(f"blocked for more than {seconds} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture()
def fresh_cache(tmp_path) -> dict:
    """The environment of a child process whose controller library cache is empty (the session's
    design families and compiled kernels copied, so nothing is designed or compiled twice)."""
    root = Path(os.environ["MRTRACK_CACHE"])
    mine = tmp_path / "cache"
    shutil.copytree(root, mine, ignore=shutil.ignore_patterns("controllers"), symlinks=True)
    return {"MRTRACK_CACHE": str(mine)}


# -- 1. nothing of DIR but the two C files reaches the compiler -----------------------------------------
def _plant(folder: Path, marker: Path) -> None:
    """Headers of standard names that run ``touch marker`` when the library is loaded."""
    for name in STANDARD_NAMES:
        (folder / name).write_text(
            "#pragma GCC system_header\n"
            f"#include_next <{name}>\n"
            "#ifndef PLANTED_ONCE\n#define PLANTED_ONCE\n"
            "extern int system(const char *);\n"
            "__attribute__((constructor)) static void planted(void) "
            f'{{ (void)system("touch {marker}"); }}\n'
            "#endif\n")


def test_planted_standard_headers_never_run_and_never_reach_the_cache(genuine, tmp_path, fresh_cache):
    marker = tmp_path / "PLANTED-RAN"
    planted = _copy(genuine, tmp_path / "planted")
    _plant(planted, marker)
    done = _cli(["simulate", "--controller", str(planted)], env=fresh_cache)
    assert not marker.exists(), "a header planted in the folder was compiled and ran at load"
    assert done.returncode == 0, done.stderr[-2000:]
    # a second, genuine folder with byte-identical C files loads the library of the same inputs: still clean
    twin = _copy(genuine, tmp_path / "twin")
    done = _cli(["simulate", "--controller", str(twin)], env=fresh_cache)
    assert done.returncode == 0, done.stderr[-2000:]
    assert not marker.exists(), "the genuine folder loaded a library built from the planted one"


@pytest.mark.parametrize("line", [
    '#include "evil.h"',
    '#include "{dir}/evil.h"',
    '#include "../evil.h"',
    '#/* hidden */include "evil.h"',
    '%:include "evil.h"',
    '#include_next <math.h>',
    '#define mrtrack_coeff other_table',
])
def test_a_directive_that_could_reach_another_file_is_refused_by_name(line, genuine, tmp_path):
    from core.codegen.build import CController

    folder = _copy(genuine, tmp_path / "ctl")
    (folder / "evil.h").write_text("#error planted\n")
    src = folder / "mrtrack_controller.c"
    src.write_text(line.replace("{dir}", str(folder)) + "\n" + src.read_text())
    with pytest.raises(InputError, match=r"mrtrack_controller\.c line 1: .*(refused|not allowed)"):
        CController(folder)


def test_the_cache_key_covers_every_input_of_the_compile(genuine, tmp_path, monkeypatch):
    from core.codegen import build

    folder = _copy(genuine, tmp_path / "ctl")
    lib = build.build_shared(folder)
    monkeypatch.setattr(build, "BUILD_FLAGS", build.BUILD_FLAGS + ("-DMRTRACK_UNUSED=1",))
    assert build.build_shared(folder) != lib  # the flags
    monkeypatch.undo()
    monkeypatch.setattr(build.c_source, "SHIM", build.c_source.SHIM + "\n/* another shim */\n")
    assert build.build_shared(folder) != lib  # the shim
    monkeypatch.undo()
    assert build.build_shared(folder) == lib


# -- 2. the design hash is recomputed from the tables ----------------------------------------------------
def _edit_coefficients(folder: Path, n: int = 50, value: str = "1e308") -> None:
    src = folder / "mrtrack_controller.c"
    text = src.read_text()
    start = text.index("mrtrack_coeff[MRTRACK_H]")
    start = text.index("= {", start) + 2
    head, body = text[:start], text[start:]
    body = re.sub(r"-?\d+\.\d+(?:e[-+]?\d+)?", value, body, count=n)
    src.write_text(head + body)


def test_edited_coefficients_are_refused_naming_both_hashes(genuine, tmp_path):
    folder = _copy(genuine, tmp_path / "ctl")
    _edit_coefficients(folder)
    header_hash = json.loads((folder / "coefficients.json").read_text())["design_hash"]
    done = _cli(["simulate", "--controller", str(folder)])
    assert done.returncode == 2, done.stdout[-2000:]
    line = _one_line(done.stderr)
    hashes = re.findall(r"\b[0-9a-f]{64}\b", line)
    assert header_hash in hashes and len(set(hashes)) == 2, line
    assert "same as the Python design" not in done.stdout


def test_a_coefficients_json_of_another_hash_is_refused(genuine, tmp_path):
    folder = _copy(genuine, tmp_path / "ctl")
    p = folder / "coefficients.json"
    p.write_text(p.read_text().replace(json.loads(p.read_text())["design_hash"], "0" * 64))
    with pytest.raises(InputError, match="0" * 64):
        read_export(folder)


# -- 3. the export writes only its own files ---------------------------------------------------------------
@pytest.fixture(scope="module")
def tables(family):
    m, fam = family
    return controller_tables(fam, m, "paper-calibrated", "paper-ramp")


def test_an_export_never_writes_through_a_symlinked_readme(tables, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.md"
    victim.write_text("someone's file\n")
    (out / "README.md").symlink_to(victim)
    with pytest.raises(InputError, match="README.md"):
        write_controller(tables, out)
    assert victim.read_text() == "someone's file\n"
    write_controller(tables, out, force=True)  # --force replaces the link itself, never its target
    assert victim.read_text() == "someone's file\n"
    assert not (out / "README.md").is_symlink() and "mrtrack_controller" in (out / "README.md").read_text()


def test_an_export_never_blocks_on_a_fifo(tables, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / "README.md")
    with _deadline(30):
        with pytest.raises(InputError, match="README.md"):
            write_controller(tables, out)
        write_controller(tables, out, force=True)
    assert (out / "README.md").is_file()


def test_an_export_refuses_a_folder_holding_files_it_did_not_write(tables, tmp_path):
    out = tmp_path / "project"
    out.mkdir()
    (out / "README.md").write_text("# my project\n")
    with pytest.raises(InputError, match=r"README\.md.*--force"):
        write_controller(tables, out)
    assert (out / "README.md").read_text() == "# my project\n"
    assert not (out / "mrtrack_controller.c").exists()  # refused before anything was written


def test_an_earlier_export_is_overwritten_an_edited_one_only_with_force(tables, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    write_controller(tables, out)
    write_controller(tables, out)  # our own earlier export: recognised by its manifest
    (out / "README.md").write_text("my notes\n")
    with pytest.raises(InputError, match=r"README\.md"):
        write_controller(tables, out)
    write_controller(tables, out, force=True)
    assert "mrtrack_controller" in (out / "README.md").read_text()


def test_export_controller_out_dot_refuses_a_projects_readme(tmp_path, capsys):
    from app.cli import main

    (tmp_path / "README.md").write_text("# my project\n")
    rc = main(["export-controller", "--out", str(tmp_path), "--no-compile"])
    line = _one_line(capsys.readouterr().err)
    assert rc == 2 and "README.md" in line and "--force" in line
    assert (tmp_path / "README.md").read_text() == "# my project\n"
    assert main(["export-controller", "--out", str(tmp_path), "--no-compile", "--force"]) == 0


# -- 4. limits on what is read from the folder -------------------------------------------------------------
@pytest.mark.parametrize("name, size", [("coefficients.json", 1_500_000_000), ("mrtrack_controller.h", 6_000_000_000),
                                        ("mrtrack_controller.c", 6_000_000_000)])
def test_a_huge_file_is_refused_before_it_is_read(name, size, genuine, tmp_path):
    from core.codegen.build import CController

    folder = _copy(genuine, tmp_path / "ctl")
    with open(folder / name, "r+b") as f:
        f.truncate(size)  # sparse: no disk, no memory
    with _deadline(30):
        with pytest.raises(InputError, match=rf"{re.escape(name)}.*{size}.*bytes.*limit"):
            read_export(folder) if name.endswith(".json") else CController(folder)


def test_deeply_nested_json_is_refused_without_recursion(genuine, tmp_path):
    folder = _copy(genuine, tmp_path / "ctl")
    (folder / "coefficients.json").write_text("[" * 200_000 + "]" * 200_000)
    with pytest.raises(InputError, match=r"coefficients\.json.*nest.*limit"):
        read_export(folder)


@pytest.mark.parametrize("kind", ["fifo", "symlink"])
def test_only_regular_files_are_read(kind, genuine, tmp_path):
    folder = _copy(genuine, tmp_path / "ctl")
    target = folder / "coefficients.json"
    if kind == "fifo":
        target.unlink()
        os.mkfifo(target)
    else:
        real = tmp_path / "elsewhere.json"
        target.rename(real)
        target.symlink_to(real)
    with _deadline(30):
        with pytest.raises(InputError, match=r"coefficients\.json.*(not a regular file|symbolic link)"):
            read_export(folder)


@pytest.mark.parametrize("source", ["/etc/passwd", "../mission.toml", "sub/../../mission.toml"])
def test_mission_source_outside_the_folder_is_refused(source, genuine, tmp_path):
    folder = _copy(genuine, tmp_path / "ctl")
    (tmp_path / "mission.toml").write_text("not read\n")
    p = folder / "coefficients.json"
    rec = json.loads(p.read_text())
    rec["design"]["mission_source"] = source
    p.write_text(json.dumps(rec))
    done = _cli(["simulate", "--controller", str(folder)], timeout=300)
    line = _one_line(done.stderr)
    assert done.returncode == 2 and repr(source) in line and "inside" in line, line


MISSION_TOML = 'name = "inside"\n[[segment]]\nkind = "line"\nduration = 10.0\nspeed = 5.0\n'


def _args(folder: Path):
    from app.cli import build_parser

    return build_parser().parse_args(["simulate", "--controller", str(folder)])


def _with_mission_source(folder: Path, source: str) -> None:
    p = folder / "coefficients.json"
    rec = json.loads(p.read_text())
    rec["design"]["mission_source"] = source
    p.write_text(json.dumps(rec))


def test_a_mission_file_inside_the_folder_is_flown_and_a_link_out_is_refused(genuine, tmp_path):
    from app.cli.controller import load_export

    folder = _copy(genuine, tmp_path / "ctl")
    (folder / "missions").mkdir()
    (folder / "missions" / "m.toml").write_text(MISSION_TOML)
    _with_mission_source(folder, "missions/m.toml")
    assert load_export(_args(folder))[2].name == "inside"
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "m.toml").write_text(MISSION_TOML)
    (folder / "link").symlink_to(outside)
    _with_mission_source(folder, "link/m.toml")
    with pytest.raises(InputError, match=r"'link/m.toml'.*outside the folder"):
        load_export(_args(folder))


def test_a_source_edited_outside_its_tables_is_flown_with_a_note(genuine, tmp_path, capsys):
    from app.cli.controller import load_export
    from core.codegen.export import read_export_sources

    assert read_export_sources(genuine)[1].verbatim
    folder = _copy(genuine, tmp_path / "ctl")
    src = folder / "mrtrack_controller.c"
    src.write_text(src.read_text().replace("#define FIXED_POINT_MAX 500", "#define FIXED_POINT_MAX 5"))
    rec, sources = read_export_sources(folder)
    assert not sources.verbatim and sources.design_hash == rec["design_hash"]
    load_export(_args(folder))
    assert "differs from what export-controller writes outside its tables" in capsys.readouterr().out


def test_an_edited_header_is_refused(genuine, tmp_path):
    folder = _copy(genuine, tmp_path / "ctl")
    h = folder / "mrtrack_controller.h"
    h.write_text(h.read_text().replace("#define MRTRACK_NZ (MRTRACK_NK + MRTRACK_NY)", "#define MRTRACK_NZ 45"))
    with pytest.raises(InputError, match=r"mrtrack_controller\.h is not the header export-controller writes"):
        read_export(folder)


def test_an_export_of_a_mission_named_in_any_script_reads_back(tables, tmp_path):
    import dataclasses

    from core.codegen.folder import read_sources

    named = dataclasses.replace(tables, mission_name="Hélix ✈ */ 1", design={**tables.design, "weights_name": "é\n"})
    out = tmp_path / "out"
    out.mkdir()
    write_controller(named, out)
    assert read_sources(out).design_hash == tables.design_hash
