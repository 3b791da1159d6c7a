"""The reproduction of the paper's results, computed and written as a document.

:func:`reproduction_numbers` computes every number the reproduction document
states: Table 1 for the shipped presets, the GPS-period sweep (noise-free and
with the paper's sensor noise), the noise rejection of each preset on both
paper missions, the auto-trim under a model error, the flights, the design
checks and the common Lyapunov certificate, and the same on the second vehicle
(core.report.reproduction_quadrotor). :func:`render` turns those
numbers into the Markdown document; :func:`write_reproduction` writes
``numbers.json``, ``README.md`` and the figures into a folder (``mrtrack
reproduce --out docs/reproduction``).

The document holds no number typed by hand: a test regenerates the numbers
and compares them with the committed ``numbers.json`` within stated
tolerances, and checks that the committed document is what :func:`render`
makes of them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from core.report.reproduction_quadrotor import quadrotor_numbers, render_quadrotor

__all__ = ["PRESETS", "MODEL_ERROR", "reproduction_numbers", "render", "write_reproduction"]

#: the shipped presets the document compares
PRESETS = ("default", "paper-calibrated", "paper-helix")
#: the model error of the auto-trim flight: a helicopter 10 % heavier, with other inertias, drag areas and c.g.
MODEL_ERROR = "mass=+10%,Ixx=-15%,Iyy=+15%,Izz=-10%,S_x=+30%,S_z=-20%,cg_z=+0.02"
#: noise seeds of the noise-rejection table (each figure is the worst over them)
NOISE_SEEDS = (0, 1, 2, 3, 4)
#: GPS periods of the short sweeps of the `default` preset [s]
DEFAULT_SWEEP_PERIODS = (0.02, 0.4, 2.0)
SWEEP_SEEDS = 3


def _table1() -> dict:
    from core.report.payloads import table1_payload
    from core.rotorcraft.design import DesignConfig
    from core.rotorcraft.presets import load_weights

    out = {}
    for name in ("default", "paper-calibrated"):
        t1 = table1_payload(DesignConfig(speed=1.0, weights=load_weights(name)))
        out[name] = {k: t1[k] for k in ("t_sp", "h2", "h2_normalized", "lti_h2", "ratio_last_first",
                                        "trend_max_relative_error")}
        out[name]["lti_relative_difference"] = abs(t1["h2"][0] - t1["lti_h2"]) / t1["lti_h2"]
    out["paper"] = {"h2": t1["paper_h2"], "h2_normalized": t1["paper_normalized"],
                    "ratio_last_first": t1["paper_ratio_last_first"]}
    return out


def _calibration_factors() -> list[float]:
    """paper-calibrated against default: the position weight, input-increment weight and integrator
    noise factors (core.studies.calibration.FACTOR_NAMES), read from the two presets."""
    from core.rotorcraft.presets import load_weights

    d, c = load_weights("default"), load_weights("paper-calibrated")
    return [c.vector("state", 12)[6] / d.vector("state", 12)[6], c.vector("input_rate", 4)[0] / d.vector("input_rate", 4)[0],
            c.vector("integrator_noise", 4)[0] / d.vector("integrator_noise", 4)[0]]


def _helix_factors() -> dict:
    """paper-helix against default, read from the two presets: its input-increment and position weights,
    and the design's noise on the rate, attitude and position measurements."""
    from core.rotorcraft.presets import load_weights

    d, h = load_weights("default"), load_weights("paper-helix")
    dm, hm = d.vector("measurement_noise_std", 12), h.vector("measurement_noise_std", 12)
    return {"input_rate": h.vector("input_rate", 4)[0] / d.vector("input_rate", 4)[0],
            "position_weight": h.vector("state", 12)[6] / d.vector("state", 12)[6],
            "rate_noise": hm[3] / dm[3], "attitude_noise": hm[9] / dm[9], "position_noise": hm[6] / dm[6]}


def _sweep_rows(payload: dict) -> list[dict]:
    def block(b: dict) -> dict:
        return {"h2": b["h2_norm"], **{k: {"mean": b[k]["mean"], "std": b[k]["std"]}
                                       for k in ("peak_p_E_m", "rms_p_E_m", "rms_psi_E_deg")},
                "ok": all(s == "ok" for s in b["status"])}

    rows = [{"t_sp": None, **block(payload["rows"][0]["single"])}]
    return rows + [{"t_sp": r["position_period_s"], **block(r["multi"])} for r in payload["rows"]]


