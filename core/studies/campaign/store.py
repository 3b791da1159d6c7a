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

A results folder is untrusted input (it may come from another machine): it is refused, with a
one-line InputError, when an entry is a symbolic link (:func:`refuse_symlinks`, checked before a
resume writes or deletes anything; records are opened with ``O_NOFOLLOW``), when a part is not
Parquet or holds a foreign schema or mistyped columns, or when the parts' footers count more
than :data:`MAX_ROWS` rows (refused before decoding).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from core.errors import InputError
from core.studies.campaign.spec import MAX_CASES, MAX_SPEC_BYTES, METRICS, REQUIRED_METRICS, CampaignSpec
from core.toml_input import parse_toml

__all__ = ["SCHEMA", "schema_for", "ResultStore", "read_results", "read_record", "refuse_symlinks", "TABLE", "MAX_ROWS"]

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


#: the most rows a results table may hold: a spec has at most MAX_CASES cases, one row each
MAX_ROWS = MAX_CASES
MAX_RECORD_BYTES = MAX_SPEC_BYTES  # spec.toml and campaign.json in a results folder
FOLDER_ENTRIES = ("spec.toml", "campaign.json", TABLE)


def _canonical(text: str, what: str) -> str:
    return json.dumps(parse_toml(text, what, MAX_RECORD_BYTES), sort_keys=True, default=str)


def refuse_symlinks(out_dir: str | Path) -> None:
    """InputError when a results folder's own entries (spec.toml, campaign.json, results.parquet and
    its part files) include a symbolic link: a link there could redirect a write or a deletion
    outside the folder. Nothing is written or deleted before this check."""
    d = Path(out_dir)
    entries = [d / name for name in FOLDER_ENTRIES]
    table = d / TABLE
    if table.is_dir() and not table.is_symlink():
        entries += list(table.iterdir())
    for e in entries:
        if e.is_symlink():
            raise InputError(f"{d}: {e.relative_to(d)} is a symbolic link; a results folder holds none "
                             "(refused before anything was written or deleted)")


def write_text_nofollow(path: Path, text: str) -> None:
    """``text`` written whole to ``path``: to a new hidden file opened with O_EXCL | O_NOFOLLOW, then
    renamed over ``path`` (a rename replaces a link instead of writing through it)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def read_record(path: Path, max_bytes: int = MAX_RECORD_BYTES) -> str:
    """A small text record of a results folder, opened without following a link."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror or exc}; a symbolic link is refused)") from None
    with os.fdopen(fd, "rb") as f:
        raw = f.read(max_bytes + 1)
    if len(raw) > max_bytes:
        raise InputError(f"{path}: over the limit of {max_bytes} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text") from None


class ResultStore:
    """The results folder of one campaign (module docstring)."""

    def __init__(self, out_dir: str | Path, metrics=METRICS):
        self.dir = Path(out_dir)
        self.table = self.dir / TABLE
        self.schema = schema_for(metrics)

    def check(self, spec: CampaignSpec) -> None:
        """Refuse, before anything is written, a folder holding a symbolic link or another campaign."""
        refuse_symlinks(self.dir)
        old = self.dir / "spec.toml"
        if old.exists():
            previous = _canonical(read_record(old), f"--out {self.dir}: its spec.toml")
            if previous != _canonical(spec.text, "the spec"):
                raise InputError(f"--out {self.dir} holds the results of another spec ({old}): resuming needs the "
                                 "same spec; give another --out folder")

    def prepare(self, spec: CampaignSpec, n_cases: int) -> None:
        """:meth:`check`, then create the folders, record the spec, and remove unfinished writes of an
        interrupted run."""
        self.check(spec)
        self.table.mkdir(parents=True, exist_ok=True)
        write_text_nofollow(self.dir / "spec.toml", spec.text)
        write_text_nofollow(self.dir / "campaign.json", json.dumps(
            {"name": spec.name, "spec_dir": spec.base_dir, "cases": n_cases}, indent=2) + "\n")
        for p in self.table.glob(".*.tmp"):
            if p.is_file() and not p.is_symlink():
                p.unlink(missing_ok=True)

    def parts(self) -> list[Path]:
        return sorted(self.table.glob("part-*.parquet")) if self.table.is_dir() else []

    def written_ids(self) -> set[str]:
        """The case ids already in the table."""
        return set(read_results(self.dir, columns=["case_id"]).column("case_id").to_pylist())

    def write(self, rows: list[dict]) -> Path:
        """One batch's rows as a part file, atomically."""
        table = pa.Table.from_pylist(rows, schema=self.schema)  # the metrics not kept are dropped
        name = hashlib.sha256("".join(sorted(r["case_id"] for r in rows)).encode()).hexdigest()[:20]
        final = self.table / f"part-{name}.parquet"
        tmp = self.table / f".part-{name}.{os.getpid()}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        return final


def _check_part(path: Path) -> tuple[pq.ParquetFile, int]:
    """A part file opened and its schema checked against SCHEMA: every column but the optional
    metrics present with SCHEMA's type, no foreign column. Returns the file and its row count."""
    try:
        f = pq.ParquetFile(path)
        schema = f.schema_arrow
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: not a Parquet file ({str(exc).splitlines()[0][:120]})") from None
    for field in schema:
        want = SCHEMA.field(field.name) if field.name in SCHEMA.names else None
        if want is None:
            raise InputError(f"{path}: column {field.name[:60]!r} is not a campaign column (a foreign table?)")
        if field.type != want.type:
            raise InputError(f"{path}: column {field.name} is {field.type}, not {want.type}")
    optional = set(METRICS) - set(REQUIRED_METRICS)
    missing = [n for n in SCHEMA.names if n not in schema.names and n not in optional]
    if missing:
        raise InputError(f"{path}: lacks the column{'s' if len(missing) > 1 else ''} {', '.join(missing[:5])}")
    return f, f.metadata.num_rows


def read_results(out_dir: str | Path, columns: list[str] | None = None, max_rows: int = MAX_ROWS) -> pa.Table:
    """The union of DIR/results.parquet's part files (an empty table with the full schema when none),
    or only ``columns`` of it. Hostile folders are one-line InputErrors, checked before any part is
    decoded: a symbolic link, a part that is not Parquet or has a foreign schema, or more than
    ``max_rows`` rows in all (counted from the parts' footers, then checked again after decoding)."""
    store = ResultStore(out_dir)
    if not store.table.is_dir():
        raise InputError(f"{out_dir}: no {TABLE} folder here (run mrtrack campaign SPEC --out {out_dir} first)")
    refuse_symlinks(out_dir)
    opened = [_check_part(p) for p in store.parts()]
    total = sum(n for _f, n in opened)
    if total > max_rows:
        raise InputError(f"{store.table}: {total} rows; the limit is {max_rows} (a campaign has at most {MAX_CASES} "
                         "cases); refused before reading")
    if not opened:
        return SCHEMA.empty_table() if columns is None else SCHEMA.empty_table().select(columns)
    names = set.intersection(*(set(f.schema_arrow.names) for f, _n in opened))
    cols = [c for c in SCHEMA.names if c in names] if columns is None else columns
    try:
        tables = [f.read(columns=cols) for f, _n in opened]
        table = pa.concat_tables(tables)
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{store.table}: a part cannot be decoded ({str(exc).splitlines()[0][:120]})") from None
    if table.num_rows > max_rows:
        raise InputError(f"{store.table}: {table.num_rows} rows; the limit is {max_rows}")
    return table
