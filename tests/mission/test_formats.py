"""File formats: exact round trips, pymavlink's reader, malformed files, atomic export."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from missionkit import georoutes, sample_route
from pymavlink import mavwp

from gcs_planner.errors import MissionFileError, OptionError, OutputError
from gcs_planner.mission import (
    MissionOptions,
    build_mission,
    export_mission,
    load_mission_file,
    read_plan,
    read_waypoints,
    write_plan,
    write_waypoints,
)
from gcs_planner.mission.build import waypoint_hold_s
from gcs_planner.mission.items import FenceCircle, FencePolygon, RallyPoint, deg_to_e7, f32

AUTOPILOTS = ["px4", "ardupilot"]
FULL = MissionOptions(camera="photo", gimbal_pitch_deg=-60.0, hold_s=2.5)


@pytest.mark.parametrize("autopilot", AUTOPILOTS)
@pytest.mark.parametrize("end", ["rtl", "land", "loiter"])
def test_plan_round_trip(autopilot, end) -> None:
    m = build_mission(sample_route(finish_is_start=False), MissionOptions(end=end, camera="photo"), autopilot)
    back = read_plan(write_plan(m))
    assert back.items == m.items
    assert back == m


def test_plan_round_trip_with_rally_points() -> None:
    from dataclasses import replace

    m = build_mission(sample_route(), FULL, "px4")
    m = replace(m, rally=(RallyPoint(2.9011, 101.7011, 30.0),))
    assert read_plan(write_plan(m)) == m


@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_plan_layout(autopilot) -> None:
    route = sample_route()
    m = build_mission(route, FULL, autopilot)
    doc = json.loads(write_plan(m))
    assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1, "gcs-planner")
    mission = doc["mission"]
    assert mission["version"] == 2 and mission["vehicleType"] == 2
    assert mission["firmwareType"] == (3 if autopilot == "ardupilot" else 12)
    assert mission["plannedHomePosition"][:2] == [m.home_lat, m.home_lon]
    assert mission["items"][0]["command"] == 22  # the home is never an item in a .plan
    assert [it["doJumpId"] for it in mission["items"]] == list(range(1, len(mission["items"]) + 1))
    assert all(len(it["params"]) == 7 and it["type"] == "SimpleItem" for it in mission["items"])
    assert mission["items"][0]["params"][3] is None  # NaN yaw -> null
    circles = [z for z in m.fence if isinstance(z, FenceCircle)]
    assert doc["geoFence"]["version"] == 2
    assert doc["geoFence"]["circles"] == [
        {
            "version": 1,
            "inclusion": False,
            "circle": {"center": [c.lat, c.lon], "radius": pytest.approx(c.radius_m)},
        }
        for c in circles
    ]
    assert [p["inclusion"] for p in doc["geoFence"]["polygons"]] == [True] + [False] * (
        len(m.fence) - 1 - len(circles)
    )
    assert doc["rallyPoints"] == {"version": 2, "points": []}


@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_waypoints_round_trip_and_layout(autopilot) -> None:
    m = build_mission(sample_route(finish_is_start=False), FULL, autopilot)
    text = write_waypoints(m)
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110" and "\r" not in text
    home = lines[1].split("\t")
    assert len(home) == 12 and home[:4] == ["0", "1", "0", "16"]
    assert home[8] == f"{m.home_lat:.8f}" and len(home[8].split(".")[1]) == 8
    back = read_waypoints(text, autopilot)
    assert back.items == m.items
    assert (back.home_lat, back.home_lon, back.home_amsl_m) == (m.home_lat, m.home_lon, m.home_amsl_m)
    assert back.cruise_speed_m_s == m.cruise_speed_m_s


@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_pymavlink_reads_waypoints_item_by_item(tmp_path, autopilot) -> None:
    m = build_mission(sample_route(), FULL, autopilot)
    path = tmp_path / "m.waypoints"
    path.write_text(write_waypoints(m))
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    rows = [loader.wp(i) for i in range(loader.count())]
    expected = list(m.items) if autopilot == "ardupilot" else [None, *m.items]
    assert len(rows) == len(expected)
    assert rows[0].frame == 0 and deg_to_e7(rows[0].x) == deg_to_e7(m.home_lat)
    for row, item in zip(rows[1:], expected[1:], strict=True):
        assert (row.seq, row.frame, row.command, row.autocontinue) == (
            item.seq + (0 if autopilot == "ardupilot" else 1),
            item.frame,
            item.command,
            item.autocontinue,
        )
        for got, want in zip(
            (row.param1, row.param2, row.param3, row.param4, row.z), (*item.params, item.z), strict=True
        ):
            assert (math.isnan(got) and math.isnan(want)) or f32(got) == want
        if item.frame == 3:
            assert (deg_to_e7(row.x), deg_to_e7(row.y)) == (item.x_int, item.y_int)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    route=georoutes(),
    autopilot=st.sampled_from(AUTOPILOTS),
    end=st.sampled_from(["rtl", "land", "loiter"]),
    camera=st.sampled_from(["none", "photo"]),
    pitch=st.none() | st.floats(-90, 90),
    hold=st.floats(0, 30),
)
def test_random_routes_round_trip_exactly(route, autopilot, end, camera, pitch, hold) -> None:
    opts = MissionOptions(hold_s=hold, end=end, camera=camera, gimbal_pitch_deg=pitch)
    m = build_mission(route, opts, autopilot)
    assert read_plan(write_plan(m)) == m
    back = read_waypoints(write_waypoints(m), autopilot)
    assert back.items == m.items and back.home_lat == m.home_lat and back.home_lon == m.home_lon
    hold = waypoint_hold_s(opts, autopilot)
    stops = [it for it in m.items if it.command == 16 and it.frame == 3 and it.param1 == f32(hold)]
    if f32(hold) > 0:
        assert [(it.x_int, it.y_int) for it in stops] == [
            (deg_to_e7(v.lat), deg_to_e7(v.lon)) for v in route.visits
        ]


def _plan_doc() -> dict:
    return json.loads(write_plan(build_mission(sample_route(), MissionOptions(), "px4")))


def _broken(change) -> str:
    doc = _plan_doc()
    change(doc)
    return json.dumps(doc)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "invalid JSON"),
        ("[]", "JSON object"),
        (_broken(lambda d: d.update(fileType="Mission")), "fileType"),
        (_broken(lambda d: d.update(version=2)), "version 2"),
        (_broken(lambda d: d.pop("geoFence")), "geoFence"),
        (_broken(lambda d: d.pop("rallyPoints")), "rallyPoints"),
        (_broken(lambda d: d["mission"].update(firmwareType=0)), "firmwareType"),
        (_broken(lambda d: d["mission"]["items"][1].update(type="ComplexItem", complexItemType="survey")),
         "survey"),
        (_broken(lambda d: d["mission"]["items"][2].update(params=[0, 0, 0])), "7 values"),
        (_broken(lambda d: d["mission"]["items"][3]["params"].__setitem__(4, 95.0)), "lat/lon"),
        (_broken(lambda d: d["mission"]["items"][3]["params"].__setitem__(5, None)), "lat/lon"),
        (_broken(lambda d: d["mission"]["items"][3].update(autoContinue=1)), "autoContinue"),
        (_broken(lambda d: d["mission"].update(plannedHomePosition=[2.9, 101.7])), "plannedHome"),
        (_broken(lambda d: d["geoFence"]["polygons"][0].update(polygon=[[2.9, 101.7]])), "3 vertices"),
        (_broken(lambda d: d["geoFence"].update(circles=[{"circle": {}}])), "circle 1 needs a center"),
        (_broken(lambda d: d["geoFence"].update(circles=[{"circle": {"center": [2.9, 101.7], "radius": -1}}])),  # noqa: E501
         "radius must be a positive"),
    ],
)  # fmt: skip
def test_malformed_plan(text, message) -> None:
    with pytest.raises(MissionFileError, match=message) as info:
        read_plan(text)
    assert "\n" not in str(info.value)


_WP = write_waypoints(build_mission(sample_route(), MissionOptions(), "ardupilot"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "first line"),
        ("QGC WPL 100\n", "first line"),
        ("QGC WPL 110\n", "no home row"),
        (_WP.replace("\t1\n", "\n", 1), "12 tab-separated"),
        (_WP.replace("2.90012340", "north", 1), "not a number"),
        (_WP.replace("\n2\t", "\n7\t", 1), "INDEX is 7"),
        (_WP.replace("2.90012340", "92.90012340", 1), "lat/lon"),
        ("QGC WPL 110\n0\t1\t3\t22\t0\t0\t0\t0\t2.9\t101.7\t30\t1\n", "home waypoint"),
    ],
)
def test_malformed_waypoints(text, message) -> None:
    with pytest.raises(MissionFileError, match=message) as info:
        read_waypoints(text)
    assert "\n" not in str(info.value)


def test_waypoints_accepts_crlf_and_comments() -> None:
    m = read_waypoints(_WP)
    text = _WP.replace("\n", "\r\n").replace("QGC WPL 110\r\n", "QGC WPL 110\r\n# made by hand\r\n")
    assert read_waypoints(text) == m


@pytest.mark.parametrize("suffix", [".plan", ".waypoints", ".geojson", ".kml"])
def test_export_every_format(tmp_path: Path, suffix) -> None:
    route = sample_route()
    out = export_mission(route, tmp_path / f"estate{suffix}", FULL, "ardupilot")
    assert out.exists() and [p.name for p in tmp_path.iterdir()] == [out.name]
    if suffix in (".plan", ".waypoints"):
        assert load_mission_file(out).items == build_mission(route, FULL, "ardupilot").items


def test_geojson_content(tmp_path: Path) -> None:
    route = sample_route()
    doc = json.loads(export_mission(route, tmp_path / "r.geojson", FULL, "px4").read_text())
    line, *points = doc["features"]
    assert line["properties"]["role"] == "route"
    assert line["geometry"]["coordinates"] == [[lon, lat] for lat, lon in route.path]
    assert [p["properties"]["order"] for p in points] == [0, 1, 2]
    relocated = points[1]["properties"]
    assert relocated["relocated"] and relocated["original"] == [route.visits[1].original_lon,
                                                                route.visits[1].original_lat]  # fmt: skip
    assert "original" not in points[0]["properties"]
    assert points[0]["geometry"]["coordinates"] == [route.visits[0].lon, route.visits[0].lat]


def test_kml_is_xml_with_route_and_visits(tmp_path: Path) -> None:
    import xml.etree.ElementTree as ET

    root = ET.parse(export_mission(sample_route(), tmp_path / "r.kml", FULL, "px4")).getroot()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    assert root.find(".//k:LineString/k:altitudeMode", ns).text == "relativeToGround"
    names = [n.text for n in root.findall(".//k:Placemark/k:name", ns)]
    assert names[:4] == ["Route", "P1", "P2", "P3"] and "mill shed" in names


def test_export_errors_leave_nothing(tmp_path: Path, monkeypatch) -> None:
    with pytest.raises(OptionError, match=r"'\.txt'.*\.plan, \.waypoints, \.geojson, \.kml"):
        export_mission(sample_route(), tmp_path / "m.txt", FULL, "px4")
    with pytest.raises(OptionError, match="does not exist"):
        export_mission(sample_route(), tmp_path / "nope" / "m.plan", FULL, "px4")
    target = tmp_path / "m.plan"
    target.write_text("old")
    import errno

    import gcs_planner.mission.files as files

    def boom(*_a, **_k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.os, "fsync", boom)
    with pytest.raises(OutputError, match="No space left on device; nothing was written"):
        export_mission(sample_route(), target, FULL, "px4")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["m.plan"]


def test_load_mission_file_errors(tmp_path: Path) -> None:
    with pytest.raises(OptionError, match=r"supported: \.plan, \.waypoints"):
        load_mission_file(tmp_path / "m.kml")
    with pytest.raises(MissionFileError, match="cannot read"):
        load_mission_file(tmp_path / "missing.plan")
    path = export_mission(sample_route(), tmp_path / "m.plan", FULL, "px4")
    with pytest.raises(MissionFileError, match="px4 plan"):
        load_mission_file(path, "ardupilot")


def test_fence_polygon_opens_closed_rings() -> None:
    ring = ((2.9, 101.7), (2.91, 101.7), (2.91, 101.71), (2.9, 101.7))
    assert len(FencePolygon(True, ring).vertices) == 3
