"""The per-autopilot storage table against facts written out here from the real SITLs' downloads
(ArduCopter 4.7.0-dev, PX4 SIH), and read-back comparison that misses no field."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from gcs_planner.mission.items import MissionItem
from gcs_planner.vehicle import stored as st

NAN = math.nan
README = Path(__file__).resolve().parents[2] / "README.md"


def item(
    command: int, frame: int = 3, p=(0.0, 0.0, 0.0, 0.0), x=2.8167, y=101.5012, z=25.0, **kw
) -> MissionItem:
    return MissionItem(seq=kw.pop("seq", 1), frame=frame, command=command, param1=p[0], param2=p[1],
                       param3=p[2], param4=p[3], x=x, y=y, z=z, **kw)  # fmt: skip


def got(sent: MissionItem, dialect: str) -> dict:
    return st.stored(st.wire(sent), dialect)  # type: ignore[arg-type]


# (dialect, sent item, {field: value the real vehicle gave back}) — from the probes' downloads
FACTS = [
    ("ardupilot", item(22, p=(0, 0, 0, NAN)), {"param4": 0.0, "frame": 3}),
    ("ardupilot", item(22, p=(15, 1, 2, 90)), {"param1": 15.0, "param2": 0.0, "param3": 0.0, "param4": 0.0}),
    ("ardupilot", item(16, p=(2, 2, 0, 0)), {"param1": 2.0, "param2": 0.0}),
    ("ardupilot", item(16, p=(2.5, 5, 3, 45)), {"param1": 2.0, "param2": 0.0, "param3": 0.0, "param4": 0.0}),
    ("ardupilot", item(16, p=(300, 0, 0, 0)), {"param1": 300.0}),
    ("ardupilot", item(21, p=(5, 1, 3, 90)), {"param1": 5.0, "param2": 0.0, "param3": 0.0, "param4": 1.0}),
    ("ardupilot", item(17, p=(1, 2, 30, 90)), {"param1": 0.0, "param2": 0.0, "param3": 30.0, "param4": 0.0}),
    (
        "ardupilot",
        item(20, frame=2, p=(1, 1, 1, 1), x=5, y=6, z=7),
        {"frame": 0, "param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0, "x": 0, "y": 0, "z": 0.0},
    ),
    (
        "ardupilot",
        item(178, frame=2, p=(0, 3.5, 50, 1), x=5, y=6, z=7),
        {"frame": 0, "param2": 3.5, "param3": 50.0, "param4": 0.0, "x": 0, "y": 0, "z": 0.0},
    ),
    (
        "ardupilot",
        item(205, frame=2, p=(-90, 0, 0, 0), x=0, y=0, z=3),
        {"frame": 0, "param1": -90.0, "z": 2.0},
    ),
    ("ardupilot", item(203, frame=2, p=(1, 1, 1, 1), x=1, y=2, z=3), {"frame": 0, "x": 1, "y": 2, "z": 0.0}),
    ("ardupilot", item(16, frame=6), {"frame": 3}),
    ("ardupilot", item(16, frame=5), {"frame": 0}),
    ("ardupilot", item(16, autocontinue=0), {"autocontinue": 1}),
    (
        "ardupilot",
        item(5002, frame=0, p=(4, 7, 0, 0), z=5, mission_type=1, autocontinue=1),
        {"frame": 0, "param1": 4.0, "param2": 0.0, "z": 0.0, "autocontinue": 0},
    ),
    (
        "ardupilot",
        item(5100, frame=6, p=(NAN, 0, 0, 0), mission_type=2, autocontinue=1),
        {"frame": 3, "param1": 0.0, "autocontinue": 0},
    ),
    ("px4", item(22, p=(15, 1, 2, NAN)), {"frame": 6, "param1": 0.0, "param2": 0.0, "param3": 0.0}),
    (
        "px4",
        item(16, p=(2.5, 5, 3, 45)),
        {"frame": 6, "param1": 2.5, "param2": 5.0, "param3": 0.0, "param4": 45.0},
    ),
    ("px4", item(16, p=(0, 0, 0, -30)), {"frame": 6, "param4": 330.0}),
    (
        "px4",
        item(21, p=(5, 1, 3, 90)),
        {"frame": 6, "param1": 0.0, "param2": 1.0, "param3": 0.0, "param4": 90.0},
    ),
    ("px4", item(21, p=(0, NAN, 0, 0)), {"frame": 6, "param2": 0.0}),
    (
        "px4",
        item(17, p=(1, 2, 30, 90)),
        {"frame": 6, "param1": 0.0, "param2": 0.0, "param3": 30.0, "param4": 90.0},
    ),
    ("px4", item(20, frame=2, p=(1, 1, 1, 1), x=5, y=6, z=7), {"frame": 2, "param1": 1.0, "x": 5, "z": 7.0}),
    ("px4", item(178, frame=2, p=(1, 4, -1, 0)), {"frame": 2, "param2": 4.0, "param3": -1.0}),
    ("px4", item(1000, frame=2, p=(-90, 0, NAN, NAN)), {"frame": 2, "param1": -90.0}),
    ("px4", item(16, frame=0), {"frame": 5}),
    ("px4", item(16, frame=6), {"frame": 6}),
    ("px4", item(16, autocontinue=0), {"frame": 6, "autocontinue": 0}),
    (
        "px4",
        item(5001, frame=0, p=(4, 7, 0, 0), mission_type=1, autocontinue=1),
        {"frame": 5, "param2": 0.0, "autocontinue": 0},
    ),
    ("px4", item(5100, frame=3, p=(NAN, 0, 0, 0), mission_type=2), {"frame": 6, "param1": 0.0}),
]


@pytest.mark.parametrize(("dialect", "sent", "facts"), FACTS)
def test_storage_matches_the_real_autopilots(dialect, sent, facts):
    out = got(sent, dialect)
    for name, value in facts.items():
        assert st.same_value(name, out[name], value), (name, out[name], value)
    # and nothing else moved: every field the facts do not name is what was sent
    w = st.wire(sent)
    for name in st.COMPARED:
        if name not in facts:
            assert st.same_value(name, out[name], w[name]), name


def test_nan_kept_where_the_vehicle_keeps_it():
    out = got(item(22, p=(0, 0, 0, NAN)), "px4")
    assert math.isnan(out["param4"])


def test_ardupilot_home_slot_compares_command_and_frame_only():
    home = item(16, frame=0, seq=0, z=12.0, current=1)
    vehicle = dict(st.wire(home), x=st.wire(home)["x"] + 37, z=12.1)
    assert st.differences("mission", [home], [vehicle], "ardupilot") == []
    assert st.differences("mission", [home], [dict(vehicle, command=22)], "ardupilot")
    assert st.differences("mission", [home], [vehicle], "px4")  # PX4 has no home slot


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
@pytest.mark.parametrize("mission_type", [0, 1, 2])
def test_every_compared_field_is_checked(dialect, mission_type):
    command = {0: 16, 1: 5002, 2: 5100}[mission_type]
    sent = item(
        command, frame=0 if mission_type == 1 else 3, p=(2, 0, 0, 0), seq=3, mission_type=mission_type
    )
    good = got(sent, dialect)
    assert st.differences("x", [sent], [good], dialect) == []
    for name in st.COMPARED:
        for step in (1, -1):  # a field a little larger or smaller than stored
            bad = dict(good)
            bad[name] = (bad[name] + step) if math.isfinite(bad[name]) else 1.0
            lines = st.differences("x", [sent], [bad], dialect)
            assert len(lines) == 1 and f"item 3: {name}" in lines[0], (name, step, lines)
    assert st.differences("x", [sent, sent], [good], dialect)[0] == "x: sent 2 items, vehicle holds 1"
    assert st.differences("x", [sent], [good, good], dialect)[0] == "x: sent 1 items, vehicle holds 2"


@pytest.mark.parametrize("mission_type", [1, 2])
def test_seq_0_of_fence_and_rally_is_compared_in_full_on_ardupilot(mission_type):
    """Only the mission's seq 0 is ArduCopter's home; a fence or rally item 0 is a plain item."""
    sent = item(5002 if mission_type == 1 else 5100, frame=0, seq=0, mission_type=mission_type)
    bad = dict(got(sent, "ardupilot"), x=st.wire(sent)["x"] + 37)
    assert st.differences("fence", [sent], [bad], "ardupilot") == [
        f"fence item 0: x (latitude degE7) expected {st.wire(sent)['x']!r}, vehicle has {bad['x']!r}"
    ]


def test_a_nan_the_vehicle_keeps_must_come_back_nan():
    sent = item(22, p=(0, 0, 0, NAN), seq=0)  # PX4 keeps the takeoff's NaN yaw
    assert st.differences("mission", [sent], [dict(got(sent, "px4"), param4=0.0)], "px4") == [
        "mission item 0: param4 expected nan, vehicle has 0.0"
    ]
    assert st.differences("mission", [sent], [got(sent, "px4")], "px4") == []


def test_a_rewritten_field_is_named_with_what_was_sent():
    sent = item(16, p=(2, 2, 0, 0))
    lines = st.differences("mission", [sent], [dict(got(sent, "ardupilot"), param2=2.0)], "ardupilot")
    assert lines == ["mission item 1: param2 expected 0 (sent 2.0), vehicle has 2.0"]


def test_only_the_hold_cut_is_lossy():
    assert st.lossy(item(16, p=(2.5, 2, 0, 0)), "ardupilot") == [
        "param1 2.5 s would be stored as 2 s (whole seconds)"
    ]
    assert st.lossy(item(16, p=(3, 2, 0, 45)), "ardupilot") == []
    assert st.lossy(item(16, p=(2.5, 2, 0, 0)), "px4") == []
    assert st.lossy(item(16, p=(-2.5, 2, 0, 0)), "ardupilot") == [
        "param1 -2.5 s would be stored as -2 s (whole seconds)"
    ]


def test_readme_quotes_the_table():
    text = README.read_text()
    table = st.markdown_table()
    assert f"\n{table}\n\n" in text, "README's Mission files table differs from vehicle/stored.py"
    for _dialect, command in st.COMMANDS:  # a row for every command a rule names
        assert f"\n| {command} " in table, command
    assert re.search(r"\| 16 NAV_WAYPOINT \|", text)
