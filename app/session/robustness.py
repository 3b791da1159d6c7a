"""The Robustness tab: a small Monte Carlo of the design on screen, run in the background.

The study (``robustness_study``, run by app.runtime.study_runner.StudyRunner in its worker process) flies the
current design and mission once per sensor-noise seed through core.studies.campaign.seed_envelope (the
paper's sensor noise, or the Sensors tab's levels), and returns a small summary: the flown paths
thinned to every STRIDE-th tick (float32), the per-flight peak and RMS |p_E| and RMS |psi_E|, the
statuses, and the histogram of peak |p_E|. The tab draws the paths in 3-D (the envelope of the
flights around the reference) and the histogram, and states the success rate. Nothing here
computes a metric; a newer study (this one or the GPS-period study) cancels a running one.

A result belongs to the design and mission it flew: after either changes the tab says so and
hides the paths until it is run again.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import numpy as np

from app.model.state import STRIDE
from app.runtime.study_runner import StudyEvent, StudyOwner, StudyRunner
from app.session.study_panel import PanelStudy, StudyPanel
from app.view.text import md_text, noise_state
from app.view.view_geometry import DEVIATION_GAIN
from core import style
from core.errors import InputError

NAME = "Monte Carlo"
SEED_CHOICES = ("8", "16", "32", "64")
BINS = 16


def robustness_study(progress: Callable[[float, str], None], settings: Any, seeds: int, ranges: Any = None) -> dict:
    """The study function (in the study worker): ``seeds`` noisy flights of ``settings`` (an
    app.model.state.Settings: its design, mission and noise levels), each seed with its own model error and
    gusts drawn within ``ranges`` (core.studies.robustness_factors.FactorRanges; None: the noise alone),
    summarized for the tab with the worst flight named by its factors."""
    from core.errors import Cancelled
    from core.fleet.registry import vehicle_of
    from core.flight.simulate import SimSettings
    from core.studies.campaign import seed_envelope
    from core.studies.robustness_factors import factor_settings

    progress(0.05, "design (from the design cache when it was made before)")
    fam = vehicle_of(settings.design).family(settings.design, None)
    settings.mission.check_alpha_range(*fam.alpha_range)
    progress(0.2, f"flying {seeds} noisy flights")

    def cancel() -> bool:  # the runner raises Cancelled in progress() once a newer study was asked for
        try:
            progress(0.5, f"flying {seeds} noisy flights")
            return False
        except Cancelled:
            return True

    base = SimSettings(noise=True, noise_std=settings.noise_std)
    factors: dict[int, dict] = {}

    def settings_of(seed: int) -> Any:
        s, factors[seed] = factor_settings(fam, settings.mission, base, ranges, seed)
        return s

    env = seed_envelope(fam, settings.mission, seeds, base, stride=STRIDE, cancel=cancel,
                        settings_of=settings_of if ranges else None)
    counts, edges = env.histogram("peak_p_E_m", BINS)
    progress(1.0, "done")
    peak = np.where(np.isfinite(env.peak_p_E_m), env.peak_p_E_m, np.inf)
    worst = int(np.argmax(peak)) if len(peak) else 0  # a flight that failed (no metrics) counts as the worst
    return {"seeds": len(env.seeds), "paths": env.paths, "status": env.status,
            "worst": {"seed": int(env.seeds[worst]), "status": env.status[worst],
                      "peak_p_E_m": float(env.peak_p_E_m[worst]),
                      "factors": factors.get(int(env.seeds[worst]), {})},
            "ranges": dataclasses.asdict(ranges) if ranges else {},
            "success_rate": env.success_rate, "peak_p_E_m": env.peak_p_E_m, "rms_p_E_m": env.rms_p_E_m,
            "rms_psi_E_deg": env.rms_psi_E_deg, "radius_max_m": float(np.nanmax(env.radius)),
            "hist_counts": counts, "hist_edges": edges}


def summary_text(r: dict) -> str:
    """The tab's numbers of one result: success rate, peak and RMS |p_E| over the flights."""
    peak, rms = np.asarray(r["peak_p_E_m"], float), np.asarray(r["rms_p_E_m"], float)
    ok = int(round(r["success_rate"] * r["seeds"]))
    good = np.isfinite(peak)
    if not good.any():
        return f"{ok} of {r['seeds']} flights flew the whole mission; no metrics"
    p = np.percentile(peak[good], [50, 95])
    return (f"**{ok} of {r['seeds']}** flights flew the whole mission ({100 * r['success_rate']:.0f} %)  \n"
            f"peak |p_E| [m]: median {p[0]:.3g}, 95th percentile {p[1]:.3g}, worst {np.max(peak[good]):.3g}  \n"
            f"RMS |p_E| [m]: median {np.median(rms[good]):.3g}; every flight within {r['radius_max_m']:.3g} m "
            "of the reference")


