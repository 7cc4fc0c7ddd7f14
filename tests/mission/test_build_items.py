"""build_mission item by item against missions written out by hand, from the MAVLink command
numbers and the conventions QGC and Mission Planner write (not from the build code's constants).

Rows: (frame, command, current, autocontinue, param1..4, x, y, z) with x/y as sent in
MISSION_ITEM_INT (degE7 for global frames, the raw number for frame 2); NaN written as NAN.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from missionkit import CHECKPOINTS, CORNERS, HOME, sample_route

from gcs_planner.mission import MissionOptions, build_mission, mission_items_fence
from gcs_planner.mission.build import mission_items_rally
from gcs_planner.mission.items import FenceCircle, FencePolygon, RallyPoint

NAN = "nan"
FINISH = (2.8995, 101.6990)  # sample_route(finish_is_start=False)
ALT, SPEED, AMSL = 25.0, 4.5, 41.37


def e7(deg: float) -> int:
    return round(deg * 1e7)


def row(it) -> tuple:
    params = tuple(NAN if math.isnan(p) else p for p in it.params)
    return (it.frame, it.command, it.current, it.autocontinue, *params, it.x_int, it.y_int, round(it.z, 4))


def at(point, z: float = ALT) -> tuple[int, int, float]:
    return e7(point[0]), e7(point[1]), z


def rows(mission) -> list[tuple]:
    assert [it.seq for it in mission.items] == list(range(len(mission.items)))
    assert all(it.mission_type == 0 for it in mission.items)
    return [row(it) for it in mission.items]


P1, P2, P3 = ((lat, lon) for _, lat, lon in CHECKPOINTS)


def test_px4_open_path_with_photos_and_gimbal_lands_at_the_finish() -> None:
    opts = MissionOptions(hold_s=2.5, camera="photo", gimbal_pitch_deg=-45.0)
    m = build_mission(sample_route(finish_is_start=False), opts, "px4")
    photo = (2, 2000, 0, 1, 0.0, 0.0, 1.0, 0.0, 0, 0, 0.0)  # IMAGE_START_CAPTURE: all cameras, 1 image
    assert rows(m) == [
        (3, 22, 1, 1, 0.0, 0.0, 0.0, NAN, *at(HOME)),  # takeoff above home, heading free
        (2, 178, 0, 1, 1.0, SPEED, -1.0, 0.0, 0, 0, 0.0),  # ground speed, throttle unchanged
        (2, 1000, 0, 1, -45.0, 0.0, NAN, NAN, 0, 0, 0.0),  # GIMBAL_MANAGER_PITCHYAW
        (3, 16, 0, 1, 0.0, 2.0, 0.0, NAN, *at(CORNERS[0])),  # fly-through, PX4's 2 m acceptance
        (3, 16, 0, 1, 2.5, 2.0, 0.0, NAN, *at(P1)),
        photo,
        (3, 16, 0, 1, 2.5, 2.0, 0.0, NAN, *at(P2)),
        photo,
        (3, 16, 0, 1, 0.0, 2.0, 0.0, NAN, *at(CORNERS[1])),
        (3, 16, 0, 1, 2.5, 2.0, 0.0, NAN, *at(P3)),
        photo,
        (3, 16, 0, 1, 0.0, 2.0, 0.0, NAN, *at(FINISH)),  # the finish flown to, then
        (3, 21, 0, 1, 0.0, 0.0, 0.0, NAN, *at(FINISH, 0.0)),  # land there
    ]
    assert (m.dialect, m.home_lat, m.home_lon) == ("px4", HOME[0], HOME[1])
    assert m.cruise_speed_m_s == SPEED and m.home_amsl_m == pytest.approx(AMSL, abs=1e-5)


def test_ardupilot_open_path_with_photos_and_gimbal_lands_at_the_finish() -> None:
    opts = MissionOptions(hold_s=2.5, camera="photo", gimbal_pitch_deg=-45.0, acceptance_radius_m=3.0)
    m = build_mission(sample_route(finish_is_start=False), opts, "ardupilot")
    photo = (2, 203, 0, 1, 0.0, 0.0, 0.0, 0.0, 1, 0, 0.0)  # DIGICAM_CONTROL, param5 shoot = 1
    assert rows(m) == [
        (0, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, *at(HOME, AMSL)),  # the home slot, AMSL
        (3, 22, 0, 1, 0.0, 0.0, 0.0, NAN, *at(HOME)),
        (2, 178, 0, 1, 1.0, SPEED, -1.0, 0.0, 0, 0, 0.0),
        (2, 205, 0, 1, -45.0, 0.0, 0.0, 0.0, 0, 0, 2.0),  # MOUNT_CONTROL, mode MAVLINK_TARGETING
        (3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, *at(CORNERS[0])),  # no acceptance radius, yaw 0
        (3, 16, 0, 1, 3.0, 0.0, 0.0, 0.0, *at(P1)),  # 2.5 s held as 3: whole seconds
        photo,
        (3, 16, 0, 1, 3.0, 0.0, 0.0, 0.0, *at(P2)),
        photo,
        (3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, *at(CORNERS[1])),
        (3, 16, 0, 1, 3.0, 0.0, 0.0, 0.0, *at(P3)),
        photo,
        (3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, *at(FINISH)),
        (3, 21, 0, 1, 0.0, 0.0, 0.0, 0.0, *at(FINISH, 0.0)),
    ]
    assert m.home_amsl_m == pytest.approx(AMSL, abs=1e-5)


def test_px4_closed_tour_without_camera_returns_to_launch() -> None:
    m = build_mission(sample_route(finish_is_start=True), MissionOptions(), "px4")
    assert rows(m) == [
        (3, 22, 1, 1, 0.0, 0.0, 0.0, NAN, *at(HOME)),
        (2, 178, 0, 1, 1.0, SPEED, -1.0, 0.0, 0, 0, 0.0),
        (3, 16, 0, 1, 0.0, 2.0, 0.0, NAN, *at(CORNERS[0])),
        (3, 16, 0, 1, 2.0, 2.0, 0.0, NAN, *at(P1)),  # the default 2 s stop, no photo item
        (3, 16, 0, 1, 2.0, 2.0, 0.0, NAN, *at(P2)),
        (3, 16, 0, 1, 0.0, 2.0, 0.0, NAN, *at(CORNERS[1])),
        (3, 16, 0, 1, 2.0, 2.0, 0.0, NAN, *at(P3)),
        (2, 20, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0),  # RTL flies home itself: no waypoint there
    ]


def flown(m) -> list[tuple[int, int]]:
    return [(it.x_int, it.y_int) for it in m.items if it.command == 16 and it.frame == 3]


def test_a_closed_tour_returns_without_a_waypoint_at_home() -> None:
    """RTL flies home itself; loiter loiters at the finish (home) without flying there first."""
    route = sample_route(finish_is_start=True)
    tour = [at(p)[:2] for p in (CORNERS[0], P1, P2, CORNERS[1], P3)]
    for dialect in ("px4", "ardupilot"):
        rtl = build_mission(route, MissionOptions(), dialect)  # type: ignore[arg-type]
        assert flown(rtl) == tour
        assert row(rtl.items[-1]) == (2, 20, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0)
        loiter = build_mission(route, MissionOptions(end="loiter"), dialect)  # type: ignore[arg-type]
        assert flown(loiter) == tour
        yaw = 0.0 if dialect == "ardupilot" else NAN
        assert row(loiter.items[-1]) == (3, 17, 0, 1, 0.0, 0.0, 0.0, yaw, *at(HOME))
    land = build_mission(route, MissionOptions(end="land"), "px4")
    assert flown(land) == [*tour, at(HOME)[:2]]  # back over home, then down
    assert row(land.items[-1]) == (3, 21, 0, 1, 0.0, 0.0, 0.0, NAN, *at(HOME, 0.0))


def test_an_open_path_loiters_at_its_finish_and_rtl_flies_the_finish_first() -> None:
    route = sample_route(finish_is_start=False)
    tour = [at(p)[:2] for p in (CORNERS[0], P1, P2, CORNERS[1], P3)]
    loiter = build_mission(route, MissionOptions(end="loiter"), "px4")
    assert flown(loiter) == tour
    assert row(loiter.items[-1]) == (3, 17, 0, 1, 0.0, 0.0, 0.0, NAN, *at(FINISH))
    rtl = build_mission(route, MissionOptions(end="rtl"), "ardupilot")
    assert flown(rtl) == [*tour, at(FINISH)[:2]]
    assert rtl.items[-1].command == 20


def test_a_path_starting_away_from_home_flies_its_start() -> None:
    """Only a first vertex at home is the takeoff's own; elsewhere it is flown."""
    route = sample_route(finish_is_start=False)
    for start in ((2.9003, 101.7007), (HOME[0], 101.7007), (2.9003, HOME[1]), (2.8999, 101.7001),
                  (HOME[0], 101.7001), (2.8999, HOME[1])):  # fmt: skip
        away = dataclasses.replace(route, path=(start, *route.path[1:]))
        assert flown(build_mission(away, MissionOptions(), "px4"))[0] == (e7(start[0]), e7(start[1]))


