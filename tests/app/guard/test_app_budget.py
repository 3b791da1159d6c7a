"""The server's memory budget (app.guard.budget): one number, every bound derived from it, and each
visitor past a bound refused by name. The division is checked against its own arithmetic and the
cgroup files; the refusals against a real dashboard server driven by raw websocket clients are in
tests/e2e/test_app_budget_refusals.py."""

from __future__ import annotations

import dataclasses

import pytest

from app.guard.budget import MARGIN, MESSAGE_BYTES, MiB, budget_for, cgroup_limit_bytes
from core.errors import InputError
from tests.support.paths import ROOT


def test_the_budget_divides_the_container_and_nothing_is_left_out():
    """At the README's 2 GB with the cache on a tmpfs: the processes, the messages, the cache and every
    session's share with the workers' flights add up to the budget less its margin, and the longest flight
    with its twin fits in a share."""
    b = dataclasses.replace(budget_for(2048, 8, 1), cache_in_memory=True)
    total = b.fixed_bytes + (b.max_sessions + 2 * b.workers) * b.session_bytes
    assert total <= (1 - MARGIN) * b.total_bytes
    assert b.cache_bytes > 0 and b.messages_bytes == 64 * MESSAGE_BYTES + b.render_bytes
    assert 2 * b.flight_ticks * 354 <= b.session_bytes  # 354 bytes a tick, measured (core SimResult.nbytes)
    assert b.flight_ticks >= 3000 * 5  # the paper's ramp at the 0.01 s tick, five times over
    ample = budget_for(24_000, 8, 1)
    assert ample.flight_ticks == 200_000 and ample.session_bytes == 160 * MiB  # a big machine keeps core's limits


@pytest.mark.parametrize("mb, words", [
    (100, "--memory-budget = 100 MB is outside [256, 16777216] MB"),
    (float("nan"), "--memory-budget = nan MB is outside"),
    (1024, "leaves 0.0 MB per session for 8 sessions and 1 worker(s); the least is 8 MB: give at least"),
])
def test_a_budget_too_small_or_not_a_number_is_refused_by_name(mb, words):
    with pytest.raises(InputError) as exc:
        budget_for(mb, 8, 1)
    assert words in str(exc.value)


def test_the_cgroup_limit_is_read_from_v2_and_v1_and_no_limit_is_none(tmp_path):
    (tmp_path / "memory.max").write_text("2147483648\n")
    assert cgroup_limit_bytes(tmp_path) == 2**31
    (tmp_path / "memory.max").write_text("max\n")
    assert cgroup_limit_bytes(tmp_path) is None
    (tmp_path / "memory.max").unlink()
    (tmp_path / "memory").mkdir()
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    assert cgroup_limit_bytes(tmp_path) is None
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("1073741824\n")
    assert cgroup_limit_bytes(tmp_path) == 2**30


def test_serve_refuses_a_budget_too_small_in_one_line(capsys):
    from app.cli import main

    rc = main(["serve", "--memory-budget", "700", "--port", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "memory budget = 700 MB" in err[0], err


def test_the_docs_quote_the_division_the_code_makes():
    """docs/docker.md's start-up line and numbers, and docs/security.md's tick limit, are what budget_for gives
    for the README's container (2 GB, the cache on its /tmp tmpfs) and for 3 GB."""
    docker = " ".join((ROOT / "docs" / "docker.md").read_text().split())
    security = (ROOT / "docs" / "security.md").read_text()
    two = dataclasses.replace(budget_for(2048, 8, 1), cache_in_memory=True, source="the cgroup limit")
    three = dataclasses.replace(budget_for(3072, 8, 1), cache_in_memory=True)
    assert f"mrtrack serve: {two.describe()}" in docker
    assert f"missions of up to {two.flight_ticks:,} base ticks ({two.flight_ticks // 100} s at the 0.01 s tick" in docker
    assert (f"`--memory 3g` gives 8 sessions of {three.session_bytes / MiB:.0f} MB (flights up to "
            f"{three.flight_ticks:,} ticks)") in docker
    assert f"{two.flight_ticks // 50} s at 0.02 s" in docker
    from core.flight.mission import builtin_mission

    ramp, helix = (builtin_mission(n).duration for n in ("paper-ramp", "paper-helix"))
    assert f"the built-in missions are {ramp:g} s and {helix:g} s" in docker
    assert f"{two.flight_ticks:,} at the README's 2 GB" in security
    assert f"({two.max_connections} by default)" in security
    from app.guard.budget import CACHE_SHARE

    assert f"{100 * CACHE_SHARE:g} % of the memory budget" in security
    assert f"({two.cache_bytes / MiB:.0f} MB at 2 GB)" in security
    with pytest.raises(InputError, match="give at least 1700 MB"):
        budget_for(1024, 8, 1)
    assert "(at least 1,700 MB for the defaults)" in docker


