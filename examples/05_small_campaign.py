"""A small Monte Carlo campaign on Dask

Writes a 6-case campaign spec (paper-ramp, GPS every 0.4 s, 3 noise seeds x
winds of 0 and 2 m/s), flies it on a local Dask cluster of 2 worker processes,
and summarizes the Parquet results: the success rate and the worst case. Every
file goes to a temporary folder.
"""

import tempfile
from pathlib import Path

from distributed import Client

from core.studies.campaign import load_spec
from core.studies.campaign.execute import local_cluster, run_campaign
from core.studies.campaign.report import campaign_report
from core.studies.campaign.store import read_results

SPEC = """
name = "example-ramp"
missions = ["paper-ramp"]
[design]
position_period = [0.4]
[factors]
seeds = 3
wind_mps = [0.0, 2.0]
"""

# Dask starts its worker processes by re-importing this file: keep the work under the guard.
if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "spec.toml").write_text(SPEC)
        spec = load_spec(Path(tmp) / "spec.toml")
        print(f"campaign {spec.name}: {spec.count()} cases")
        with local_cluster(workers=2) as cluster, Client(cluster) as client:
            summary = run_campaign(spec, Path(tmp) / "out", client, batch=3)  # 2 batches, one per worker
        print(f"flown: {summary.written} cases, {summary.failed} not ok, {summary.lost} lost, "
              f"in {summary.seconds:.1f} s ({summary.flights_per_s:.1f} flights/s)")

        table = read_results(Path(tmp) / "out")
        for row in sorted(table.to_pylist(), key=lambda r: (r["wind_mps"], r["seed"])):
            wind = f"{row['wind_mps']:g} m/s at {row['wind_dir_deg']:.0f} deg" if row["wind_mps"] else "none"
            print(f"  seed {row['seed']}, wind {wind}: {row['status']}, "
                  f"peak |p_E| {row['peak_p_E_m']:.3f} m, RMS |p_E| {row['rms_p_E_m']:.3f} m")
        report = campaign_report(Path(tmp) / "out", Path(tmp) / "report")  # also writes PNG/PDF/JSON there
        worst = report["worst"][0]
        print(f"success rate: {report['success_rate']:.0%} of {report['rows']} flights")
        print(f"worst case: {worst['case_id']} (seed {worst['seed']}, wind {worst['wind_mps']:g} m/s), "
              f"peak |p_E| {worst['peak_p_E_m']:.3f} m")
        print(f"mean peak |p_E| over ok flights: {report['peak_p_E_m']['mean']:.3f} m")
