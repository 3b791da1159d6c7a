"""Whether a number was flown with sensor noise, said where the number is: the Monte Carlo's status (always
noisy, over its seeds) and the exports' title (the run on screen's noise switch and seed); real flights."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app.model.state import Published, Settings
from app.session.export_panel import export_title
from app.session.robustness import done_text, robustness_study
from core.flight.mission import Mission, Segment
from core.flight.simulate import simulate
from core.rotorcraft.design import design_family


@pytest.fixture(scope="module")
def settings():
    s = Settings.initial("paper-ramp")
    short = Mission("short", (Segment("line", 3.0, 5.0, 0.0), Segment("line", 2.0, 5.0, np.radians(10))),
                    design_speed=5.0)
    return dataclasses.replace(s, mission=short)


def test_the_monte_carlo_says_it_flew_with_sensor_noise_over_its_seeds(settings):
    r = robustness_study(lambda f, t: None, settings, 3)
    text = done_text(r)
    assert "<span id='mc-noise'>with sensor noise, 3 seeds</span>" in text and "of 3" in text
    assert "earlier design" in done_text(r, fresh=False)


@pytest.mark.parametrize("noise, words", [(False, "noise-free"), (True, "with sensor noise, seed 4")])
def test_the_exports_title_says_whether_the_run_on_screen_flew_with_noise(settings, noise, words):
    s = dataclasses.replace(settings, noise=noise, seed=4)
    fam = design_family(s.design)
    run = simulate(fam, s.mission, s.sim)
    title = export_title(Published(request_id=1, settings=s, family=fam, run=run, single_run=None))
    assert f", {words}, run {run.status}" in title and title.startswith("short: GPS every 0.4 s")
