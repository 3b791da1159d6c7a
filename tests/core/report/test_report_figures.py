"""The figures' data and layout: what is drawn is the run's numbers, in core.style's
colours; the GPS fixes are drawn below the lines; legends sit outside the data; Table 1 is normalized."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

from core import style
from core.report import figures as report  # noqa: E402


def drawn(fig):
    """``fig`` laid out and drawn by Agg (report's figures carry no pyplot canvas); its renderer."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def a_run(seed: int = 0, n: int = 400) -> SimpleNamespace:
    """The arrays a SimResult carries that the figures read (a climbing line with a wobble)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 20.0, n)
    x = rng.normal(size=(n, 16)) * 0.1
    x[:, 6], x[:, 7], x[:, 8] = t, 0.3 * np.sin(t), -0.2 * t  # north, east, down
    p_ref = np.column_stack([t, np.zeros(n), -0.2 * t])
    return SimpleNamespace(t=t, x=x, u=rng.normal(size=(n, 4)) * 0.01, p_E=x[:, 6:9] - p_ref,
                           lambda_E=rng.normal(size=(n, 3)) * 0.01, p_ref=p_ref, gps_p=p_ref[::20] + 0.05)


def test_run_figure_draws_the_runs_arrays_in_the_scheme():
    run, single = a_run(0), a_run(1)
    fig = report.run_figure(run, single, "title")
    renderer = drawn(fig)
    ax3 = [ax for ax in fig.axes if ax.name == "3d"][0]
    lines = {ln.get_label(): ln for ln in ax3.get_lines()}
    for label, r, role in (("flown (multi-rate)", run, "multirate"), ("flown (single-rate)", single, "single")):
        xs, ys, zs = lines[label].get_data_3d()
        np.testing.assert_array_equal(xs, r.x[:, 6])
        np.testing.assert_array_equal(ys, r.x[:, 7])
        np.testing.assert_array_equal(zs, -r.x[:, 8])  # up = -down
        assert to_hex(lines[label].get_color()) == style.hex_color(role)
    ref = lines[style.LABELS["reference"]]
    np.testing.assert_array_equal(ref.get_data_3d()[2], -run.p_ref[:, 2])
    assert to_hex(ref.get_color()) == style.hex_color("reference")
    (dots,) = ax3.collections
    np.testing.assert_allclose(np.asarray(dots._offsets3d).T, run.gps_p * [1, 1, -1])
    # the fixes are hollow and below every line, so the paths stay visible through them
    assert dots.get_zorder() < min(ln.get_zorder() for ln in ax3.get_lines())
    assert len(dots.get_facecolors()) == 0 or np.all(dots.get_facecolors()[:, 3] == 0)
    assert to_hex(dots.get_edgecolors()[0][:3]) == style.hex_color("gps")
    # every time-history legend lies right of its panel: it covers no data
    for ax in fig.axes:
        if ax.name == "3d":
            continue
        leg, box = ax.get_legend().get_window_extent(renderer), ax.get_window_extent(renderer)
        assert leg.x0 >= box.x1 - 1e-6, ax.get_ylabel()
        assert leg.x1 <= fig.bbox.x1 + 1e-6  # and inside the figure
        # and the panel's lines are the run's samples
        t, series = dict((title, (tt, s)) for title, tt, s in report.time_series(run))[ax.get_ylabel()]
        for line, (_, y) in zip(ax.get_lines(), series):
            np.testing.assert_array_equal(line.get_xdata(), t)
            np.testing.assert_array_equal(line.get_ydata(), y)
        # the single-rate run: each channel's twin in that channel's colour, dashed, and one legend entry for
        # the run (a dashed line of no channel's colour); the channels in none of a role's colours
        ours, twin, entry = ax.get_lines()[:len(series)], ax.get_lines()[len(series):-1], ax.get_lines()[-1]
        assert len(twin) == len(series)
        for mine, other, (_, y) in zip(ours, twin, dict((title, s) for title, _, s in report.time_series(single))[
                ax.get_ylabel()]):
            assert other.get_color() == mine.get_color() and other.get_linestyle() == "--"
            np.testing.assert_array_equal(other.get_ydata(), y)
        assert len(entry.get_xdata()) == 0 and entry.get_linestyle() == "--"
        assert to_hex(entry.get_color()) not in {to_hex(ln.get_color()) for ln in ours}
        assert [t.get_text() for t in ax.get_legend().get_texts()][len(series):] == ["single-rate"]
        assert not {to_hex(ln.get_color()) for ln in ours} & {style.hex_color(r) for r in style.RGB}


def test_run_figure_shows_the_whole_3d_box_and_its_labels():
    """The 3-D panel of a run's figure (the dashboard's Fig. 6 export) is not cut at the figure's edge: the
    panel's drawn extent, its axis labels and its legend lie within the figure, the legend off the box, and
    the PNG's outer rows and columns are background."""
    import io

    import matplotlib.image as mpimg

    from app.view.files import figure_bytes

    run, single = a_run(0), a_run(1)
    fig = report.run_figure(run, single, "title")
    renderer = drawn(fig)
    ax3 = [ax for ax in fig.axes if ax.name == "3d"][0]
    inside = fig.bbox.padded(1e-6)
    boxes = [("the 3-D panel", ax3.get_tightbbox(renderer)), ("its legend", ax3.get_legend().get_window_extent(renderer))]
    boxes += [(label.get_text(), label.get_window_extent(renderer))
              for label in (ax3.xaxis.label, ax3.yaxis.label, ax3.zaxis.label)]
    for what, box in boxes:
        assert inside.x0 <= box.x0 and box.x1 <= inside.x1 and inside.y0 <= box.y0 and box.y1 <= inside.y1, (what, box)
    assert ax3.get_legend().get_window_extent(renderer).x0 >= ax3.get_window_extent(renderer).x1 - 1e-6
    img = mpimg.imread(io.BytesIO(figure_bytes(run, "png", "title", single)))[..., :3]
    border = np.concatenate([img[:3].reshape(-1, 3), img[-3:].reshape(-1, 3), img[:, :3].reshape(-1, 3),
                             img[:, -3:].reshape(-1, 3)])
    assert np.all(border > 0.99), f"{np.sum(np.any(border <= 0.99, axis=1))} drawn pixels on the PNG's edge"


