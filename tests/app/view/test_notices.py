"""One notification style (app.view.notices): every notification of app/ goes through notify, one title per
kind, and each closes on its own."""

from __future__ import annotations

import re

from app.view.notices import KINDS, MAX_SECONDS, MIN_SECONDS, close_after
from tests.support.paths import ROOT


def test_every_notification_of_the_app_goes_through_the_one_helper():
    calls = {p.relative_to(ROOT).as_posix(): len(re.findall(r"\badd_notification\(", p.read_text()))
             for p in (ROOT / "app").rglob("*.py")}
    assert {p: n for p, n in calls.items() if n} == {"app/view/notices.py": 1}
    users = [p for p in (ROOT / "app").rglob("*.py") if re.search(r"\bnotify\((self\.)?[\w.]*client, \"", p.read_text())]
    assert len(users) >= 5, users  # the dashboard, the session, the mission, export and budget panels
    for p in users:
        for kind in re.findall(r"\bnotify\([\w.]+, \"([^\"]+)\"", p.read_text()):
            assert kind in KINDS, (p, kind)


def test_one_title_per_kind_and_every_one_closes_by_itself():
    titles = [title for title, _color in KINDS.values()]
    assert len(set(titles)) == len(titles) and KINDS["not applied"][0] == "Not applied" \
        and KINDS["failed"][0] == "Failed"
    assert "Rejected" not in titles and "Refused" not in titles
    assert close_after("") == MIN_SECONDS and close_after("x" * 10_000) == MAX_SECONDS
    assert MIN_SECONDS < close_after("x" * 100) < close_after("x" * 200) <= MAX_SECONDS

