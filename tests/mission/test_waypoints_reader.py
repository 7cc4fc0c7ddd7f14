"""The .waypoints reader at its edges, from the mutation run of waypoints.py: every check it makes
on a row (columns, numbers, index, CURRENT WP / AUTOCONTINUE, frame and command, lat/lon range)
exactly at the limit and one step past it, the home row's commands, and the messages that name
the line and the values. Files are written here by hand in the QGC WPL 110 layout."""

from __future__ import annotations

import math

import pytest

from gcs_planner.errors import MissionFileError
from gcs_planner.mission.waypoints import read_waypoints

HEADER = "QGC WPL 110"


def row(*cols: object) -> str:
    return "\t".join(str(c) for c in cols)


def home(command: int = 16) -> str:
    return row(0, 1, 0, command, 0, 0, 0, 0, 2.8, 101.5, 12.0, 1)


def wp(seq: int, lat: float = 2.81, lon: float = 101.51, *, current: int = 0, frame: int = 3,
       command: int = 16, auto: int = 1, p2: float = 0.0) -> str:  # fmt: skip
    return row(seq, current, frame, command, 0, p2, 0, 0, lat, lon, 20.0, auto)


def text(*rows: str) -> str:
    return "\n".join([HEADER, *rows]) + "\n"


@pytest.mark.parametrize(("lat", "lon"), [(90, 0), (-90, 0), (0, 180), (0, -180)])
def test_the_poles_and_the_antimeridian_are_positions(lat: float, lon: float) -> None:
    m = read_waypoints(text(home(), wp(1, lat, lon)))
    assert (m.items[1].x, m.items[1].y) == (lat, lon)


@pytest.mark.parametrize(
    ("lat", "lon"), [(90.0001, 0), (-90.0001, 0), (0, 180.0001), (0, -180.0001), (math.nan, 0), (0, math.inf)]
)
def test_a_position_off_the_globe_is_refused_naming_the_line_and_both_values(lat: float, lon: float) -> None:
    with pytest.raises(MissionFileError) as err:
        read_waypoints(text(home(), wp(1, lat, lon)))
    assert str(err.value) == f".waypoints line 3: invalid lat/lon ({lat}, {lon})"


def test_a_mission_frame_row_may_carry_any_position() -> None:
    m = read_waypoints(text(home(), wp(1, 0, 999, frame=2, command=178, p2=7.5)))
    assert m.items[1].y == 999 and m.cruise_speed_m_s == 7.5


@pytest.mark.parametrize("n", [11, 13])
def test_a_row_of_other_than_twelve_columns_is_refused(n: int) -> None:
    cols = wp(1).split("\t")
    bad = "\t".join([*cols, "0"][:n])
    with pytest.raises(
        MissionFileError, match=rf"^\.waypoints line 3: expected 12 tab-separated columns, found {n}$"
    ):
        read_waypoints(text(home(), bad))


def test_space_separated_columns_are_read_too() -> None:
    m = read_waypoints(text(home(), wp(1).replace("\t", "  ")))
    assert len(m.items) == 2 and m.items[1].x == 2.81


@pytest.mark.parametrize(
    "kw", [{"current": 2}, {"current": -1}, {"auto": 2}, {"auto": -1}, {"frame": -1}, {"command": -1}]
)
def test_flags_frame_and_command_out_of_range_are_refused(kw: dict[str, int]) -> None:
    with pytest.raises(
        MissionFileError, match=r"^\.waypoints line 3: CURRENT WP/AUTOCONTINUE must be 0 or 1"
    ):
        read_waypoints(text(home(), wp(1, **kw)))


@pytest.mark.parametrize("kw", [{"current": 1}, {"auto": 0}, {"frame": 0}, {"command": 0}])
def test_flags_frame_and_command_at_their_limits_are_read(kw: dict[str, int]) -> None:
    it = read_waypoints(text(home(), wp(1, **kw))).items[1]
    assert it.autocontinue == kw.get("auto", 1) and it.frame == kw.get("frame", 3)
    assert it.command == kw.get("command", 16) and it.current == 0  # only item 0 is current