def _sweeps(say) -> dict:
    from core.flight.mission import load_mission
    from core.rotorcraft.presets import load_weights
    from core.studies.sweep import SWEEP_PERIODS, position_period_sweep

    ramp = load_mission("paper-ramp")
    out = {}
    for name, periods in (("paper-calibrated", SWEEP_PERIODS), ("default", DEFAULT_SWEEP_PERIODS)):
        w = load_weights(name)
        say(f"sweep, {name}")
        out[name] = {"noise_free": _sweep_rows(position_period_sweep(ramp, periods, w)),
                     "noise": _sweep_rows(position_period_sweep(ramp, periods, w, noise=True, seeds=SWEEP_SEEDS))}
    return out


def _noise_rejection(say) -> dict:
    from core.flight.mission import load_mission
    from core.rotorcraft.design import design_for
    from core.rotorcraft.presets import load_weights
    from core.studies.noise_rejection import noise_rejection

    out = {}
    for name in PRESETS:
        for mname in ("paper-ramp", "paper-helix"):
            say(f"noise rejection, {name} on {mname}")
            mission = load_mission(mname)
            r = noise_rejection(design_for(mission, weights=load_weights(name)), mission, NOISE_SEEDS)
            out[f"{name} {mname}"] = {
                "rate_dev_deg_s": np.max(r.rate_dev_deg_s, axis=0).tolist(),
                "attitude_dev_deg": np.max(r.attitude_dev_deg, axis=0).tolist(),
                **{k: v for k, v in r.worst().items() if k not in ("rate_dev_deg_s", "attitude_dev_deg")}}
    return out


def _model_error() -> dict:
    from core.flight.metrics import flight_metrics
    from core.flight.mission import load_mission
    from core.flight.simulate import SimSettings, simulate
    from core.rotorcraft.design import design_for
    from core.rotorcraft.model_error import ModelError
    from core.rotorcraft.params import DEFAULT_PARAMS
    from core.rotorcraft.presets import load_weights
    from core.rotorcraft.trim import trim

    truth = ModelError.parse(MODEL_ERROR).apply(DEFAULT_PARAMS)
    span = 2 * np.asarray(DEFAULT_PARAMS.u_max)
    worst = {"acquired_off_pct": 0.0, "steady_p_e_m": 0.0, "steady_psi_e_deg": 0.0}
    climb = None
    for mname in ("paper-ramp", "paper-helix"):
        mission = load_mission(mname)
        run = simulate(design_for(mission, weights=load_weights("paper-calibrated")), mission,
                       SimSettings(truth_params=truth))
        m = flight_metrics(run, DEFAULT_PARAMS.u_max, mission.duration)
        for i, seg in enumerate(mission.segments):
            sel = run.segment == i
            acquired = run.u[sel & (run.t >= run.t[sel].max() - 2.0)].mean(axis=0)
            true = np.asarray(trim(seg.speed, seg.gamma, seg.yaw_rate, seg.psi_ct, model="truth", params=truth).u_C)
            designed = np.asarray(trim(seg.speed, seg.gamma, seg.yaw_rate, seg.psi_ct, model="design").u_C)
            worst["acquired_off_pct"] = max(worst["acquired_off_pct"], float(100 * np.max(np.abs(acquired - true) / span)))
            worst["steady_p_e_m"] = max(worst["steady_p_e_m"], m.segments[i].steady_p_e_m)
            worst["steady_psi_e_deg"] = max(worst["steady_psi_e_deg"], m.segments[i].steady_psi_e_deg)
            if mname == "paper-ramp" and i == 1:
                climb = {"gamma_deg": float(np.degrees(seg.gamma)),
                         "design_deg": np.degrees(designed).tolist(), "true_deg": np.degrees(true).tolist(),
                         "acquired_deg": np.degrees(acquired).tolist(),
                         "design_off_pct": (100 * np.abs(designed - true) / span).tolist(),
                         "acquired_off_pct": (100 * np.abs(acquired - true) / span).tolist()}
    return {"spec": MODEL_ERROR, "climb": climb, "worst": worst}


