"""Missions: built-ins, TOML round trip, and named errors for bad missions."""

import math

import pytest

from core.errors import InputError
from core.flight.mission import BUILTIN_MISSIONS, Mission, Segment, load_mission, mission_from_toml


def test_builtin_missions_match_the_paper():
    ramp = load_mission("paper-ramp")
    assert [s.gamma for s in ramp.segments] == [0.0, math.pi / 6, 0.0]
    assert all(s.speed == 1.0 and s.duration >= 15 for s in ramp.segments)
    helix = load_mission("paper-helix")
    assert helix.design_speed == 5.0 and helix.design_yaw_rate == 0.0
    mid = helix.segments[1]
    assert (mid.kind, mid.gamma, mid.yaw_rate, mid.speed) == ("helix", 0.29, 0.26, 5.0)
    assert all(s.duration >= 15 for s in helix.segments)


def test_toml_round_trip_and_units():
    text = """
name = "climb"
design_speed = 5.0
[[segment]]
kind = "line"
duration = 15.0
speed = 5.0
[[segment]]
kind = "helix"
duration = 20.0
speed = 5.0
gamma_deg = 16.6
yaw_rate_deg = 14.9
psi_ct_deg = 10.0
"""
    m = mission_from_toml(text)
    assert m.name == "climb" and len(m.segments) == 2 and m.duration == 35.0
    h = m.segments[1]
    assert h.gamma == pytest.approx(math.radians(16.6)) and h.yaw_rate == pytest.approx(math.radians(14.9))
    assert h.psi_ct == pytest.approx(math.radians(10.0))
    again = mission_from_toml(m.to_toml())
    assert again.segments == m.segments and again.design_speed == m.design_speed
    for name in BUILTIN_MISSIONS:
        b = load_mission(name)
        assert mission_from_toml(b.to_toml()).segments == b.segments


def test_segment_lookup():
    m = load_mission("paper-ramp")
    assert [m.segment_index(t) for t in (0.0, 19.99, 20.0, 45.0, 60.0, 99.0)] == [0, 0, 1, 2, 2, 2]


@pytest.mark.parametrize(
    "text,msg",
    [
        ('name = "x"\n', "no \\[\\[segment\\]\\] tables"),
        ('[[segment]]\nkind = "spiral"\nduration = 5.0\nspeed = 1.0\n', "kind 'spiral' is unknown"),
        ('[[segment]]\nkind = "line"\nduration = 0.0\nspeed = 1.0\n', "duration = 0.0 s must be positive"),
        ('[[segment]]\nkind = "line"\nduration = -3\nspeed = 1.0\n', "duration = -3.0 s must be positive"),
        ('[[segment]]\nkind = "line"\nspeed = 1.0\n', "lacks 'duration'"),
        ('[[segment]]\nkind = "line"\nduration = 5\nspeed = 1\ncolour = 3\n', "unknown key 'colour'"),
        ("[[segment]\n", "not valid TOML"),
    ],
)
def test_bad_missions_are_named(text, msg):
    with pytest.raises(InputError, match=msg):
        mission_from_toml(text)


def test_empty_mission_and_out_of_range_gamma():
    with pytest.raises(InputError, match="has no segments"):
        Mission("empty", (), design_speed=1.0)
    m = Mission("steep", (Segment("line", 20.0, 1.0, gamma=math.radians(60)),), design_speed=1.0)
    with pytest.raises(InputError, match="segment 1: flight-path angle 60 deg is outside the designed range -50..50 deg"):
        m.check_alpha_range(math.radians(-50), math.radians(50))


def test_unknown_builtin_or_missing_file():
    with pytest.raises(InputError, match="neither a built-in"):
        load_mission("no-such-mission")


SEG = '[[segment]]\nkind = "line"\nduration = 10.0\nspeed = 1.0\n'


@pytest.mark.parametrize("text, msg", [
    ('name = "x"\nsegment = [1, 2]\n', r"no \[\[segment\]\] tables \(segment = \[1, 2\]\)"),
    ('design_speed = "fast"\n' + SEG, "design_speed = 'fast' must be a number"),
    ('design_sped = 1.0\n' + SEG, "unknown key 'design_sped': did you mean design_speed\\?"),
    ('nmae = "x"\n' + SEG, "unknown key 'nmae': did you mean name\\?"),
    (SEG.replace("speed = 1.0", "sped = 1.0"), "segment 1: unknown key 'sped': did you mean speed\\?"),
    (SEG.replace("10.0", "1e12"), "segment duration = 1e\\+12 s exceeds the mission limit of 1800 s"),
    (SEG.replace("10.0", "true"), "duration = True must be a number"),
    (SEG.replace("10.0", '"10"'), "duration = '10' must be a number"),
    (SEG.replace('"line"', "3"), "kind = 3 must be"),
    (SEG * 51, "51 segments: the limit is 50"),
    (SEG.replace("10.0", "1000.0") * 2, "lasts 2000.0 s: the limit is 1800 s \\(30 minutes\\) in total"),
    ('name = "' + "n" * 200 + '"\n' + SEG, "mission name of 200 characters exceeds the limit of 120"),
    ("name = 3\n" + SEG, "name = 3 must be a string"),
])
def test_bad_files_give_one_named_error(text, msg):
    with pytest.raises(InputError, match=msg):
        mission_from_toml(text)


def test_a_binary_file_is_refused_as_such(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(InputError, match="not UTF-8 text"):
        load_mission(str(p))
    p.write_bytes(b'name = "a\x00b"\n' + SEG.encode())
    with pytest.raises(InputError, match="NUL bytes"):
        load_mission(str(p))
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 200_000)
    with pytest.raises(InputError, match="200000 bytes exceed the limit of 100000 bytes"):
        load_mission(str(big))


def test_builtin_mission_never_reads_a_path(tmp_path):
    from core.flight.mission import builtin_mission

    p = tmp_path / "m.toml"
    p.write_text(SEG)
    assert load_mission(str(p)).duration == 10.0  # the command line may name a file ...
    with pytest.raises(InputError, match="is not a built-in mission"):
        builtin_mission(str(p))  # ... a browser may not
    assert builtin_mission("paper-helix") == load_mission("paper-helix")


def test_a_name_with_quotes_survives_the_toml_round_trip():
    m = Mission('a "quoted" name\\n = 1', (Segment("line", 5.0, 1.0),), design_speed=1.0)
    assert mission_from_toml(m.to_toml()).name == m.name
