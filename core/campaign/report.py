"""The summary of a campaign folder (``mrtrack campaign-report DIR``).

- success rate (status "ok") per level of every factor the campaign varied;
- the empirical CDFs of the peak and the RMS |p_E| over the flights that ended "ok"
  (F(x) = i / n at the i-th smallest value), per sensor kind, with their quantiles;
- the worst ten cases: first those that did not end "ok" (failed, diverged, saturated),
  then the largest peak |p_E|; each with the command that re-flies it alone;
- the main effect of each factor: the mean peak and RMS |p_E| over the ok flights at each
  of its levels (the other factors averaged over, as the design is balanced: exact for a
  full factorial, approximate for Latin-hypercube samples, binned in quintiles when a
  factor has more than 8 distinct values).

Written to the report folder: campaign_cdf.{png,pdf}, campaign_effects.{png,pdf} and
campaign_report.json. Colours: core.style (multi-rate and single-rate flights).
Weak point: a level where no flight ended ok has no mean (drawn as a gap, null in JSON).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from core.campaign.refly import folder_spec
from core.campaign.store import read_results
from core.style import hex_color

__all__ = ["FACTOR_COLUMNS", "campaign_report", "MAX_BINNED_LEVELS"]

FACTOR_COLUMNS = ("mission", "weights", "sensors", "position_period", "wind_mps", "turbulence", "model_error",
                  "start_offset_m", "gps_outage_start_s", "gps_outage_s")
MAX_BINNED_LEVELS = 8
WORST = 10
ROLE = {"multi": "multirate", "single": "single"}


def _levels(values: np.ndarray) -> tuple[list, np.ndarray]:
    """The levels of a column and each row's level index (quintile bins for many numeric levels)."""
    distinct = sorted(set(values.tolist()), key=lambda v: (isinstance(v, str), v))
    if len(distinct) <= MAX_BINNED_LEVELS or isinstance(distinct[0], str):
        index = {v: i for i, v in enumerate(distinct)}
        return distinct, np.array([index[v] for v in values.tolist()])
    edges = np.quantile(values.astype(float), np.linspace(0, 1, 6))
    idx = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, 4)
    return [f"[{edges[i]:.3g}, {edges[i + 1]:.3g}]" for i in range(5)], idx


def _num(v):
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else v


def campaign_report(out_dir: str | Path, report_dir: str | Path) -> dict:
    """Write the report of ``out_dir`` to ``report_dir`` (module docstring); returns the JSON payload."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec, info = folder_spec(out_dir)
    table = read_results(out_dir)
    cols = {name: np.array(table.column(name).to_pylist(), dtype=object) for name in table.column_names}
    n = table.num_rows
    status = cols["status"].astype(str) if n else np.array([], dtype=str)
    ok = status == "ok"
    peak = np.array([np.nan if v is None else v for v in cols["peak_p_E_m"]], dtype=float) if n else np.zeros(0)
    rms = np.array([np.nan if v is None else v for v in cols["rms_p_E_m"]], dtype=float) if n else np.zeros(0)
    counts = {s: int(c) for s, c in zip(*np.unique(status, return_counts=True))} if n else {}

    success, effects = {}, {}
    for f in FACTOR_COLUMNS:
        if not n or len(set(cols[f].tolist())) < 2:
            continue
        levels, idx = _levels(cols[f])
        success[f], effects[f] = [], []
        for i, lv in enumerate(levels):
            sel = idx == i
            k = int(sel.sum())
            good = sel & ok
            success[f].append({"level": lv, "n": k, "ok": int(good.sum()), "rate": float(good.sum() / k) if k else 0.0})
            effects[f].append({"level": lv, "mean_peak_p_E_m": _num(float(peak[good].mean())) if good.any() else None,
                               "mean_rms_p_E_m": _num(float(rms[good].mean())) if good.any() else None})

    order = sorted(range(n), key=lambda i: (status[i] == "ok", -(peak[i] if math.isfinite(peak[i]) else math.inf)))
    worst = []
    for i in order[:WORST]:
        row = {k: _num(cols[k][i]) for k in table.column_names}
        row["command"] = f"mrtrack campaign-fly {out_dir} --case {row['case_id']}"
        worst.append(row)

    def quantiles(v):
        if not v.size:
            return None
        return {f"p{q}": float(np.quantile(v, q / 100)) for q in (50, 90, 95, 99)} | {"max": float(v.max()),
                                                                                     "mean": float(v.mean())}

    report = Path(report_dir)
    report.mkdir(parents=True, exist_ok=True)
    files = []
    sensors = sorted(set(cols["sensors"][ok].tolist())) if n else []

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, v, label in ((axes[0], peak, "peak |p_E| [m]"), (axes[1], rms, "RMS |p_E| [m]")):
        for s in sensors:
            x = np.sort(v[ok & (cols["sensors"] == s)])
            ax.step(x, np.arange(1, x.size + 1) / x.size, where="post", color=hex_color(ROLE[s]),
                    label=f"{s}-rate ({x.size} ok flights)")
        ax.set_xlabel(label)
        ax.set_ylabel("fraction of flights")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"campaign {spec.name}: CDFs over the flights that ended ok ({int(ok.sum())} of {n})")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        p = report / f"campaign_cdf.{ext}"
        fig.savefig(p, dpi=110)
        files.append(str(p))
    plt.close(fig)

    k = max(len(effects), 1)
    ncol = min(k, 3)
    nrow = math.ceil(k / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    for ax, (f, eff) in zip(axes.flat, effects.items()):
        x = np.arange(len(eff))
        for key, style, label in (("mean_peak_p_E_m", "-o", "mean peak |p_E|"), ("mean_rms_p_E_m", "--s", "mean RMS |p_E|")):
            y = [np.nan if e[key] is None else e[key] for e in eff]
            ax.plot(x, y, style, color=hex_color("multirate"), label=label)
        ax.set_xticks(x, [(str(e["level"]) or "(none)")[:26] for e in eff], rotation=20, fontsize=7)
        rates = ", ".join(f"{s['rate']:.0%}" for s in success[f])
        ax.set_title(f"{f}  (ok: {rates})", fontsize=8)
        ax.set_ylabel("m")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(effects):]:
        ax.axis("off")
    if effects:
        axes.flat[0].legend(fontsize=7)
    else:
        axes.flat[0].text(0.5, 0.5, "no factor varied", ha="center")
    fig.suptitle(f"campaign {spec.name}: main effects (ok flights)")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        p = report / f"campaign_effects.{ext}"
        fig.savefig(p, dpi=110)
        files.append(str(p))
    plt.close(fig)

    payload = {
        "name": spec.name, "cases": int(info.get("cases", n)), "rows": n, "status_counts": counts,
        "success_rate": float(ok.mean()) if n else 0.0,
        "success_by_level": success, "main_effects": effects,
        "peak_p_E_m": quantiles(peak[ok]), "rms_p_E_m": quantiles(rms[ok]),
        "cdf": {"peak_p_E_m": np.sort(peak[ok]).tolist(), "rms_p_E_m": np.sort(rms[ok]).tolist()},
        "worst": worst,
    }
    p = report / "campaign_report.json"
    files.append(str(p))
    payload["files"] = files
    p.write_text(json.dumps(payload, indent=2, default=str, allow_nan=False) + "\n")  # strict JSON: NaN is null
    return payload
