"""Flying a campaign on Dask (dask.distributed): designs once, flights in batches, rows as they finish.

Graph: one task per distinct design (core.rotorcraft.design.design_family: the worker's disk
cache first), and one task per batch of at most ``batch`` cases of one (mission, design),
which depends on its design's task: Dask ships a design to each worker once and keeps it
there while batches need it. A batch flies its cases through core.flight.simulate.simulate_many
(the reference and the controller prepared once per batch) and returns one row per case
(:data:`core.studies.campaign.store.SCHEMA`); a case that raises is a row with status "failed" and
its message, and so is every case of a design that cannot be made (core.errors.MRTrackError
from the design task). Only the client writes (core.studies.campaign.store): the workers may be on other
machines with no view of the results folder.

Faults: a worker that dies loses the batches it held; the scheduler re-runs them on another
worker (Dask's ``distributed.scheduler.allowed-failures``, 3 by default); a batch that still
cannot finish is left unwritten and counted as lost, so a re-run flies it. Ctrl-C cancels the
outstanding batches; every part written stays valid (atomic renames).

Data between the client and the workers travels as Dask pickles it: a cluster is a trusted
set of processes of one user (never expose a scheduler port to others; see README).
"""

from __future__ import annotations

import hashlib
import math
import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

from core.errors import MRTrackError
from core.fleet.registry import input_max, vehicle_of
from core.flight.metrics import flight_metrics
from core.flight.mission import Mission
from core.flight.simulate import SimResult, SimSettings, simulate_many
from core.rotorcraft.design import DesignConfig, DesignFamily
from core.rotorcraft.sensors import MEASURED
from core.studies.campaign.spec import CampaignSpec, Case
from core.studies.campaign.store import ResultStore, clip_text, writer_lock
from core.studies.suites import with_sensor_noise
from core.text import printable

__all__ = ["DEFAULT_BATCH", "CampaignSummary", "case_noise_std", "case_settings", "case_row", "fly_batch", "run_campaign",
           "local_cluster", "terminal_progress"]

#: cases per batch: ~1.2 s of flying on paper-ramp, so the per-task scheduling and the write of one
#: part file are spread over 100 flights (measured on 2000 flights, 1 worker: 1.4 % of a flight at 100,
#: 1.9 % at 50; benchmarks/results/campaign.quiet2000*); a killed worker loses at most one batch
DEFAULT_BATCH = 100
NAN = float("nan")


def case_noise_std(case: Case, design: DesignFamily) -> tuple[float, ...] | None:
    """The sensor noise of ``case``'s flight, one standard deviation per measured channel
    (core.rotorcraft.sensors.MEASURED): its design's suite's (DesignConfig.sensor_noise) with each of the
    case's sensor_noise levels set; None (SimSettings' default, the paper's levels, as before suites
    existed) for ``multi`` and ``single`` without a noise level."""
    if not case.sensor_noise and case.sensors in ("multi", "single"):
        return None
    suite = design.config.sensor_suite
    for name, std in case.sensor_noise:
        suite = with_sensor_noise(suite, name, std)
    return suite.noise_std(MEASURED)


def case_settings(case: Case, mission: Mission, design: DesignFamily) -> SimSettings:
    """The flight settings of ``case``: noise and seed (the noise levels of :func:`case_noise_std`), the
    inertial wind (horizontal, from wind_dir_deg, plus the turbulence), the model error applied to the
    design's parameters, the horizontal start offset (from offset_dir_deg) and the GPS outage."""
    params = design.trims[0].params
    err = vehicle_of(design.config).model_error(case.model_error)
    a, b = math.radians(case.wind_dir_deg), math.radians(case.offset_dir_deg)
    turb = case.turbulence.realize(mission.design_speed)
    wind = (case.wind_mps * math.cos(a), case.wind_mps * math.sin(a), 0.0) if case.wind_mps or turb else None
    settings = SimSettings(noise=case.noise, seed=case.seed, truth_params=err.apply(params) if err else None,
                           wind_inertial=wind, turbulence=turb,
                           start_offset=(case.start_offset_m * math.cos(b), case.start_offset_m * math.sin(b), 0.0),
                           gps_outage=(case.gps_outage_start_s, case.gps_outage_s) if case.gps_outage_s > 0 else None)
    levels = case_noise_std(case, design)
    return settings if levels is None else replace(settings, noise_std=levels)


