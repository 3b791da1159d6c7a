"""Campaign commands: ``campaign`` (fly a spec on Dask), ``campaign-report`` (summarize a results folder),
``campaign-fly`` (re-fly one case alone)."""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from app.cli.common import check_json, check_output_dir, check_run_output, write_json
from core.errors import InputError
from core.text import printable

_SCHEDULER = re.compile(r"^(tcp|tls|inproc|ucx)://[A-Za-z0-9._\-\[\]:]+:\d{1,5}$")
MAX_WORKERS = 256


def run_campaign(args: argparse.Namespace) -> int:
    """Fly every case of SPEC not yet in --out, on a LocalCluster or on --scheduler; the folder's writer
    lock held from its checks to the end (a second campaign on it is refused before any cluster starts)."""
    from core.studies.campaign.execute import DEFAULT_BATCH
    from core.studies.campaign.spec import load_spec
    from core.studies.campaign.store import ResultStore, writer_lock

    spec = load_spec(args.spec)
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InputError(f"--workers {args.workers} is outside [1, {MAX_WORKERS}]")
    if args.workers is not None and args.scheduler:
        raise InputError("--workers and --scheduler exclude each other: the cluster behind --scheduler has its own workers")
    if args.scheduler and not _SCHEDULER.match(args.scheduler):
        raise InputError(f"--scheduler {printable(args.scheduler, 80)!r} must be an address like tcp://HOST:8786")
    batch = DEFAULT_BATCH if args.batch is None else args.batch
    if not 1 <= batch <= 10_000:
        raise InputError(f"--batch {batch} is outside [1, 10000]")
    check_output_dir("--out", args.out)
    check_json(args)
    with writer_lock(args.out):
        ResultStore(args.out, spec.metrics).check(spec)  # a link, another campaign, a hostile table: before any start
        return _fly(args, spec, batch)


def _fly(args: argparse.Namespace, spec, batch: int) -> int:
    """The cluster started (or reached), the campaign run, its summary printed (spec text made printable)."""
    from distributed import Client

    from core.studies.campaign.execute import local_cluster, run_campaign, terminal_progress

    name, out = printable(spec.name), printable(args.out, 300)
    print(f"campaign {name}: {spec.count()} cases -> {out}/results.parquet", file=sys.stderr)
    if args.scheduler:
        try:
            client = Client(args.scheduler, timeout="10s")
        except OSError as exc:
            raise InputError(f"--scheduler {args.scheduler}: cannot connect ({printable(exc, 200)})") from None
        cluster = None
    else:
        cluster = local_cluster(args.workers)
        client = Client(cluster)
    try:
        summary = run_campaign(spec, args.out, client, batch=batch, progress=terminal_progress(spec.name))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    s = summary.to_dict()
    print(f"campaign {name}: {s['written']} cases flown ({s['failed']} not ok), {s['skipped']} already written, "
          f"{s['lost']} lost; {s['seconds']:.1f} s, {s['flights_per_s']:.1f} flights/s")
    for e in s["errors"][:3]:
        print(f"  lost batch: {printable(e, 300)}")
    write_json(args.json, s)
    if summary.interrupted:
        print(f"interrupted: the written cases stay in {out}; run the same command again to resume", file=sys.stderr)
        return 130
    return 1 if summary.lost else 0


