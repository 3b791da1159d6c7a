"""The 3-D view's exaggerated deviation: the pure map, and what SceneView draws.

The expected values are computed here independently of app.view.view_geometry: the reference and the
deviation are known functions of time, so the drawn point at time t must be ref(t) + k dev(t).
"""

from __future__ import annotations

import numpy as np
import pytest

from app.view.view_geometry import exaggerated, exaggerated_at, reference_at, to_view


def ref_of(t):
    """A reference path (N, 3) NED: a climbing turn."""
    t = np.asarray(t, dtype=float)
    return np.column_stack([10 * np.sin(0.1 * t), 10 * (1 - np.cos(0.1 * t)), -0.5 * t])


def dev_of(t):
    """A deviation from it (N, 3) [m], some 0.2 m."""
    t = np.asarray(t, dtype=float)
    return 0.2 * np.column_stack([np.sin(t), np.cos(1.3 * t), 0.5 * np.sin(0.7 * t + 1)])


T = np.arange(0, 601) * 0.02  # ticks of 0.02 s, 12 s


def test_k1_returns_the_flown_positions_exactly():
    flown = ref_of(T) + dev_of(T)
    out = exaggerated(ref_of(T), flown, 1.0)
    assert out is not flown and np.array_equal(out, flown)
    gps_t = T[::20]
    out = exaggerated_at(T, ref_of(T), gps_t, flown[::20], 1)
    assert np.array_equal(out, flown[::20])


@pytest.mark.parametrize("k", [20.0, 5.0, 0.5])
def test_the_drawn_deviation_is_k_times_the_true_one(k):
    ref, flown = ref_of(T), ref_of(T) + dev_of(T)
    out = exaggerated(ref, flown, k)
    np.testing.assert_allclose(out - ref, k * dev_of(T), rtol=0, atol=1e-12)
    # the view frame (x, -y, -z) is a rotation of NED: the same picture
    np.testing.assert_allclose(to_view(out) - to_view(ref), k * to_view(dev_of(T)), rtol=0, atol=1e-12)
    # the reference itself is drawn unchanged
    assert np.array_equal(exaggerated(ref, ref, k), ref)


def test_times_are_matched():
    """Fixes at a subset of the ticks, and samples between ticks, are scaled against the reference at
    their own times: a mismatch by one tick would be off by the path's travel in 0.02 s times k."""
    k = 20.0
    gps_t = T[7::20]  # a fix every 0.4 s, from the 8th tick on
    gps_p = ref_of(gps_t) + dev_of(gps_t)
    out = exaggerated_at(T, ref_of(T), gps_t, gps_p, k)
    np.testing.assert_allclose(out, ref_of(gps_t) + k * dev_of(gps_t), rtol=0, atol=1e-12)
    wrong = ref_of(T[6::20][:len(gps_t)])  # the reference one tick early
    assert np.abs(ref_of(gps_t) + k * (gps_p - wrong) - out).max() > 0.1
    # between ticks: the reference interpolated (0.01 s off a tick: within 1e-3 m on this path)
    mid = T[:-1] + 0.01
    p = ref_of(mid) + dev_of(mid)
    np.testing.assert_allclose(exaggerated_at(T, ref_of(T), mid, p, k), ref_of(mid) + k * dev_of(mid), atol=2e-3 * k)
    # outside the reference's times: not drawn (NaN) when exaggerated, the flown point at k = 1
    out = exaggerated_at(T, ref_of(T), [-1.0, 13.0], np.ones((2, 3)), k)
    assert np.all(np.isnan(out))
    assert np.array_equal(exaggerated_at(T, ref_of(T), [-1.0, 13.0], np.ones((2, 3)), 1.0), np.ones((2, 3)))
    # at a tick, the reference sample itself
    assert np.array_equal(reference_at(T, ref_of(T), T[[3, 77]]), ref_of(T)[[3, 77]])