#: the factor sliders: FactorRanges field -> (label, top, step, hint)
FACTORS = {
    "mass_pct": ("mass error +- [%]", 50.0, 1.0, "each flight's mass drawn uniformly within +- this"),
    "inertia_pct": ("inertia error +- [%]", 50.0, 1.0, "Ixx, Iyy, Izz each drawn uniformly within +- this"),
    "drag_pct": ("drag error +- [%]", 50.0, 1.0, "the drag (the helicopter's fuselage areas, the quadrotor's frame "
                 "drag) drawn within +- this"),
    "turbulence_mps": ("gusts up to [m/s]", 5.0, 0.1, "each flight's Dryden turbulence intensity drawn in [0, this]"),
}


def factors_line(r: dict) -> str:
    """What besides the noise a result drew, and its worst flight named by its factors; "" for the noise alone."""
    from core.studies.robustness_factors import factors_text

    ranges = r.get("ranges") or {}
    drawn = [f"{FACTORS[k][0].split(' [')[0]} {v:g}" for k, v in ranges.items() if v]
    w = r.get("worst")
    if not drawn or not w:
        return ""
    said = factors_text(w["factors"]) or "no factor drawn"
    peak = "no metrics" if not np.isfinite(w["peak_p_E_m"]) else f"peak |p_E| {w['peak_p_E_m']:.3g} m"
    return (f"  \nper flight also: {md_text(', '.join(drawn))}  \n<span id='mc-worst'>worst: seed {w['seed']} "
            f"({md_text(said)}): {md_text(w['status'])}, {peak}</span>")


def done_text(r: dict, fresh: bool = True) -> str:
    """The tab's status of a finished Monte Carlo ``r``: done, flown with sensor noise over its seeds
    (app.view.text.noise_state), its numbers (:func:`summary_text`) and, unless ``fresh``, that it flew
    an earlier design or mission."""
    note = "" if fresh else "  \n*of an earlier design or mission: run it again (its flights are hidden)*"
    return (f"<span id='mc-state'>Monte Carlo done</span>, <span id='mc-noise'>{noise_state(True, r['seeds'])}</span>"
            "  \n" + summary_text(r) + factors_line(r) + note)


def histogram_data(r: dict) -> tuple[np.ndarray, np.ndarray]:
    """The histogram as a step line for uPlot: (x, counts), each bin's count held across the bin."""
    edges, counts = np.asarray(r["hist_edges"], float), np.asarray(r["hist_counts"], float)
    x = np.repeat(edges, 2)[1:-1]
    y = np.repeat(counts, 2)
    return np.concatenate([[edges[0]], x, [edges[-1]]]), np.concatenate([[0.0], y, [0.0]])