def case_row(case: Case, run: SimResult | None, mission: Mission | None, u_max, wall: float, error: str = "") -> dict:
    """The table row of a flown (or failed, ``run`` and ``mission`` None) case; an error message cut to the error
    column's byte limit (core.studies.campaign.store.STRING_LIMITS)."""
    row = {"case_id": case.case_id, **case.params(), "status": "failed", "error": clip_text(error),
           "peak_p_E_m": NAN, "rms_p_E_m": NAN, "rms_psi_E_deg": NAN, "peak_actuator_pct": NAN,
           "failure_t_s": NAN, "settle_s": NAN, "wall_s": wall}
    if run is not None and mission is not None:
        row["status"] = run.status
        row["error"] = clip_text(str(run.meta.get("error", "")))
        if run.status != "failed" and len(run.t):
            m = flight_metrics(run, u_max, mission.duration)
            last = m.segments[-1].settle_s if m.segments else None
            row.update(peak_p_E_m=m.peak_p_E_m, rms_p_E_m=m.rms_p_E_m, rms_psi_E_deg=m.rms_psi_E_deg,
                       peak_actuator_pct=max(m.peak_actuator_pct),
                       failure_t_s=NAN if m.failure_t_s is None else m.failure_t_s,
                       settle_s=NAN if last is None else last)
    return row


def fly_batch(design: DesignFamily, mission: Mission, cases: Sequence[Case], threads: int = 1) -> list[dict]:
    """Fly ``cases`` (one mission, one design) and return their rows; never raises for a case."""
    t0 = time.perf_counter()
    u_max = input_max(design)
    settings, rows = [], {}
    for i, c in enumerate(cases):
        try:
            settings.append((i, case_settings(c, mission, design)))
        except Exception as exc:  # a model error the helicopter cannot take, say: this case fails alone
            rows[i] = case_row(c, None, mission, u_max, 0.0, f"{type(exc).__name__}: {exc}")
    try:
        runs = simulate_many(design, mission, [s for _, s in settings], workers=threads)
    except Exception as exc:  # the mission outside the design's range: every case of the batch
        wall = (time.perf_counter() - t0) / max(len(cases), 1)
        return [rows.get(i) or case_row(c, None, mission, u_max, wall, f"{type(exc).__name__}: {exc}")
                for i, c in enumerate(cases)]
    for (i, _), run in zip(settings, runs):
        t1 = time.perf_counter()
        row = case_row(cases[i], run, mission, u_max, 0.0)
        row["wall_s"] = run.simulate_s + (time.perf_counter() - t1)
        rows[i] = row
    return [rows[i] for i in range(len(cases))]


def _design_task(config: DesignConfig) -> DesignFamily:
    return vehicle_of(config).family(config, None)  # the helicopter's: design_family, its disk cache


@dataclass
class CampaignSummary:
    cases: int = 0
    skipped: int = 0  #: written by an earlier run
    written: int = 0
    failed: int = 0  #: rows whose status is not "ok"
    lost: int = 0  #: cases of batches that did not finish (re-run to fly them)
    seconds: float = 0.0
    interrupted: bool = False
    errors: list[str] = field(default_factory=list)

    @property
    def flights_per_s(self) -> float:
        return self.written / self.seconds if self.seconds > 0 else 0.0

    def to_dict(self) -> dict:
        return {"cases": self.cases, "skipped": self.skipped, "written": self.written, "failed": self.failed,
                "lost": self.lost, "seconds": self.seconds, "flights_per_s": self.flights_per_s,
                "interrupted": self.interrupted, "errors": self.errors[:20]}


def terminal_progress(name: str, stream=None) -> Callable[[CampaignSummary, int], None]:
    """A progress line: cases done of the total, failed, flights per second and the ETA (the spec's
    ``name`` without control characters: core.text.printable)."""
    t0 = time.perf_counter()
    name = printable(name, 30)
    stream = stream or sys.stderr  # the stderr of the moment (not of the import)

    def show(s: CampaignSummary, todo: int) -> None:
        el = time.perf_counter() - t0
        rate = s.written / el if el > 0 else 0.0
        left = todo - s.written - s.lost
        eta = left / rate if rate > 0 else float("inf")
        eta_txt = "--:--" if not math.isfinite(eta) else f"{int(eta // 60)}:{int(eta % 60):02d}"
        done = s.skipped + s.written
        n = int(30 * done / max(s.cases, 1))
        stream.write(f"\rcampaign {name} [{'#' * n}{'.' * (30 - n)}] {done}/{s.cases} done, {s.failed} failed, "
                     f"{rate:.1f} flights/s, ETA {eta_txt} ")
        if left <= 0:
            stream.write("\n")
        stream.flush()

    return show