def test_a_finish_beside_home_is_not_home() -> None:
    """A finish on home's latitude (or longitude) but elsewhere: auto lands there, not RTL."""
    route = sample_route(finish_is_start=False)
    for finish in ((HOME[0], 101.6990), (2.8995, HOME[1])):
        m = build_mission(
            dataclasses.replace(route, path=(*route.path[:-1], finish)), MissionOptions(), "px4"
        )
        assert row(m.items[-1]) == (3, 21, 0, 1, 0.0, 0.0, 0.0, NAN, *at(finish, 0.0))


def test_a_checkpoint_at_the_finish_keeps_its_stop_before_the_end_action() -> None:
    route = sample_route(finish_is_start=False)
    last = dataclasses.replace(route, path=route.path[:-1], visit_at=route.visit_at[:-1])  # ends at P3
    for end in ("loiter", "rtl", "land"):
        m = build_mission(last, MissionOptions(end=end, hold_s=5.0), "px4")  # type: ignore[arg-type]
        stop = [it for it in m.items if it.command == 16][-1]
        assert (stop.param1, stop.x_int, stop.y_int) == (5.0, e7(P3[0]), e7(P3[1]))
        assert m.items[-1].command == {"loiter": 17, "rtl": 20, "land": 21}[end]


def test_a_checkpoint_at_home_is_a_stop_too() -> None:
    """A visit on the first vertex (home) gets its stop; it is not the takeoff's."""
    route = sample_route(finish_is_start=False)
    v = dataclasses.replace(route.visits[0], lat=HOME[0], lon=HOME[1])
    first = dataclasses.replace(route, path=(HOME, *route.path[1:]), visits=(v, *route.visits[1:]),
                                visit_at=(0, -1, -1, 1, -1, 2, -1))  # fmt: skip
    m = build_mission(first, MissionOptions(hold_s=4.0), "px4")
    stop = m.items[2]
    assert (stop.command, stop.param1, stop.x_int, stop.y_int) == (16, 4.0, e7(HOME[0]), e7(HOME[1]))


