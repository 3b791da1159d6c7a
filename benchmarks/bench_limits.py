"""Benchmark: the resource limits of core.limits and core.studies.campaign.store at their edges.

- campaign-report on the largest table accepted (core.studies.campaign.store.MAX_ROWS rows: distinct case
  ids, random peaks, 4 wind levels x 2 model errors, 5 % not ok), and on a 3,000,000-row table of
  a few hundred kB (refused from the footers): wall seconds and the command's peak RSS, each as
  its own process (os.wait4);
- the largest design the tick table accepts (core.limits.SAMPLING: the default alpha grid at the
  most ticks per GPS period; ``--design``): seconds and peak RSS of ``mrtrack simulate`` at that
  period, cold cache.

Usage: python3 benchmarks/bench_limits.py [--design] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from core.limits import SAMPLING
from core.studies.campaign.spec import spec_from_toml
from core.studies.campaign.store import MAX_ROWS, SCHEMA, ResultStore

SPEC = 'name = "bench"\nmissions = ["paper-ramp"]\n[factors]\nseeds = 2\n'
TEXT = {"mission": "paper-ramp", "weights": "default", "sensors": "multi", "turbulence": "none"}


def measured(argv: list[str], env=None) -> dict:
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "app.cli", *argv], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, env=env)
    _pid, status, usage = os.wait4(proc.pid, 0)
    err = proc.stderr.read().decode().strip()
    return {"exit": os.waitstatus_to_exitcode(status), "seconds": round(time.perf_counter() - t0, 2),
            "peak_rss_mb": round(usage.ru_maxrss / 1024), "stderr": err[-300:]}


def table_folder(root: Path, rows: int, varied: bool) -> Path:
    out = root / f"out-{rows}"
    spec = spec_from_toml(SPEC)
    ResultStore(out).prepare(spec, spec.count())
    rng = np.random.default_rng(0)
    block = 100_000
    schema = SCHEMA
    with pq.ParquetWriter(out / "results.parquet" / "part-bench.parquet", schema, compression="zstd") as w:
        for start in range(0, rows, block):
            n = min(block, rows - start)
            cols = {}
            for f in schema:
                if f.name == "case_id":
                    cols[f.name] = pa.array([f"{start + i:016x}" for i in range(n)]) if varied else pa.array(["0" * 16] * n)
                elif f.name == "status":
                    cols[f.name] = pa.array(np.where(rng.uniform(size=n) < 0.05, "diverged", "ok")) if varied \
                        else pa.array(["ok"] * n)
                elif f.name == "wind_mps":
                    cols[f.name] = pa.array(rng.integers(0, 4, n).astype(float) if varied else np.zeros(n))
                elif f.name == "model_error":
                    cols[f.name] = pa.array(np.where(rng.uniform(size=n) < 0.5, "", "mass=+10%") if varied else [""] * n)
                elif pa.types.is_floating(f.type):
                    cols[f.name] = pa.array(rng.uniform(0.05, 2.0, n) if varied else np.full(n, 0.1))
                elif pa.types.is_integer(f.type):
                    cols[f.name] = pa.array(np.arange(start, start + n) % 100)
                elif pa.types.is_boolean(f.type):
                    cols[f.name] = pa.array(np.ones(n, dtype=bool))
                else:
                    cols[f.name] = pa.array([TEXT.get(f.name, "")] * n, type=pa.string())
            w.write_table(pa.table(cols, schema=schema))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--design", action="store_true", help="also time the largest accepted design")
    ap.add_argument("--json", default="benchmarks/results/limits.json")
    args = ap.parse_args()
    result = {"machine": platform.platform(), "cpus": os.cpu_count(), "max_rows": MAX_ROWS, "sampling": SAMPLING}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        big = table_folder(root, MAX_ROWS, varied=True)
        result["report_max_rows"] = measured(["campaign-report", str(big)])
        bomb = table_folder(root, 3_000_000, varied=False)
        size = sum(p.stat().st_size for p in (bomb / "results.parquet").iterdir())
        result["report_3M_rows"] = measured(["campaign-report", str(bomb)]) | {"file_bytes": size}
        if args.design:
            ticks = SAMPLING["position_ticks"][1]
            env = dict(os.environ, MRTRACK_CACHE=str(root / "cache"))
            result["design_max_ticks"] = measured(["simulate", "--position-period", f"{ticks * 0.02:g}"], env) | {
                "ticks_per_period": ticks}
    print(json.dumps(result, indent=2))
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
