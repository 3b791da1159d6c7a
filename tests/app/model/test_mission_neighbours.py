"""The missions one step of a segment box away (app.model.neighbours.mission_neighbours): what the worker
flies ahead after a step of a mission box.

The steps are checked by their shown values (the box's value plus or minus its step, every other box and
segment as the panel shows them); against what the panel's own callback requests, through a real dashboard
and a raw websocket client, in tests/e2e/test_mission_neighbours_requested.py.
"""

from __future__ import annotations

import dataclasses

import pytest

from app.model.neighbours import SEGMENT_STEPS, mission_neighbours, moved_field
from app.model.state import Settings, edited_name, segment_from_fields, shown_segment_fields


def _stepped(mission, i: int, key: str, delta: float):
    """``mission`` with box ``key`` of segment ``i`` moved by ``delta`` from its shown value, every other box read
    back as shown (what the segment editor requests)."""
    fields = shown_segment_fields(mission.segments[i])
    fields[key] += delta
    segs = list(mission.segments)
    segs[i] = segment_from_fields(fields)
    return dataclasses.replace(mission, name=edited_name(mission.name), segments=tuple(segs))


@pytest.fixture()
def start():
    s = Settings.initial()
    return s.mission, s.design


@pytest.mark.parametrize("i", [0, 1, 2])
@pytest.mark.parametrize("key", ["duration", "speed", "gamma_deg", "psi_ct_deg"])
def test_the_box_stepped_last_gives_its_two_steps(start, i, key):
    m0, design = start
    m1 = _stepped(m0, i, key, SEGMENT_STEPS[key])
    assert moved_field(m1, m0) == (i, key)
    near = mission_neighbours(m1, m0, design)
    want = shown_segment_fields(m1.segments[i])[key]
    got = sorted(shown_segment_fields(n.segments[i])[key] for n in near)
    assert got == pytest.approx([want - SEGMENT_STEPS[key], want + SEGMENT_STEPS[key]], abs=1e-9)
    for n in near:
        assert n.name == m1.name and len(n.segments) == len(m1.segments)
        assert all(a == b for j, (a, b) in enumerate(zip(n.segments, m1.segments)) if j != i)
        shown, base = shown_segment_fields(n.segments[i]), shown_segment_fields(m1.segments[i])
        assert {k: v for k, v in shown.items() if k != key} == {k: v for k, v in base.items() if k != key}
    # the step back is the mission before, as the box's step builds it again
    assert _stepped(m1, i, key, -SEGMENT_STEPS[key]) in near


def test_no_steps_unless_one_box_alone_moved_by_its_step(start):
    m0, design = start
    two_boxes = _stepped(_stepped(m0, 0, "duration", 0.5), 0, "speed", 0.1)
    two_segments = _stepped(_stepped(m0, 0, "duration", 0.5), 1, "duration", 0.5)
    typed = _stepped(m0, 0, "duration", 0.3)  # a typed value, off the box's step
    added = dataclasses.replace(m0, segments=m0.segments + m0.segments[:1])
    other_speed = dataclasses.replace(_stepped(m0, 0, "duration", 0.5), design_speed=2.0)
    for m1 in (two_boxes, two_segments, typed, added, other_speed, m0):
        assert moved_field(m1, m0) is None
        assert mission_neighbours(m1, m0, design) == ()
    assert mission_neighbours(_stepped(m0, 0, "duration", 0.5), None, design) == ()


def test_a_step_past_the_box_limit_is_left_out(start):
    m0, design = start
    short = _stepped(m0, 0, "duration", 0.5 - 20.0)  # 0.5 s: one step down is 0, refused by the editor
    m1 = _stepped(short, 0, "duration", 0.5)
    near = mission_neighbours(short, m1, design)  # stepped down to 0.5 s
    assert [n.segments[0].duration for n in near] == [1.0]


def test_a_step_the_design_would_follow_is_left_out(start):
    """A step of a segment's speed changes no design (the design speed is the mission's own field); the flights
    ahead are of the design on screen, so every neighbour must keep it."""
    from app.model.state import config_following

    m0, design = start
    m1 = _stepped(m0, 1, "speed", 0.1)
    for n in mission_neighbours(m1, m0, design):
        assert config_following(n, design) == design
