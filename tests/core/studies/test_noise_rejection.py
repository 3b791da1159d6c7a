"""The paper-helix preset's noise rejection (the paper's second flight, Sec. V.E, Fig. 7)."""

from __future__ import annotations

import numpy as np
import pytest

from core.flight.mission import load_mission
from core.flight.simulate import SimSettings, simulate
from core.rotorcraft.design import design_for
from core.rotorcraft.model import P, R
from core.rotorcraft.presets import load_weights
from core.studies.noise_rejection import noise_rejection

SEEDS = tuple(range(8))


@pytest.fixture(scope="module")
def helix():
    mission = load_mission("paper-helix")
    return mission, design_for(mission, weights=load_weights("paper-helix"))


def test_the_paper_helix_preset_meets_the_noise_targets_for_every_seed(helix):
    """Targets (per axis, every seed): body-rate deviation <= 4 deg/s RMS, attitude deviation <= 1.5 deg
    RMS, RMS |p_E| <= 0.30 m, the flights ok, and noise-free every segment settles under 1 cm.
    Measured over seeds 0-19 when the preset was chosen: 2.75 deg/s, 1.17 deg, 0.205 m, 4 mm."""
    mission, design = helix
    r = noise_rejection(design, mission, SEEDS)
    worst = r.worst()
    assert worst["ok"], (r.status, r.clean_status)
    assert worst["rate_dev_deg_s"] <= 4.0 and worst["attitude_dev_deg"] <= 1.5, worst
    assert worst["rms_p_E_m"] <= 0.30 and worst["settle_m"] < 0.01, worst


def test_the_preset_rejects_noise_better_than_the_one_it_replaces_on_this_flight(helix):
    """paper-calibrated, the start preset, moves the body rates three times as much on this flight
    (17-18.5 deg/s): the retuned weights are why the second flight has its own preset."""
    mission, design = helix
    mine = noise_rejection(design, mission, (0,)).worst()
    start = noise_rejection(design_for(mission, weights=load_weights("paper-calibrated")), mission, (0,)).worst()
    assert start["rate_dev_deg_s"] > 3 * mine["rate_dev_deg_s"], (start, mine)


def test_the_deviation_is_the_difference_of_two_flights_recomputed_here(helix):
    """noise_rejection's figures against the two flights flown one by one with core.flight.simulate.simulate."""
    mission, design = helix
    r = noise_rejection(design, mission, (3,))
    clean = simulate(design, mission, SimSettings())
    noisy = simulate(design, mission, SimSettings(noise=True, seed=3))
    rate = np.degrees(np.sqrt(np.mean((noisy.x[:, P:R + 1] - clean.x[:, P:R + 1]) ** 2, axis=0)))
    att = np.degrees(np.sqrt(np.mean((noisy.lambda_E - clean.lambda_E) ** 2, axis=0)))
    np.testing.assert_allclose(r.rate_dev_deg_s[0], rate, rtol=1e-12)
    np.testing.assert_allclose(r.attitude_dev_deg[0], att, rtol=1e-12)
    assert r.rms_p_E_m[0] == pytest.approx(np.sqrt(np.mean(np.sum(noisy.p_E ** 2, axis=1))), rel=1e-12)
    assert rate.min() > 0.1  # the noise does move the vehicle: the difference is not of one flight with itself