def _flights() -> dict:
    from core.flight.metrics import flight_metrics
    from core.flight.mission import load_mission
    from core.flight.simulate import SimSettings, simulate
    from core.rotorcraft.design import design_for
    from core.rotorcraft.params import DEFAULT_PARAMS
    from core.rotorcraft.presets import load_weights

    out = {}
    for name in ("paper-calibrated", "default"):
        for mname in ("paper-ramp", "paper-helix"):
            mission = load_mission(mname)
            for sensors in ("multi", "single"):
                design = design_for(mission, sensors, weights=load_weights(name))
                row = {}
                for label, settings in (("noise_free", SimSettings()), ("noise", SimSettings(noise=True, seed=0))):
                    m = flight_metrics(simulate(design, mission, settings), DEFAULT_PARAMS.u_max, mission.duration)
                    row[label] = {"ok": m.status == "ok", "peak_p_E_m": m.peak_p_E_m, "rms_p_E_m": m.rms_p_E_m,
                                  "steady_p_e_m": [s.steady_p_e_m for s in m.segments],
                                  "peak_actuator_pct": max(m.peak_actuator_pct)}
                out[f"{name} {mname} {sensors}"] = row
    return out


def _checks(say) -> dict:
    from core.flight.mission import load_mission
    from core.report.payloads import check_payload
    from core.rotorcraft.design import design_for
    from core.rotorcraft.presets import load_weights

    ramp = load_mission("paper-ramp")
    out = {}
    for name in ("paper-calibrated", "default"):
        say(f"checks, {name}{' and its certificate' if name == 'default' else ''}")
        p = check_payload(design_for(ramp, weights=load_weights(name)), certify=name == "default")
        res = p["riccati_residuals"]
        vel = p["velocity_implementation"]
        out[name] = {
            "grid_points": len(p["theorem_iii3"]),
            "theorem_holds": sum(all(r["conditions"].values()) for r in p["theorem_iii3"]),
            "riccati_residual": max(max(r["control_max"], r["filter_max"]) for r in res),
            "dense_grid_max_multiplier": p["dense_grid_max_multiplier"],
            "linearization_mismatch": p["linearization_mismatch"],
            "naive_linearization_mismatch": p["naive_linearization_mismatch"],
            "velocity_max_difference_m": vel["max_difference_m"],
            "velocity_naive_min_difference_m": vel["naive_min_difference_m"],
            "velocity_naive_departed": list(vel["naive_departed"]),
        }
        if "certificate" in p:
            c = p["certificate"]
            out[name]["certificate"] = {k: c[k] for k in ("found", "systems", "states", "rho", "rate", "margin",
                                                          "excluded_below")}
    return out


def reproduction_numbers(progress: Callable[[float, str], None] | None = None) -> dict:
    """Every number of the reproduction document (a JSON-able dict; see the module docstring).
    About two minutes on two cores with a cold design cache."""
    steps = 8
    done = [0]

    def say(text: str) -> None:
        if progress is not None:
            progress(min(done[0] / steps, 1.0), text)

    say("Table 1")
    t1 = _table1()
    done[0] += 1
    sweeps = _sweeps(say)
    done[0] += 2
    noise = _noise_rejection(say)
    done[0] += 1
    say("model error")
    me = _model_error()
    done[0] += 1
    say("flights")
    fl = _flights()
    done[0] += 1
    checks = _checks(say)
    done[0] += 1
    quad = quadrotor_numbers(NOISE_SEEDS, say)
    done[0] += 1
    say("done")
    return {"table1": t1, "calibration_factors": _calibration_factors(), "helix_factors": _helix_factors(),
            "sweep": sweeps, "noise_rejection": noise,
            "model_error": me, "flights": fl, "checks": checks, "quadrotor": quad}


def write_reproduction(out_dir: str | Path, progress: Callable[[float, str], None] | None = None,
                       numbers: dict | None = None, with_figures: bool = True) -> list[Path]:
    """Write ``numbers.json``, ``README.md`` (:func:`render`) and, with ``with_figures``, the figures
    (``figures/``: Figs. 6-8 analogs, Table 1 and the noisy sweep) into ``out_dir``; the paths written."""
    from core.report.paper_figures import figures
    from core.rotorcraft.presets import load_weights

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    numbers = reproduction_numbers(progress) if numbers is None else numbers
    written = []
    if with_figures:
        written += figures(out / "figures", progress, load_weights("paper-calibrated"), 0.4,
                           helix_weights=load_weights("paper-helix"), formats=("png",))
        written.append(_sweep_figure(out / "figures" / "sweep_noise.png"))
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, sort_keys=True) + "\n")
    (out / "README.md").write_text(render(numbers))
    return written + [out / "numbers.json", out / "README.md"]


