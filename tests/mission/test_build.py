"""build_mission: item order per dialect, NaN rules, checkpoints, end actions, fence."""

from __future__ import annotations

import math

import pytest
from missionkit import sample_route

from gcs_planner.errors import OptionError
from gcs_planner.mission import MissionOptions, build_mission, mission_items_fence
from gcs_planner.mission import items as mi
from gcs_planner.mission.items import deg_to_e7


def _commands(mission) -> list[int]:
    return [it.command for it in mission.items]


def test_px4_starts_with_takeoff_and_has_nan_yaw() -> None:
    m = build_mission(sample_route(), MissionOptions(), "px4")
    first = m.items[0]
    assert (first.seq, first.command, first.current, first.frame) == (0, mi.CMD_NAV_TAKEOFF, 1, 3)
    assert m.items[1].command == mi.CMD_DO_CHANGE_SPEED
    assert m.items[1].params == (1.0, 4.5, -1.0, 0.0)
    waypoints = [it for it in m.items if it.command == mi.CMD_NAV_WAYPOINT]
    assert all(math.isnan(it.param4) for it in waypoints)
    assert [it.seq for it in m.items] == list(range(len(m.items)))
    assert _commands(m)[-1] == mi.CMD_NAV_RETURN_TO_LAUNCH


def test_ardupilot_home_at_seq0_takeoff_at_seq1_and_no_other_nan() -> None:
    route = sample_route()
    m = build_mission(route, MissionOptions(camera="photo", gimbal_pitch_deg=-90), "ardupilot")
    home, takeoff = m.items[0], m.items[1]
    assert (home.command, home.frame, home.current) == (mi.CMD_NAV_WAYPOINT, mi.FRAME_GLOBAL, 1)
    assert (home.x_int, home.y_int) == (deg_to_e7(route.home_lat), deg_to_e7(route.home_lon))
    assert home.z == pytest.approx(route.home_amsl_m, abs=1e-5)
    assert takeoff.command == mi.CMD_NAV_TAKEOFF and takeoff.params[:3] == (0.0, 0.0, 0.0)
    assert math.isnan(takeoff.param4)
    others = [it for it in m.items if it is not takeoff]
    assert not any(math.isnan(v) for it in others for v in (*it.params, it.z))
    assert mi.CMD_DO_MOUNT_CONTROL in _commands(m) and mi.CMD_DO_DIGICAM_CONTROL in _commands(m)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_checkpoint_waypoints_are_the_visits(autopilot) -> None:
    route = sample_route()
    opts = MissionOptions(hold_s=3.0, acceptance_radius_m=1.5, camera="photo")
    m = build_mission(route, opts, autopilot)
    stops = [it for it in m.items if it.command == mi.CMD_NAV_WAYPOINT and it.param1 > 0]
    assert len(stops) == len(route.visits)
    for it, visit in zip(stops, route.visits, strict=True):
        assert (it.x_int, it.y_int) == (deg_to_e7(visit.lat), deg_to_e7(visit.lon))
        assert abs(it.x - visit.lat) <= 0.5e-7 + 1e-12 and abs(it.y - visit.lon) <= 0.5e-7 + 1e-12
        # ArduCopter keeps no acceptance radius (WPNAV_RADIUS decides): the file says so
        assert (it.param1, it.param2, it.z) == (3.0, 0.0 if autopilot == "ardupilot" else 1.5, 25.0)
        after = m.items[it.seq + 1]
        expected = mi.CMD_DO_DIGICAM_CONTROL if autopilot == "ardupilot" else mi.CMD_IMAGE_START_CAPTURE
        assert after.command == expected
    corners = [it for it in m.items if it.command == mi.CMD_NAV_WAYPOINT and it.param1 == 0]
    assert all(it.param2 == (0.0 if autopilot == "ardupilot" else 1.5) for it in corners if it.frame == 3)


def test_end_actions() -> None:
    at_home = sample_route(finish_is_start=True)
    elsewhere = sample_route(finish_is_start=False)
    rtl_home = build_mission(at_home, MissionOptions(end="rtl"), "px4")
    rtl_away = build_mission(elsewhere, MissionOptions(end="rtl"), "px4")
    assert len(rtl_away.items) == len(rtl_home.items) + 1  # a waypoint at the finish first
    finish_wp = rtl_away.items[-2]
    assert (finish_wp.x_int, finish_wp.y_int) == (deg_to_e7(2.8995), deg_to_e7(101.6990))
    land = build_mission(elsewhere, MissionOptions(end="land"), "ardupilot")
    assert _commands(land)[-2:] == [mi.CMD_NAV_WAYPOINT, mi.CMD_NAV_LAND]
    assert land.items[-1].z == 0.0 and land.items[-1].x_int == deg_to_e7(2.8995)
    loiter = build_mission(elsewhere, MissionOptions(end="loiter"), "px4")
    assert _commands(loiter)[-1] == mi.CMD_NAV_LOITER_UNLIM
    assert _commands(loiter)[-2] != mi.CMD_NAV_WAYPOINT or loiter.items[-2].x_int != deg_to_e7(2.8995)


def test_fence_items_and_no_fence() -> None:
    route = sample_route()
    m = build_mission(route, MissionOptions(), "px4")
    assert [p.inclusion for p in m.fence] == [True, False]
    assert m.fence[0] == mi.FencePolygon(True, route.boundary)  # the boundary exactly, ring opened
    zone = m.fence[1]  # the store has room: the tightest zone, the triangle itself (grown 5 cm)
    assert isinstance(zone, mi.FencePolygon) and len(zone.vertices) == 3
    fence = mission_items_fence(m)
    assert [it.command for it in fence] == [5001] * 4 + [5002] * 3
    assert [it.param1 for it in fence] == [4.0] * 4 + [3.0] * 3
    assert [(it.x_int, it.y_int) for it in fence[4:]] == [
        (deg_to_e7(a), deg_to_e7(b)) for a, b in zone.vertices
    ]
    assert all(it.mission_type == mi.MISSION_TYPE_FENCE for it in fence)
    assert [it.seq for it in fence] == list(range(7))
    assert build_mission(route, MissionOptions(fence=False), "px4").fence == ()


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"hold_s": -1}, "hold"),
        ({"acceptance_radius_m": 0}, "acceptance"),
        ({"end": "crash"}, "end action"),
        ({"camera": "video"}, "camera"),
        ({"gimbal_pitch_deg": -120}, "gimbal"),
        ({"altitude_mode": "amsl"}, "altitude mode"),
    ],
)
def test_bad_options(kwargs, word) -> None:
    with pytest.raises(OptionError, match=word):
        MissionOptions(**kwargs)


def test_degE7_rounds_half_away_from_zero() -> None:
    assert deg_to_e7(0.00000005) == 1 and deg_to_e7(-0.00000005) == -1
    assert deg_to_e7(101.7004321) == 1017004321


def test_sample_route_is_consistent() -> None:
    route = sample_route()
    assert len(route.path) == len(route.visit_at)
    for i, v in enumerate(route.visit_at):
        if v >= 0:
            assert math.isclose(route.path[i][0], route.visits[v].lat)