def test_rows_out_of_order_are_refused_naming_the_index() -> None:
    with pytest.raises(MissionFileError, match=r"^\.waypoints line 4: INDEX is 1, expected 2$"):
        read_waypoints(text(home(), wp(1), wp(1)))


@pytest.mark.parametrize("command", [0, 16])
def test_home_may_be_command_0_or_16_and_is_kept_as_a_waypoint_at_seq_0(command: int) -> None:
    m = read_waypoints(text(home(command), wp(1)))
    assert (m.items[0].seq, m.items[0].command, m.items[0].current) == (0, 16, 1)
    assert (m.home_lat, m.home_lon, m.home_amsl_m) == (2.8, 101.5, 12.0)
    assert [it.seq for it in m.items] == [0, 1]


@pytest.mark.parametrize("command", [1, 2, 22])
def test_another_command_in_the_home_row_is_refused(command: int) -> None:
    with pytest.raises(
        MissionFileError, match=rf"^\.waypoints row 0 must be the home waypoint, found command {command}$"
    ):
        read_waypoints(text(home(command), wp(1)))


def test_px4_takes_the_rows_after_home_numbered_from_0() -> None:
    m = read_waypoints(text(home(), wp(1), wp(2)), "px4")
    assert [it.seq for it in m.items] == [0, 1] and m.items[0].current == 1 and m.items[1].current == 0
    assert m.dialect == "px4" and m.home_lat == 2.8


def test_a_file_without_the_header_names_its_first_line() -> None:
    with pytest.raises(MissionFileError) as err:
        read_waypoints("x" * 50 + "\n" + home())
    assert str(err.value) == f"not a .waypoints file: first line is {'x' * 40!r}, expected {HEADER!r}"


def test_no_cruise_speed_without_a_speed_item() -> None:
    assert read_waypoints(text(home(), wp(1))).cruise_speed_m_s == 0.0


def test_a_row_ending_in_a_tab_is_read_as_pymavlink_reads_it(tmp_path) -> None:
    from pymavlink import mavwp

    data = text(home(), wp(1) + "\t")  # 13 tab-separated fields, the last empty: 12 columns
    path = tmp_path / "m.waypoints"
    path.write_text(data)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 2
    it = read_waypoints(data).items[1]
    ref = loader.wp(1)
    fields = ("seq", "frame", "command", "autocontinue")
    assert [getattr(it, f) for f in fields] == [getattr(ref, f) for f in fields]
    assert (it.x, it.y, it.z) == (2.81, 101.51, 20.0) == (ref.x, ref.y, ref.z)


def test_an_empty_column_is_a_column_that_is_not_a_number() -> None:
    cols = wp(1).split("\t")
    cols[6] = ""  # still 12 tab-separated columns
    with pytest.raises(MissionFileError, match=r"^\.waypoints line 3: a column is not a number$"):
        read_waypoints(text(home(), "\t".join(cols)))


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_the_writer_marks_only_row_0_current_as_pymavlink_reads_it(tmp_path, autopilot: str) -> None:
    from missionkit import sample_route
    from pymavlink import mavwp

    from gcs_planner.mission import MissionOptions, build_mission
    from gcs_planner.mission.waypoints import write_waypoints

    path = tmp_path / "m.waypoints"
    path.write_text(write_waypoints(build_mission(sample_route(), MissionOptions(), autopilot)))  # type: ignore[arg-type]
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(path))
    assert n > 5 and [loader.wp(i).current for i in range(n)] == [1] + [0] * (n - 1)


def test_the_cruise_speed_is_the_speed_items_not_another_commands_param2() -> None:
    shots = wp(1, frame=2, command=2000, p2=3.0)  # IMAGE_START_CAPTURE: param2 is the interval (s)
    assert read_waypoints(text(home(), shots)).cruise_speed_m_s == 0.0
    speed = wp(2, frame=2, command=178, p2=7.0)
    assert read_waypoints(text(home(), shots, speed)).cruise_speed_m_s == 7.0