def _sweep_figure(path: Path) -> Path:
    from core.flight.mission import load_mission
    from core.report.figures import sweep_figure
    from core.rotorcraft.presets import load_weights
    from core.studies.sweep import position_period_sweep

    payload = position_period_sweep(load_mission("paper-ramp"), weights=load_weights("paper-calibrated"),
                                    noise=True, seeds=SWEEP_SEEDS)
    fig = sweep_figure(payload)
    fig.savefig(path, dpi=120)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


# -- the document ------------------------------------------------------------------------

def _f(v: float, digits: int) -> str:
    return f"{v:.{digits}f}"


def _e(v: float) -> str:
    return f"{v:.1e}"


def render(n: dict) -> str:
    """The reproduction document (Markdown) stating the numbers ``n`` of :func:`reproduction_numbers`."""
    return "\n".join(part(n) for part in (_intro, _render_table1, _render_sweep, _render_noise, _render_model_error,
                                           _render_flights, _render_checks, _render_quadrotor)) + "\n"


def _render_quadrotor(n: dict) -> str:
    return render_quadrotor(n, _f, _e, NOISE_SEEDS)


def _intro(n: dict) -> str:
    return """# Reproduction of the paper (X-Cell 60)

Generated by `mrtrack reproduce --out docs/reproduction`: every number below
comes from `numbers.json` beside this file, and `tests/core/report/test_reproduction.py`
recomputes them and fails when one drifts. The paper's own helicopter data are
not public: these results are for the X-Cell 60 model the toolkit flies, so
the trends compare, the absolute values do not. The figures are shown with
their sections below (Table 1 also as [CSV](figures/table1.csv)).
"""


def _render_table1(n: dict) -> str:
    t = n["table1"]
    paper, cal, dft = t["paper"], t["paper-calibrated"], t["default"]
    fp, fr, fi = n["calibration_factors"]
    head = "| t_sp [s] | " + " | ".join(f"{T:g}" for T in cal["t_sp"]) + " | ratio 0.4 / 0.02 |"
    rows = [head, "|---" * (len(cal["t_sp"]) + 2) + "|",
            "| paper | " + " | ".join(_f(v, 2) for v in paper["h2"]) + f" | {_f(paper['ratio_last_first'], 3)} |",
            "| paper, normalized | " + " | ".join(_f(v, 4) for v in paper["h2_normalized"]) + " | |",
            "| `default` | " + " | ".join(_f(v, 4) for v in dft["h2"]) + f" | {_f(dft['ratio_last_first'], 3)} |",
            "| `paper-calibrated` | " + " | ".join(_f(v, 5) for v in cal["h2"]) + f" | {_f(cal['ratio_last_first'], 3)} |",
            "| `paper-calibrated`, normalized | " + " | ".join(_f(v, 4) for v in cal["h2_normalized"]) + " | |"]
    lti = max(cal["lti_relative_difference"], dft["lti_relative_difference"])
    return f"""
## Table 1: the H2 norm against the GPS period

`mrtrack table1 --weights W`: the closed-loop H2 norm of the periodic design at
V = 1 m/s in level flight; the normalized rows are divided by their t_sp =
0.02 s value.

{chr(10).join(rows)}

What is fitted and what is not:

- **Fitted.** `paper-calibrated` comes from `default` by three factors that
  `mrtrack calibrate` fitted to the paper's normalized row: the position
  weight x{_f(fp, 3)}, the input-increment weight x{_f(fr, 4)} and the integrator
  noise x{_f(fi, 5)}. Its agreement with the paper's normalized values (largest
  difference {cal['trend_max_relative_error']:.2%}) is therefore by construction, not a
  result.
- **Independent.** That the norm grows strictly with t_sp, for every preset
  (with `default` too, if barely: ratio {_f(dft['ratio_last_first'], 4)}), and what the fitted
  weights then do to flights (the sweep below), which the fit never saw.
- **A check of the lifting.** At t_sp = 0.02 s, the base tick, the periodic
  design equals the standard LTI H2 design (scipy's DARE on the unlifted plant,
  the closed loop and its norm through python-control) to {_e(lti)} relative.
- With `default` the norm is dominated by the integrator random walk landing on
  the input-increment output, which the GPS rate barely changes.

![Table 1: the H2 norm against t_sp, normalized, beside the paper's](figures/table1.png)
"""