def test_table1_figure_is_normalized_with_the_legend_off_the_data():
    h2 = [0.7, 0.72, 0.8, 0.88, 0.96]
    paper = [1.9, 1.95, 2.1, 2.4, 2.9]
    t1 = {"t_sp": [0.02, 0.04, 0.1, 0.2, 0.4], "h2": h2, "h2_normalized": [v / h2[0] for v in h2],
          "paper_h2": paper, "ratio_last_first": h2[-1] / h2[0], "paper_ratio_last_first": paper[-1] / paper[0]}
    fig = report.table1_figure(t1)
    renderer = drawn(fig)
    (ax,) = fig.axes
    ours, theirs = ax.get_lines()
    np.testing.assert_allclose(ours.get_ydata(), np.array(h2) / 0.7)
    np.testing.assert_allclose(theirs.get_ydata(), np.array(paper) / 1.9)
    assert ours.get_ydata()[0] == theirs.get_ydata()[0] == pytest.approx(1.0)
    np.testing.assert_array_equal(ours.get_xdata(), t1["t_sp"])
    leg, box = fig.legends[0].get_window_extent(renderer), ax.get_window_extent(renderer)
    assert leg.y1 <= box.y0 + 1e-6  # below the axes
    assert "1.371" in ax.get_title() and "(paper 1.526)" in ax.get_title()


def test_a_mission_name_with_matplotlib_math_is_drawn_as_written():
    """Exports title figures with the mission's name: ``$\\frac{1}{$`` (unbalanced mathtext) once made
    every image export of the tab fail; it is drawn as plain text now, in each export's own function."""
    import numpy as np

    from app.view import files
    from core.flight.mission import builtin_mission
    from core.flight.simulate import SimSettings, simulate
    from core.rotorcraft.design import DesignConfig, design_family

    name = "$\\frac{1}{$ \x1b[2J"
    run = simulate(design_family(DesignConfig()), builtin_mission("paper-ramp"), SimSettings())
    for fmt in ("png", "pdf"):
        assert len(files.figure_bytes(run, fmt, f"{name}: GPS every 0.4 s")) > 10_000
    png = files.view_png(np.full((200, 320, 4), 255, dtype=np.uint8), name, ("reference", "multirate"))
    assert png.startswith(b"\x89PNG")