def test_fence_and_rally_items_for_upload() -> None:
    m = build_mission(sample_route(), MissionOptions(), "px4")
    square = ((2.8990, 101.6985), (2.8990, 101.7035), (2.9040, 101.7035), (2.9040, 101.6985))
    tri = ((2.9015, 101.7005), (2.9018, 101.7005), (2.9018, 101.7009))
    zones = (
        FencePolygon(False, tri),
        FenceCircle(True, 2.9001, 101.7001, 400.0),
        FencePolygon(True, square),
        FenceCircle(False, 2.9020, 101.7020, 7.5),
    )
    rally = (RallyPoint(2.9002, 101.7003, 30.0), RallyPoint(2.9004, 101.7001, 15.0))
    m = dataclasses.replace(m, fence=zones, rally=rally)
    got = [(it.seq, it.mission_type, *row(it)) for it in mission_items_fence(m)]
    want = [(5002, 3.0, *at(p, 0.0)) for p in tri] + [(5001, 4.0, *at(p, 0.0)) for p in square]
    want += [(5003, 400.0, *at((2.9001, 101.7001), 0.0)), (5004, 7.5, *at((2.9020, 101.7020), 0.0))]
    assert [g[3] for g in got] == [w[0] for w in want]  # polygons in order, then circles
    for k, (g, (command, p1, x, y, z)) in enumerate(zip(got, want, strict=True)):
        # FENCE type, frame GLOBAL, the first current, no autocontinue (as MAVSDK's importer)
        assert g == (k, 1, 0, command, int(k == 0), 0, p1, 0.0, 0.0, 0.0, x, y, z)
    got = [(it.seq, it.mission_type, *row(it)) for it in mission_items_rally(m)]
    assert got == [
        (0, 2, 3, 5100, 1, 0, 0.0, 0.0, 0.0, 0.0, *at((2.9002, 101.7003), 30.0)),
        (1, 2, 3, 5100, 0, 0, 0.0, 0.0, 0.0, 0.0, *at((2.9004, 101.7001), 15.0)),
    ]


def test_the_fence_comes_with_the_mission_unless_switched_off() -> None:
    route = sample_route()
    m = build_mission(route, MissionOptions(), "ardupilot")
    assert m.fence[0] == FencePolygon(True, route.boundary) and len(m.fence) == 2
    assert m.fence_omitted == ()
    assert build_mission(route, MissionOptions(fence=False), "ardupilot").fence == ()
    flat = dataclasses.replace(route, boundary=((2.8990, 101.6985), (2.9040, 101.7035), (2.8990, 101.6985)))
    with pytest.raises(ValueError, match="at least 3 distinct vertices"):
        build_mission(flat, MissionOptions(), "px4")


def test_an_unknown_autopilot_is_refused() -> None:
    with pytest.raises(ValueError, match="px4 or ardupilot, got 'inav'"):
        build_mission(sample_route(), MissionOptions(), "inav")  # type: ignore[arg-type]