def _render_sweep(n: dict) -> str:
    s = n["sweep"]["paper-calibrated"]
    lines = ["| t_sp [s] | H2 norm | noise-free peak \\|p_E\\| [m] | noise-free RMS \\|p_E\\| [m] | "
             f"noise, RMS \\|p_E\\| [m] ({SWEEP_SEEDS} seeds) | noise, peak \\|p_E\\| [m] | noise, RMS \\|psi_E\\| [deg] |",
             "|---|---|---|---|---|---|---|"]
    for a, b in zip(s["noise_free"], s["noise"]):
        label = "single-rate" if a["t_sp"] is None else f"{a['t_sp']:g}"
        lines.append(f"| {label} | {_f(a['h2'], 4)} | {_f(a['peak_p_E_m']['mean'], 3)} | {_f(a['rms_p_E_m']['mean'], 4)} | "
                     f"{_f(b['rms_p_E_m']['mean'], 3)} +- {_f(b['rms_p_E_m']['std'], 3)} | {_f(b['peak_p_E_m']['mean'], 3)} | "
                     f"{_f(b['rms_psi_E_deg']['mean'], 2)} |")
    by_t = {r["t_sp"]: r for r in s["noise_free"]}
    grow = by_t[0.4]["rms_p_E_m"]["mean"] / by_t[0.02]["rms_p_E_m"]["mean"] - 1
    slow = by_t[2.0]["rms_p_E_m"]["mean"] / by_t[0.02]["rms_p_E_m"]["mean"]
    d = n["sweep"]["default"]
    dn = ", ".join(_f(r["rms_p_E_m"]["mean"], 4) for r in d["noise_free"][1:])
    dz = ", ".join(_f(r["rms_p_E_m"]["mean"], 3) for r in d["noise"][1:])
    ts = ", ".join(f"{T:g}" for T in DEFAULT_SWEEP_PERIODS)
    ok = all(r["ok"] for k in ("noise_free", "noise") for r in s[k])
    return f"""
## The GPS-period sweep

`mrtrack sweep --weights paper-calibrated` (noise-free) and `mrtrack sweep
--noise --seeds {SWEEP_SEEDS}` on paper-ramp: multi-rate designs with the position sampled
every t_sp, against the single-rate design (every output at 0.02 s; its
numbers equal the t_sp = 0.02 s row). "+-" is the spread over the seeds.
{"Every flight ends ok." if ok else "NOT every flight ended ok."}

![The GPS-period sweep: tracking error against t_sp, with and without noise](figures/sweep_noise.png)

{chr(10).join(lines)}

With `paper-calibrated` a slower GPS costs tracking even without noise: the
RMS error grows by {grow:.0%} from 0.02 s to the paper's 0.4 s and is {_f(slow, 1)} times
larger at 2 s. With `default` the noise-free RMS error does not grow as the
GPS slows ({dn} m at t_sp = {ts} s), which is why the command line and the
dashboard start with `paper-calibrated`. With noise both presets show the
cost (`default`: {dz} m RMS at the same periods).
"""


