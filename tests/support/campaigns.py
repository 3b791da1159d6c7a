"""Campaign specs and results folders to test with: a minimal spec, a folder written as ``mrtrack campaign``
writes it (without flying), its part files, and a command measured as its own process."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

from core.studies.campaign.spec import spec_from_toml
from core.studies.campaign.store import ResultStore

MINIMAL = """name = "ramp-noise"
missions = ["paper-ramp"]          # built-in names or TOML paths
[design]
weights = "default"                # a preset name or a preset file
position_period = [0.4, 1.0]       # one design per value
[factors]
seeds = 20                         # seeds 0..19, noise on
wind_mps = [0.0, 2.0]              # constant wind magnitude; direction sampled per seed
model_error = ["", "mass=+10%"]    # the --model-error syntax
"""


SPEC = """name = "hostile"
missions = ["paper-ramp"]
[factors]
seeds = 4
wind_mps = [0.0, 2.0]
"""


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def folder(tmp_path: Path, spec_text: str = SPEC, edit=None) -> Path:
    """A campaign folder with one row per case (as ``mrtrack campaign`` writes it), without flying:
    ``edit(rows)`` may change the rows first."""
    out = tmp_path / "out"
    spec = spec_from_toml(spec_text)
    store = ResultStore(out)
    store.prepare(spec, spec.count())
    rows = [{"case_id": c.case_id, **c.params(), "status": "ok", "error": "", "peak_p_E_m": 0.1 + 0.01 * i,
             "rms_p_E_m": 0.05, "rms_psi_E_deg": 1.0, "peak_actuator_pct": 50.0, "failure_t_s": math.nan,
             "settle_s": math.nan, "wall_s": 0.01} for i, c in enumerate(spec.cases())]
    if edit:
        edit(rows)
    store.write(rows)
    return out


def first_part(out: Path) -> Path:
    return next((out / "results.parquet").glob("part-*.parquet"))


# The child reports its own peak: os.wait4's ru_maxrss would not do, since Linux carries the parent's
# resident size across fork and exec into the child's maximum (a test process grown to 2 GB made
# ``mrtrack --version`` read 2 GB). VmHWM belongs to the address space exec made, so it starts at zero.
_PEAK_PROBE = """
import atexit, os, resource, runpy, sys
def _peak():
    with open("/proc/self/status") as f:
        own = next(int(line.split()[1]) for line in f if line.startswith("VmHWM:"))
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    with open(os.environ["MRTRACK_TEST_PEAK_FILE"], "w") as out:
        out.write(str(max(own, kids)))
atexit.register(_peak)
sys.argv = ["mrtrack", *sys.argv[1:]]
runpy.run_module("app.cli", run_name="__main__", alter_sys=True)
"""


def measured(argv: list[str], tmp_path: Path) -> tuple[int, str, float, float]:
    """``mrtrack argv`` as its own process: exit status, stderr, wall seconds and peak resident memory
    [MB] of that process alone (its own VmHWM at exit, and any children it waited for)."""
    err_path, peak_path = tmp_path / "stderr.txt", tmp_path / "peak_kb.txt"
    env = {**os.environ, "MRTRACK_TEST_PEAK_FILE": str(peak_path)}
    t0 = time.perf_counter()
    with open(err_path, "wb") as err:
        proc = subprocess.run([sys.executable, "-c", _PEAK_PROBE, *argv], stdout=subprocess.DEVNULL, stderr=err,
                              env=env, check=False)
    wall = time.perf_counter() - t0
    return proc.returncode, err_path.read_text(), wall, int(peak_path.read_text()) / 1024