def _batches(todo: list[Case], spec: CampaignSpec, missions: tuple[Mission, ...], batch: int):
    """(design config, mission, cases) groups of at most ``batch`` cases of one mission and design."""
    groups: dict[tuple, list[Case]] = defaultdict(list)
    configs: dict[tuple, DesignConfig] = {}
    for c in todo:
        k = (c.mission_index, *c.design_key)
        if k not in configs:
            configs[k] = spec.design_config(missions[c.mission_index], c)
        groups[k].append(c)
    for k, cases in groups.items():
        for i in range(0, len(cases), batch):
            yield configs[k], missions[k[0]], cases[i: i + batch]


def run_campaign(spec: CampaignSpec, out_dir, client, batch: int = DEFAULT_BATCH,
                 progress: Callable[[CampaignSummary, int], None] | None = None,
                 on_written: Callable[[int], None] | None = None) -> CampaignSummary:
    """Fly the cases of ``spec`` not yet in ``out_dir`` on the Dask ``client``; write each batch as it finishes.

    Returns the summary; on Ctrl-C (KeyboardInterrupt) the outstanding batches are cancelled and the
    summary says ``interrupted``. ``on_written(n)`` is called after each part file (tests use it).
    The folder's writer lock (core.studies.campaign.store.writer_lock) is held for the whole run:
    :class:`~core.studies.campaign.store.FolderBusy` when another campaign writes ``out_dir``."""
    with writer_lock(out_dir):
        return _run(spec, out_dir, client, batch, progress or (lambda s, n: None), on_written)


def _run(spec: CampaignSpec, out_dir, client, batch: int, say: Callable[[CampaignSummary, int], None],
         on_written: Callable[[int], None] | None) -> CampaignSummary:
    """:func:`run_campaign` under the folder's lock."""
    from distributed import as_completed

    t0 = time.perf_counter()
    missions = spec.mission_objects()
    cases = spec.cases(missions)
    store = ResultStore(out_dir, spec.metrics, spec.sensor_columns())
    store.prepare(spec, len(cases))
    done = store.written_ids()
    todo = [c for c in cases if c.case_id not in done]
    summary = CampaignSummary(cases=len(cases), skipped=len(cases) - len(todo))
    designs: dict[DesignConfig, object] = {}
    futures = {}
    for cfg, mission, group in _batches(todo, spec, missions, batch):
        if cfg not in designs:
            designs[cfg] = client.submit(_design_task, cfg, key=f"design-{cfg.key()}", retries=1)
        key = "batch-" + hashlib.sha256("".join(c.case_id for c in group).encode()).hexdigest()[:20]
        futures[client.submit(fly_batch, designs[cfg], mission, group, key=key, retries=1)] = group
    say(summary, len(todo))
    try:
        for fut in as_completed(list(futures)):
            group = futures.pop(fut)
            try:
                rows = fut.result()
            except MRTrackError as exc:  # its design failed (a synthesis condition, say): every case fails with it
                rows = [case_row(c, None, None, None, 0.0, f"{type(exc).__name__}: {exc}") for c in group]
            except Exception as exc:  # the batch could not finish (its workers died): unwritten, re-run flies it
                summary.lost += len(group)
                summary.errors.append(f"{type(exc).__name__}: {exc}"[:300])
                say(summary, len(todo))
                continue
            store.write(rows)
            summary.written += len(rows)
            summary.failed += sum(r["status"] != "ok" for r in rows)
            if on_written is not None:
                on_written(summary.written)
            say(summary, len(todo))
    except KeyboardInterrupt:
        summary.interrupted = True
        client.cancel(list(futures))
    finally:
        summary.seconds = time.perf_counter() - t0
    return summary


#: Dask settings for the local cluster: its background work while the flights run. By default an idle
#: worker spends 2.5 % of a core and the client with the scheduler 3 % (measured on this 2-core machine:
#: the statistical profiler samples every worker thread every 10 ms, the memory monitor polls every
#: 100 ms, the event-loop watchdog ticks every 20 ms); with these, 0.75 % and 1 %. Workers of a
#: cluster started by hand take the same settings from their Dask configuration (README).
LOCAL_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.tick.interval": "200ms",
}


def local_cluster(workers: int | None = None):
    """A LocalCluster of ``workers`` worker processes (default: one per core), one thread each, with
    :data:`LOCAL_CONFIG` (set in this process's Dask configuration, which the workers inherit)."""
    import logging
    import os

    import dask
    from distributed import LocalCluster

    dask.config.set(LOCAL_CONFIG)
    n = workers or os.cpu_count() or 1
    # everything on the loopback; the scheduler's HTTP endpoint on a free port (8787 may be taken by another cluster)
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address="127.0.0.1:0",
                        silence_logs=logging.ERROR)
