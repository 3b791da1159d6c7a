"""The docs' pictures of the dashboard (the README's docs/dashboard.png, the polish pictures after-*.png) show the
page as it shows a run: docs/polish/make_screenshots.py takes each once the page's |p_E|(t) strip spans the
run and its scene is drawn (tests/e2e/browser/capture.py), and records beside it, as ``<stem>.capture.json``,
what the page showed then. Checked here: the record is of that very picture (its sha256), and the strip it
read spans the whole run of the mission it names, with axis labels a reader can tell apart."""

from __future__ import annotations

import hashlib
import json

import pytest

from tests.support.paths import ROOT

#: the pictures make_screenshots.py takes (the "before" ones are of an earlier commit's page, kept as they were)
PICTURES = ("docs/dashboard.png", "docs/polish/after-paper-ramp.png", "docs/polish/after-paper-helix.png")


def test_the_readme_shows_the_checked_picture():
    assert "](docs/dashboard.png)" in (ROOT / "README.md").read_text()
    assert "make_screenshots.py docs/polish after" in (ROOT / "docs" / "dashboard.md").read_text()


@pytest.mark.parametrize("picture", PICTURES)
def test_each_picture_shows_the_strip_over_the_whole_run(picture):
    from core.flight.mission import load_mission

    png = ROOT / picture
    record = json.loads(png.with_name(png.stem + ".capture.json").read_text())
    assert record["picture"] == png.name
    assert record["sha256"] == hashlib.sha256(png.read_bytes()).hexdigest(), "the picture was taken again without its record"
    span = load_mission(record["mission"]).duration  # the run flew its whole mission
    assert record["run_span_s"] == pytest.approx(span, rel=1e-9)
    assert record["strip_x_range"] == pytest.approx([0.0, span], abs=1e-6)  # not 0 to 1 s
    x = [float(v) for v in record["strip_x_labels"]]
    assert len(x) >= 2 and x == sorted(x) and x[0] >= 0 and x[-1] <= span and x[-1] > span / 2
    y = record["strip_y_labels"]
    assert len(y) >= 2 and len(set(y)) == len(y), y  # not "0" twice
    assert record["strip_samples"] > 100  # the run's samples, not the empty strip's two