def test_nan_rows_stay_nan_and_shapes_must_agree():
    flown = ref_of(T[:5]) + dev_of(T[:5])
    flown[3:] = np.nan
    out = exaggerated(ref_of(T[:5]), flown, 20)
    assert np.all(np.isnan(out[3:])) and np.all(np.isfinite(out[:3]))
    with pytest.raises(ValueError, match="differ in shape"):
        exaggerated(ref_of(T[:5]), flown[:4], 20)


# -- SceneView: every drawn thing through the map --------------------------------------------------------
def fake_run(t, dev_scale=1.0, gps_every=20):
    from core.flight.simulate import SimResult

    ref = ref_of(t)
    x = np.zeros((len(t), 16))
    x[:, 6:9] = ref + dev_scale * dev_of(t)
    x[:, 9:12] = np.column_stack([0.1 * np.sin(t), 0.05 * np.cos(t), 0.1 * t])
    gps_t = t[5::gps_every]
    gps_p = ref_of(gps_t) + dev_scale * dev_of(gps_t) + 0.01
    n = len(t)
    return SimResult(t=t, x=x, u=np.zeros((n, 4)), p_ref=ref, x_e=np.zeros((n, 12)), p_E=x[:, 6:9] - ref,
                     lambda_E=np.zeros((n, 3)), alpha=np.zeros(n), segment=np.zeros(n, dtype=np.int64),
                     gps_t=gps_t, gps_p=gps_p, status="ok")


@pytest.fixture(scope="module")
def server():
    import viser

    from tests.support.servers import free_port

    s = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield s
    s.stop()