def _render_noise(n: dict) -> str:
    lines = ["| preset | mission | body-rate deviation p, q, r [deg/s] | attitude deviation roll, pitch, yaw [deg] "
             "| RMS \\|p_E\\| [m] | noise-free steady \\|p_e\\| [m] | flights ok |",
             "|---|---|---|---|---|---|---|"]
    for name in PRESETS:
        for mname in ("paper-ramp", "paper-helix"):
            r = n["noise_rejection"][f"{name} {mname}"]
            lines.append(f"| `{name}` | {mname} | {', '.join(_f(v, 1) for v in r['rate_dev_deg_s'])} | "
                         f"{', '.join(_f(v, 2) for v in r['attitude_dev_deg'])} | {_f(r['rms_p_E_m'], 3)} | "
                         f"{_e(r['settle_m'])} | {'yes' if r['ok'] else 'NO'} |")
    h = n["noise_rejection"]["paper-helix paper-helix"]
    hf = n["helix_factors"]
    fast = [max(n["noise_rejection"][f"paper-calibrated {m}"]["rate_dev_deg_s"]) for m in ("paper-ramp", "paper-helix")]
    met = (max(h["rate_dev_deg_s"]) <= 4 and max(h["attitude_dev_deg"]) <= 1.5 and h["rms_p_E_m"] <= 0.30
           and h["settle_m"] < 0.01 and h["ok"])
    return f"""
## Sensor-noise rejection: the second flight's preset

The paper retunes its weights for the second flight (paper-helix at 5 m/s,
Fig. 7) for good sensor-noise rejection. `core.studies.noise_rejection`
measures it: each mission flown with the paper's sensor noise (seeds
{NOISE_SEEDS[0]}-{NOISE_SEEDS[-1]}) and without, by the same design; the deviation is the RMS of
the noisy flight minus the noise-free one, per axis, the worst over the seeds.

{chr(10).join(lines)}

- `paper-calibrated` reproduces Table 1's trend with a fast loop: the noise
  moves the body rates by up to {_f(min(fast), 1)} to {_f(max(fast), 1)} deg/s RMS.
- `default` is slower and moves them less.
- `paper-helix` (from `default`: input-increment weight x{hf['input_rate']:g}, position weight
  x{hf['position_weight']:g}, the design's rate and attitude measurement noise x{hf['rate_noise']:g} and
  x{hf['attitude_noise']:g}, position noise x{hf['position_noise']:g}) trusts the GPS less: on paper-helix it
  {"meets" if met else "does NOT meet"} the targets (at most 4 deg/s
  and 1.5 deg per axis, RMS |p_E| at most 0.30 m, noise-free steady error under
  1 cm). The dashboard's Design tab and `--weights paper-helix` offer it.
"""


def _render_model_error(n: dict) -> str:
    me = n["model_error"]
    c, w = me["climb"], me["worst"]
    names = ("collective", "longitudinal cyclic", "lateral cyclic", "tail collective")
    lines = ["| actuator | design trim | true (perturbed) trim | acquired | design off by | acquired off by |",
             "|---|---|---|---|---|---|"]
    for i, name in enumerate(names):
        lines.append(f"| {name} | {_f(c['design_deg'][i], 4)} | {_f(c['true_deg'][i], 4)} | "
                     f"{_f(c['acquired_deg'][i], 4)} | {_f(c['design_off_pct'][i], 2)} % | {_e(c['acquired_off_pct'][i])} % |")
    return f"""
## Auto-trim under a model error

`mrtrack simulate --weights paper-calibrated --model-error {me['spec']}`: the
flown helicopter is 10 % heavier, with other inertias, drag areas and c.g.
than the design model. It starts in its own steady flight and the integrators
at the design model's trim, the only one the controller knows. The inputs
acquired on paper-ramp's climb (segment 2, gamma = {c['gamma_deg']:g} deg; mean over its
last 2 s) against the perturbed model's trim, computed on its own by `trim()`,
in degrees and in % of each actuator's range:

{chr(10).join(lines)}

Over every segment of both paper missions the acquired inputs are within
{_e(w['acquired_off_pct'])} % of range of the perturbed trims, and the steady errors are at
most {_e(w['steady_p_e_m'])} m in position and {_e(w['steady_psi_e_deg'])} deg in heading.
"""