class RobustnessPanel(StudyPanel):
    """Controls, summary and histogram; ``settings()`` gives the settings on screen, ``draw(paths)``
    puts the flights in 3-D (None removes them)."""

    def __init__(self, gui: Any, edit: Callable, settings: Callable[[], Any], runner: StudyRunner | StudyOwner,
                 draw: Callable[[np.ndarray | None], None], height: int = 180) -> None:
        self._settings, self.runner, self._draw = settings, runner, draw
        self.result: dict | None = None
        self.result_settings: Any = None  # the settings the shown result flew
        self._pending_settings: Any = None  # those of the running study
        self.study_id = 0
        self._shown = PanelStudy()
        self._drawn: tuple = (None, False)
        self.state = "idle"  # idle, running, done, cancelled, error
        gui.add_markdown("A Monte Carlo of the design on screen: one flight per sensor-noise seed "
                         "(the Sensors tab's noise levels), drawn in 3-D around the reference "
                         f"<span id='mc-scale'>with the view's scale: deviation x{DEVIATION_GAIN:g} as every flown "
                         "path unless Playback asks for true scale (the legend says which)</span>; the numbers "
                         "below are true metres.")
        self.seeds = gui.add_dropdown("Monte Carlo seeds", SEED_CHOICES, initial_value="32")
        self.factors = {key: gui.add_slider(label, 0.0, top, step, 0.0, hint=hint)
                        for key, (label, top, step, hint) in FACTORS.items()}
        self.run = gui.add_button("run Monte Carlo", hint="fly the current design once per seed, with noise")
        self.cancel = gui.add_button("cancel Monte Carlo", disabled=True)
        self.show = gui.add_checkbox("show flights in 3-D", True)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.status_md = gui.add_markdown("*not run yet*")
        self.hist = gui.add_uplot(
            (np.array([0.0, 1.0]), np.zeros(2)),
            ({"label": "peak |p_E| [m]"}, {"label": "flights", "stroke": style.hex_color("multirate"), "width": 2,
                                            "fill": "rgba(214,64,40,0.15)"}),
            title="peak |p_E| over the flights (histogram)", scales={"x": {"time": False, "auto": True}},
            height=height, visible=False)
        self.run.on_click(lambda e: edit(e, self.start))
        self.cancel.on_click(lambda e: edit(e, self.runner.cancel))
        self.show.on_update(lambda e: edit(e, self.redraw))

    def start(self) -> int:
        if self.seeds.value not in SEED_CHOICES:
            raise InputError(f"Monte Carlo seeds = {self.seeds.value!r} is not one of {', '.join(SEED_CHOICES)}")
        from core.studies.robustness_factors import FactorRanges

        ranges = FactorRanges(**{key: h.value for key, h in self.factors.items()})  # each named past its limit
        s = self._settings()
        self._pending_settings = s
        return self._submit(f"*queued: {self.seeds.value} noisy flights ...*", NAME, robustness_study,
                            settings=s, seeds=int(self.seeds.value), ranges=ranges if ranges else None)

    def on_event(self, ev: StudyEvent) -> None:
        """From the runner's thread."""
        if not self._ended(ev):
            return
        if ev.kind == "done":
            self.result, self.result_settings = ev.result, self._pending_settings
            self.redraw()
        elif ev.kind == "cancelled":
            self.status_md.content = (f"<span id='mc-state'>Monte Carlo cancelled</span> ({md_text(ev.text)}); "
                                      + ("the previous result stays" if self.result else "no result"))
        else:
            self.status_md.content = (f"<span id='mc-state' style='color:{style.hex_color('failure')}'>"
                                      f"Monte Carlo failed: {md_text(ev.text)}</span>")

    @property
    def current(self) -> bool:
        """True when the result flew the design and mission on screen."""
        s = self._settings()
        rs = self.result_settings
        return rs is not None and (rs.design, rs.mission, rs.noise_std) == (s.design, s.mission, s.noise_std)

    def redraw(self) -> None:
        """Show the last result (called again when the settings on screen change)."""
        r = self.result
        if r is None:
            return
        fresh = self.current
        key = (id(r), fresh and bool(self.show.value))
        if key != self._drawn:  # the flights go to the browsers only when what is shown changes
            self._draw(r["paths"] if key[1] else None)
            self._drawn = key
        self.hist.data = histogram_data(r)
        self.hist.visible = True
        self.status_md.content = done_text(r, fresh)