def test_scene_draws_every_path_fix_and_the_helicopter_exaggerated(server):
    from app.view.scene import DEVIATION_GAIN, SceneView, deviation_text, note_html

    run, single, base = fake_run(T), fake_run(T, 1.7, gps_every=1), fake_run(T[:400], 0.5)
    view = SceneView(server)
    k = view.k
    assert k == DEVIATION_GAIN == 20.0  # on by default
    with server.atomic():
        view.show_run(run, single)
        view.show_baseline(base)
    want = {"flown": ref_of(T) + k * dev_of(T), "single": ref_of(T) + k * 1.7 * dev_of(T),
            "baseline": ref_of(T[:400]) + k * 0.5 * dev_of(T[:400]), "reference": ref_of(T),
            "gps": ref_of(T[5::20]) + k * (dev_of(T[5::20]) + 0.01)}
    for key, w in want.items():
        np.testing.assert_allclose(view.view[key], to_view(w), atol=1e-9, err_msg=key)
    np.testing.assert_array_equal(view.times["gps"], T[5::20])
    # the helicopter at the tick set_time shows
    view.set_time(3.0)
    i = int(np.searchsorted(T, 3.0))
    np.testing.assert_allclose(view.heli.position, to_view(ref_of(T[i:i + 1]) + k * dev_of(T[i:i + 1]))[0], atol=1e-6)
    # the fits use what is drawn
    pts = view.path_points()
    for key in ("flown", "single", "gps", "baseline"):  # the drawn points themselves, not the flown ones
        assert all(np.any(np.all(pts == row, axis=1)) for row in view.view[key][[0, len(view.view[key]) // 2, -1]]), key
    assert not np.any(np.all(np.isclose(pts, to_view(run.x[len(T) // 2, 6:9])), axis=1))
    assert deviation_text(k) == "deviation from the reference x20" and "x20" in note_html(k)
    assert deviation_text(1.0) == "" and note_html(1.0) == ""

    # true scale one call away: everything as flown, the helicopter where it flew
    class Note:
        content, visible = "", True

    note = Note()
    view.set_exaggeration(1.0, note)
    assert note.visible is False
    for key, w in {"flown": run.x[:, 6:9], "single": single.x[:, 6:9], "baseline": base.x[:, 6:9],
                   "gps": run.gps_p, "reference": run.p_ref}.items():
        assert np.array_equal(view.view[key], to_view(w)), key
    np.testing.assert_allclose(view.heli.position, to_view(run.x[i, 6:9]), atol=1e-6)  # the time kept
    view.set_exaggeration(DEVIATION_GAIN, note)
    assert note.visible is True and "deviation from the reference x20" in note.content
    np.testing.assert_allclose(view.view["flown"], to_view(want["flown"]), atol=1e-9)


def test_monte_carlo_flights_are_matched_to_the_reference_at_their_times(server):
    from app.model.state import STRIDE
    from app.view.scene import SceneView

    run = fake_run(T)
    view = SceneView(server)
    ts = T[::STRIDE]
    flights = np.stack([ref_of(ts) + s * dev_of(ts) for s in (0.5, 1.0, 2.0)]).astype(np.float32)
    flights[2, 40:] = np.nan  # a flight that ended early
    with server.atomic():
        view.show_run(run)
        view.show_flights(flights)  # app.session.robustness's sampling: every STRIDE-th tick from 0
    np.testing.assert_allclose(view.flight_times(flights.shape[1]), ts, atol=1e-9)
    segs = np.asarray(view.handles["montecarlo"].points)
    want = [to_view(ref_of(ts) + 20 * s * dev_of(ts)) for s in (0.5, 1.0, 2.0)]
    want[2] = want[2][:40]
    expect = np.concatenate([np.stack([w[:-1], w[1:]], axis=1) for w in want])
    assert segs.shape == expect.shape
    np.testing.assert_allclose(segs, expect, atol=2e-5 * 20)  # float32 paths
    with server.atomic():
        view.show_flights(flights, t=ts + 0.02)  # times given: matched at those
    got = np.asarray(view.handles["montecarlo"].points)[:3]
    first = to_view(reference_at(T, run.p_ref, ts[:4] + 0.02) + 20 * (flights[0, :4] - reference_at(
        T, run.p_ref, ts[:4] + 0.02)))
    np.testing.assert_allclose(got, np.stack([first[:-1], first[1:]], axis=1), atol=1e-3)


def test_the_3d_png_export_says_when_the_view_is_exaggerated():
    """files.view_png's legend is headed by the view's scale (app.view.scene.SceneView.deviation_text): the
    legend grows by a line of dark text, the rest of the picture is the same."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401 (matplotlib is there)

    from app.view import files

    img = np.full((300, 480, 4), 255, dtype=np.uint8)
    plain = files.titled_view(img, "hop", ("reference", "multirate"))
    noted = files.titled_view(img, "hop", ("reference", "multirate"), "deviation from the reference x20")
    assert plain.shape == noted.shape == (300, 480, 3)
    changed = np.argwhere(np.any(plain != noted, axis=-1))
    assert len(changed) > 50
    assert changed[:, 0].min() > 150 and changed[:, 1].max() < 240  # in the legend, at the bottom left
    dark = lambda im: int(np.sum(np.all(im[150:, :240] < 90, axis=-1)))  # noqa: E731
    assert dark(noted) > dark(plain) + 40
    assert files.view_png(img, "hop", ("reference",), "deviation from the reference x20").startswith(b"\x89PNG")


def test_each_run_is_drawn_in_its_roles_dash():
    """app.view.scene.dashed keeps the segments in the "on" stretches of core.style.DASH: the multi-rate run
    whole, the single-rate run and the baseline each with its own share of the arc length."""
    from app.view.scene import DASH_UNIT_M, dashed
    from core import style

    x = np.linspace(0.0, 60.0, 1501)  # a 60 m line of 4 cm segments
    segs = np.stack([np.column_stack([x[:-1], 0 * x[:-1], 0 * x[:-1]]),
                     np.column_stack([x[1:], 0 * x[1:], 0 * x[1:]])], axis=1)
    assert dashed(segs, "multirate") is segs
    shares = {}
    for role in ("single", "baseline"):
        on, off = style.DASH[role]
        kept = dashed(segs, role)
        shares[role] = len(kept) / len(segs)
        assert shares[role] == pytest.approx(on / (on + off), abs=0.02)
        mid = 0.5 * (kept[:, 0, 0] + kept[:, 1, 0])  # every kept segment in an "on" stretch, computed here
        assert np.all((mid % ((on + off) * DASH_UNIT_M)) < on * DASH_UNIT_M + 1e-9)
    assert abs(shares["single"] - shares["baseline"]) > 0.1
