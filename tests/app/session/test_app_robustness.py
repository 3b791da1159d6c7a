"""The Robustness tab's study (app/session/robustness.py): its summary equals flights flown one by one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app.model.state import Settings
from app.session.robustness import histogram_data, robustness_study, summary_text
from core.errors import Cancelled
from core.flight.metrics import flight_metrics
from core.flight.mission import Mission, Segment
from core.flight.simulate import SimSettings, simulate
from core.rotorcraft.design import design_family


@pytest.fixture(scope="module")
def settings():
    s = Settings.initial("paper-ramp")
    short = Mission("short", (Segment("line", 6.0, 5.0, 0.0), Segment("line", 4.0, 5.0, np.radians(10))),
                    design_speed=5.0)
    return dataclasses.replace(s, mission=short)


def test_the_summary_equals_flights_flown_one_by_one(settings):
    seen = []
    r = robustness_study(lambda f, t: seen.append((f, t)), settings, 4)
    fam = design_family(settings.design)
    for i, seed in enumerate(range(4)):
        run = simulate(fam, settings.mission, SimSettings(noise=True, seed=seed, noise_std=settings.noise_std))
        m = flight_metrics(run, fam.trims[0].params.u_max, settings.mission.duration)
        assert r["status"][i] == run.status
        assert r["peak_p_E_m"][i] == pytest.approx(m.peak_p_E_m, rel=1e-12)
        assert r["rms_p_E_m"][i] == pytest.approx(m.rms_p_E_m, rel=1e-12)
        np.testing.assert_allclose(r["paths"][i, 0], run.x[0, 6:9], atol=1e-5)  # float32 paths
    assert r["hist_counts"].sum() == 4
    x, y = histogram_data(r)
    assert y.sum() == 2 * 4 and x[0] == r["hist_edges"][0] and x[-1] == r["hist_edges"][-1]
    assert seen[0][0] <= seen[-1][0] == 1.0
    assert "of 4" in summary_text(r)


def test_a_newer_study_cancels_it(settings):
    def progress(f, t):
        if f >= 0.5:  # the runner raises here once a newer study was asked for
            raise Cancelled("newer")

    with pytest.raises(Cancelled):
        robustness_study(progress, settings, 4)
