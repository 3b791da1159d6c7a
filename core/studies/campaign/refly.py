"""Re-flying one case of a campaign folder alone (``mrtrack campaign-fly DIR --case ID``).

The case is found by expanding the folder's own spec (DIR/spec.toml, relative paths against the
folder the spec came from, DIR/campaign.json), designed (the design cache) and flown by
core.flight.simulate.simulate with the settings the campaign used (core.studies.campaign.execute.case_settings):
the same arithmetic, so the row equals the table's to the last bit.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pyarrow.compute as pc

from core.errors import InputError, fmt
from core.fleet.registry import input_max, vehicle_of
from core.flight.simulate import simulate
from core.studies.campaign.execute import case_row, case_settings
from core.studies.campaign.spec import MAX_CASES, spec_from_toml
from core.studies.campaign.store import TABLE, read_record, read_results, refuse_symlinks

__all__ = ["refly", "folder_spec"]


def folder_spec(out_dir: str | Path):
    """The folder's spec and its record {"name", "spec_dir", "cases"}, each checked (a results
    folder is untrusted: core.studies.campaign.store)."""
    d = Path(out_dir)
    spec_path, info_path = d / "spec.toml", d / "campaign.json"
    refuse_symlinks(d)
    if not spec_path.is_file() or not info_path.is_file():
        raise InputError(f"{d}: not a campaign folder (no spec.toml and campaign.json; run mrtrack campaign first)")
    try:
        info = json.loads(read_record(info_path))
    except ValueError:
        raise InputError(f"{info_path}: not JSON") from None
    if not isinstance(info, dict) or not isinstance(info.get("spec_dir"), str):
        raise InputError(f"{info_path}: not a campaign record (no spec_dir)")
    cases = info.get("cases")
    if isinstance(cases, bool) or not isinstance(cases, int) or not 0 <= cases <= MAX_CASES:
        raise InputError(f"{info_path}: cases = {fmt(cases)} is not an integer in [0, {MAX_CASES}]")
    return spec_from_toml(read_record(spec_path), source=str(spec_path), base_dir=info["spec_dir"]), info


def refly(out_dir: str | Path, case_id: str) -> dict:
    """Fly case ``case_id`` of the folder: {"row": the new row, "stored": the table's row or None,
    "run": the SimResult, "describe": the case's parameters in one line}."""
    spec, _info = folder_spec(out_dir)
    stored = None  # the table checked (a hostile folder refused) before any design
    if (Path(out_dir) / TABLE).is_dir():
        table = read_results(out_dir)
        hit = table.filter(pc.equal(table["case_id"], case_id))
        stored = hit.to_pylist()[0] if hit.num_rows else None
    missions = spec.mission_objects()
    case = next((c for c in spec.cases(missions) if c.case_id == case_id), None)
    if case is None:
        raise InputError(f"case {case_id} is not a case of {out_dir}/spec.toml")
    mission = missions[case.mission_index]
    config = spec.design_config(mission, case)
    design = vehicle_of(config).family(config, None)
    t0 = time.perf_counter()
    error, run = "", None
    try:
        run = simulate(design, mission, case_settings(case, mission, design))
    except Exception as exc:  # as fly_batch records it
        error = f"{type(exc).__name__}: {exc}"
    row = case_row(case, run, mission, input_max(design), time.perf_counter() - t0, error)
    p = case.params()
    describe = ", ".join(f"{k} {v}" for k, v in p.items() if v not in ("", 0.0) or k in ("mission", "seed"))
    return {"row": row, "stored": stored, "run": run, "describe": describe}
