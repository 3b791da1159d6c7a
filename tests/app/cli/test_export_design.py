"""``mrtrack export-design``: the design family as a .mat or .npz file, read back to the bit; bad output
names refused before anything is designed."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import main


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MRTRACK_CACHE", str(tmp_path / "cache"))


@pytest.mark.slow  # about 10 s: a family designed from an empty cache
def test_export_design_writes_the_familys_systems(tmp_path, cache, capsys):
    from core.flight.mission import load_mission
    from core.rotorcraft.design import design_for
    from core.rotorcraft.design_objects import design_arrays, read_design

    out = tmp_path / "ramp.mat"
    assert main(["export-design", "--mission", "paper-ramp", "--out", str(out)]) == 0
    assert "11 grid points of paper-ramp, weights paper-calibrated, h = 20 ticks" in capsys.readouterr().out
    want = design_arrays(design_for(load_mission("paper-ramp"), "multi"))  # the same design, from the cache
    back = read_design(out)
    for key in ("P_A", "P_B", "P_C", "P_D", "K_A", "K_B", "K_C", "K_D", "alpha", "norm"):
        assert np.array_equal(back[key], want[key]), key
    assert back["h"] == 20 and back["nmeas"] == 16 and back["ncon"] == 4 and back["ts"] == 0.02


@pytest.mark.parametrize("name, words", [("design.csv", "must end in .mat or .npz"),
                                         ("missing/design.mat", "does not exist")])
def test_a_bad_output_is_refused_before_any_design(tmp_path, cache, capsys, name, words):
    rc = main(["export-design", "--out", str(tmp_path / name)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and words in err
    assert not (tmp_path / "cache").exists()  # nothing designed


def test_export_design_vehicle_hummingbird_round_trips_and_closes_with_our_multipliers(tmp_path, capsys):
    """The quadrotor's family as a .mat: every matrix back to the bit, and the closed loop python-control builds
    from the file's P and K (lifted over one period) has the multipliers of our periodic closed loop."""
    import control

    from core.multirate.design_objects import design_arrays, read_design
    from core.periodic.interop import lifted_statespace
    from core.periodic.systems import PeriodicSS, lft
    from core.quadrotor.family import QuadDesignConfig, design_family, linearize

    out = tmp_path / "quad.mat"
    assert main(["export-design", "--vehicle", "hummingbird", "--out", str(out)]) == 0
    fam = design_family(QuadDesignConfig(speed=2.0))
    want = design_arrays(fam, linearize)
    back = read_design(out)
    for key in ("P_A", "P_B", "P_C", "P_D", "K_A", "K_B", "K_C", "K_D", "alpha", "norm"):
        assert np.array_equal(back[key], want[key]), key
    assert back["h"] == 20 and back["ts"] == 0.01 and back["ncon"] == 4
    assert back["controller_outputs"] == ("du:w_fl", "du:w_fr", "du:w_rr", "du:w_rl")
    i = 4  # the level grid point
    P = PeriodicSS(*(back[f"P_{p}"][i] for p in "ABCD"))
    K = PeriodicSS(*(back[f"K_{p}"][i] for p in "ABCD"))
    ours = np.sort(np.abs(lft(P, K, back["nmeas"], back["ncon"]).multipliers()))
    h, nm, nc = back["h"], back["nmeas"], back["ncon"]
    Pl = lifted_statespace(P, back["ts"])
    Kl = lifted_statespace(K, back["ts"])
    # the lifted signals are tick-major ([w; du] of tick 0, then of tick 1, ...): python-control's lft wants the
    # controls and the measurements last, so the plant's columns and rows are put in that order first
    nw, nz = P.ninputs - nc, P.noutputs - nm
    cols = [k * P.ninputs + j for j in range(nw) for k in range(h)] + [k * P.ninputs + nw + j for k in range(h)
                                                                         for j in range(nc)]
    rows = [k * P.noutputs + j for j in range(nz) for k in range(h)] + [k * P.noutputs + nz + j for k in range(h)
                                                                          for j in range(nm)]
    Pl = control.ss(Pl.A, Pl.B[:, cols], Pl.C[rows], Pl.D[np.ix_(rows, cols)], Pl.dt)
    cl = Pl.lft(Kl, ny=nm * h, nu=nc * h)
    theirs = np.sort(np.abs(cl.poles()))
    np.testing.assert_allclose(theirs, ours, atol=1e-9)
    assert isinstance(cl, control.StateSpace) and ours.max() < 1
