"""Campaign results on disk: ``DIR/results.parquet``, a Parquet dataset folder of part files.

Why part files: a Parquet file cannot be appended to, and rewriting one growing file after
every batch costs O(n^2) and is not crash-safe. Each finished batch is one file, written under
a hidden temporary name and renamed into place (``os.replace``, atomic on POSIX): at any instant,
a Ctrl-C, a kill or a full disk included, the folder holds complete part files only, and a
reader (:func:`read_results`; ``pyarrow.parquet.read_table("DIR/results.parquet")``, pandas,
DuckDB or Spark alike) sees their union as one table. Hidden files (``.``-prefixed, the
unfinished writes) are skipped by every Parquet reader and removed when a campaign resumes.
A part's name is the hash of its case ids, so a batch written twice (a retried task) replaces
itself instead of adding rows.

Also in DIR: ``spec.toml`` (the spec as given, so a re-run resumes only the same campaign, and
``mrtrack campaign-fly`` re-flies one case) and ``campaign.json`` (the spec's folder, for its
relative paths, and the case count).
"""

from __future__ import annotations

import hashlib
import json
import os
import tomllib
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from core.campaign.spec import METRICS, CampaignSpec
from core.errors import InputError

__all__ = ["SCHEMA", "schema_for", "ResultStore", "read_results", "TABLE"]

TABLE = "results.parquet"

#: one row per case: parameters, status, metrics, wall time (seconds)
SCHEMA = pa.schema([
    ("case_id", pa.string()), ("mission", pa.string()), ("weights", pa.string()), ("sensors", pa.string()),
    ("position_period", pa.float64()), ("base_period", pa.float64()), ("seed", pa.int64()), ("noise", pa.bool_()),
    ("wind_mps", pa.float64()), ("wind_dir_deg", pa.float64()), ("turbulence", pa.string()),
    ("model_error", pa.string()), ("start_offset_m", pa.float64()), ("offset_dir_deg", pa.float64()),
    ("gps_outage_start_s", pa.float64()), ("gps_outage_s", pa.float64()),
    ("status", pa.string()), ("error", pa.string()),
] + [(m, pa.float64()) for m in METRICS] + [("wall_s", pa.float64())])


def schema_for(metrics) -> pa.Schema:
    """SCHEMA with only the metrics a spec keeps (the required three always)."""
    drop = [m for m in METRICS if m not in metrics]
    return pa.schema([f for f in SCHEMA if f.name not in drop])


def _canonical(text: str) -> str:
    return json.dumps(tomllib.loads(text), sort_keys=True, default=str)


class ResultStore:
    """The results folder of one campaign (module docstring)."""

    def __init__(self, out_dir: str | Path, metrics=METRICS):
        self.dir = Path(out_dir)
        self.table = self.dir / TABLE
        self.schema = schema_for(metrics)

    def prepare(self, spec: CampaignSpec, n_cases: int) -> None:
        """Create the folders, refuse a folder holding another campaign, record the spec, and remove
        unfinished writes of an interrupted run."""
        self.table.mkdir(parents=True, exist_ok=True)
        old = self.dir / "spec.toml"
        if old.exists() and _canonical(old.read_text()) != _canonical(spec.text):
            raise InputError(f"--out {self.dir} holds the results of another spec ({old}): resuming needs the same "
                             "spec; give another --out folder")
        old.write_text(spec.text)
        (self.dir / "campaign.json").write_text(json.dumps({"name": spec.name, "spec_dir": spec.base_dir,
                                                            "cases": n_cases}, indent=2) + "\n")
        for p in self.table.glob(".*.tmp"):
            p.unlink(missing_ok=True)

    def parts(self) -> list[Path]:
        return sorted(self.table.glob("part-*.parquet")) if self.table.is_dir() else []

    def written_ids(self) -> set[str]:
        """The case ids already in the table."""
        ids: set[str] = set()
        for p in self.parts():
            ids.update(pq.read_table(p, columns=["case_id"]).column("case_id").to_pylist())
        return ids

    def write(self, rows: list[dict]) -> Path:
        """One batch's rows as a part file, atomically."""
        table = pa.Table.from_pylist(rows, schema=self.schema)  # the metrics not kept are dropped
        name = hashlib.sha256("".join(sorted(r["case_id"] for r in rows)).encode()).hexdigest()[:20]
        final = self.table / f"part-{name}.parquet"
        tmp = self.table / f".part-{name}.{os.getpid()}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        return final


def read_results(out_dir: str | Path) -> pa.Table:
    """The union of DIR/results.parquet's part files (an empty table with the full schema when none)."""
    store = ResultStore(out_dir)
    if not store.table.is_dir():
        raise InputError(f"{out_dir}: no {TABLE} folder here (run mrtrack campaign SPEC --out {out_dir} first)")
    parts = store.parts()
    if not parts:
        return SCHEMA.empty_table()
    return pa.concat_tables([pq.read_table(p) for p in parts])