def run_campaign_report(args: argparse.Namespace) -> int:
    """Success rates, CDFs, worst cases and main effects of a campaign folder (PNG, PDF, JSON)."""
    from core.studies.campaign.report import campaign_report

    out = args.report_dir or f"{args.dir.rstrip('/')}/report"
    if args.report_dir is None and Path(out).is_symlink():  # the default report folder lies in the results folder
        raise InputError(f"{out} is a symbolic link; give --report-dir to write the report elsewhere")
    check_output_dir("--report-dir", out)
    check_json(args)
    payload = campaign_report(args.dir, out)
    n = payload["rows"]
    print(f"campaign {payload['name']}: {n} of {payload['cases']} cases in the table; "  # text made printable in core
          f"{payload['status_counts'].get('ok', 0)} ok ({payload['success_rate']:.1%})")
    for factor, levels in payload["success_by_level"].items():
        print(f"  {factor}: " + ", ".join(f"{lv['level'] if lv['level'] != '' else '(none)'} {lv['rate']:.0%} of {lv['n']}"
                                          for lv in levels))
    print("worst cases:")
    for w in payload["worst"]:
        peak = "nan" if w["peak_p_E_m"] is None else f"{w['peak_p_E_m']:.3g}"
        factors = ", ".join(f"{k} {'(none)' if v == '' else v}" for k, v in w["factors"].items())
        print(f"  {w['case_id']} {w['status']:<8} peak |p_E| {peak} m  ({factors})   {w['command']}")
    for f in payload["files"]:
        print(f"wrote {f}")
    write_json(args.json, _finite(payload))
    return 0


def run_campaign_fly(args: argparse.Namespace) -> int:
    """Re-fly one case of a campaign folder alone, and set its metrics against the table's row."""
    from core.studies.campaign.refly import refly

    if not re.fullmatch(r"[0-9a-f]{16}", args.case or ""):
        raise InputError(f"--case {str(args.case)[:40]!r} must be a case id (16 hex digits, the table's case_id)")
    check_json(args)
    stem = check_run_output(args.out)
    result = refly(args.dir, args.case)
    row, stored = result["row"], result["stored"]
    if stem is not None:
        npz, js = result["run"].save(stem)
        print(f"wrote {npz} and {js}")
    print(f"case {args.case} ({printable(result['describe'], 400)}): status {printable(row['status'])}"
          + (f", error {printable(row['error'], 400)}" if row["error"] else ""))
    for k in ("peak_p_E_m", "rms_p_E_m", "rms_psi_E_deg"):
        v, s = row[k], (stored or {}).get(k)
        same = "" if s is None else (" (as in the table)" if _same(v, s) else f" (the table has {s:.6g})")
        print(f"  {k} {v:.6g}{same}")
    payload = {"case_id": args.case, "row": row, "table_row": stored,
               "matches_table": None if stored is None else all(_same(row[k], stored[k]) for k in
                                                                ("peak_p_E_m", "rms_p_E_m", "rms_psi_E_deg"))}
    write_json(args.json, _finite(payload))
    return 0 if row["status"] == "ok" else 1


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is b
    if math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def _finite(obj):
    """NaN and infinities as null: the JSON written is strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def register(sub) -> None:
    p = sub.add_parser("campaign", help="fly a Monte Carlo campaign (TOML spec) on Dask; resumes in --out")
    p.add_argument("spec", metavar="SPEC.toml")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (DIR/results.parquet); re-run to resume")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786", help="run on an existing Dask cluster")
    # the default is core.studies.campaign.execute.DEFAULT_BATCH (not imported here: it loads the simulator);
    # tests/app/cli/test_cli_reproduce.py checks that this text says the same
    p.add_argument("--batch", type=int, default=None, metavar="N", help="cases per task (default 100)")
    p.add_argument("--json", default=None, help="write the run's summary here")
    p.set_defaults(func=run_campaign)

    p = sub.add_parser("campaign-report", help="summarize a campaign folder: success rates, CDFs, worst cases, main effects")
    p.add_argument("dir", metavar="DIR")
    p.add_argument("--report-dir", default=None, metavar="DIR", help="where the PNG, PDF and JSON go (default DIR/report)")
    p.add_argument("--json", default=None, help="also write the report's JSON here")
    p.set_defaults(func=run_campaign_report)

    p = sub.add_parser("campaign-fly", help="re-fly one case of a campaign folder alone")
    p.add_argument("dir", metavar="DIR")
    p.add_argument("--case", required=True, metavar="ID", help="the case_id of the row")
    p.add_argument("--out", default=None, help="save the run as OUT.npz + OUT.json")
    p.add_argument("--json", default=None)
    p.set_defaults(func=run_campaign_fly)