def _render_flights(n: dict) -> str:
    f = n["flights"]

    def get(name, mname, sensors, label):
        return f[f"{name} {mname} {sensors}"][label]

    lines = ["| preset | mission | peak \\|p_E\\| multi / single [m] | RMS \\|p_E\\| multi / single [m] | "
             "largest steady \\|p_e\\| multi / single [m] | peak actuator use [%] | noise: steady \\|p_e\\| multi / single [m] |",
             "|---|---|---|---|---|---|---|"]
    ok = True
    for name in ("paper-calibrated", "default"):
        for mname in ("paper-ramp", "paper-helix"):
            m, s = get(name, mname, "multi", "noise_free"), get(name, mname, "single", "noise_free")
            mz, sz = get(name, mname, "multi", "noise"), get(name, mname, "single", "noise")
            ok = ok and all(r["ok"] for r in (m, s, mz, sz))
            lines.append(
                f"| `{name}` | {mname} | {_f(m['peak_p_E_m'], 3)} / {_f(s['peak_p_E_m'], 3)} | "
                f"{_f(m['rms_p_E_m'], 4)} / {_f(s['rms_p_E_m'], 4)} | "
                f"{_e(max(m['steady_p_e_m']))} / {_e(max(s['steady_p_e_m']))} | "
                f"{_f(max(m['peak_actuator_pct'], mz['peak_actuator_pct']), 0)} | "
                f"{_f(min(mz['steady_p_e_m']), 2)}-{_f(max(mz['steady_p_e_m']), 2)} / "
                f"{_f(min(sz['steady_p_e_m']), 2)}-{_f(max(sz['steady_p_e_m']), 2)} |")
    cal_steady = max(max(f[k]["noise_free"]["steady_p_e_m"]) for k in f if k.startswith("paper-calibrated "))
    unsettled = [(k.split()[1], k.split()[2], max(f[k]["noise_free"]["steady_p_e_m"])) for k in f
                 if k.startswith("default ") and max(f[k]["noise_free"]["steady_p_e_m"]) > 1e-3]
    slow = ("With `default` some segments have not settled when they end: "
            + "; ".join(f"{m} {s}-rate {_e(v)} m" for m, s, v in unsettled) + ".") if unsettled else ""
    return f"""
## Flights

`mrtrack simulate` on the truth model (flapping, rotor speed and governor),
multi-rate (GPS every 0.4 s) and single-rate; noise-free unless said, the
noisy flights with seed 0. Steady |p_e| is the mean over the last 2 s of a
segment; actuator use is the peak over the noise-free and noisy multi-rate
flights, in % of the limit. {"Every flight ends ok." if ok else "NOT every flight ended ok."}

{chr(10).join(lines)}

Fig. 6's degradation (multi-rate tracks worse than single-rate) is
reproduced noise-free with `paper-calibrated`, and strongly with the paper's
sensor noise. Zero steady-state error: with `paper-calibrated` every segment
of both missions, multi- and single-rate, ends with |p_e| at most {_e(cal_steady)} m,
also when the flown helicopter differs from the designed one (above).
{slow}

![Fig. 6 analog: paper-ramp flown multi-rate and single-rate](figures/fig6_paper_ramp.png)

![Fig. 7 analog: paper-helix flown with sensor noise](figures/fig7_paper_helix_noise.png)

![Fig. 8 analog: the maneuvers in 3-D](figures/fig8_maneuvers_3d.png)
"""


def _render_checks(n: dict) -> str:
    c, d = n["checks"]["paper-calibrated"], n["checks"]["default"]
    cert = d["certificate"]
    naive = ("departs on " + ", ".join(c["velocity_naive_departed"])) if c["velocity_naive_departed"] else "does not depart"
    return f"""
## Design checks

`mrtrack check` (paper-ramp's grid; `paper-calibrated`, with `default` in
brackets):

- Theorem III.3 holds at {c['theorem_holds']} of {c['grid_points']} grid points ({d['theorem_holds']} of {d['grid_points']}).
- The largest Riccati residual is {_e(c['riccati_residual'])} ({_e(d['riccati_residual'])}).
- The largest closed-loop multiplier on 201 frozen alphas, each with its own
  trim and linearization, is {_f(c['dense_grid_max_multiplier'], 3)} ({_f(d['dense_grid_max_multiplier'], 3)}).
- The linearization mismatch (relative, per block) of the Eq. 23 controller is
  {_e(c['linearization_mismatch'])} ({_e(d['linearization_mismatch'])}); of the naive trim-feedforward
  implementation {_f(c['naive_linearization_mismatch'], 2)} ({_f(d['naive_linearization_mismatch'], 2)}).
- **Velocity implementation** (key `velocity_implementation` of `mrtrack check
  --json`): with single-rate sensors (Gamma_k = Omega_k = I) the Eq. 23
  controller and the velocity implementation of Sec. IV.B, Fig. 4(b) fly
  paper-ramp and paper-helix {_e(c['velocity_max_difference_m'])} m apart at most, while the naive
  trim-feedforward scheduler flies at least {_f(c['velocity_naive_min_difference_m'], 3)} m away and {naive}.
- **Common certificate** (`mrtrack check --certify --weights default`): the
  {cert['systems']} frozen loops (grid and midpoints, {cert['states']} states) have a common lifted
  Lyapunov matrix P with Phi' P Phi <= {_f(cert['rate'], 4)}^2 P for every loop's
  monodromy Phi: any sequence of frozen loops switched at period boundaries
  contracts by {_f(cert['rate'], 3)} per period (decay margin {_f(cert['margin'], 3)}). No such P exists
  for per-tick rates below {_f(cert['excluded_below'], 5)} (proven by multipliers).
"""
