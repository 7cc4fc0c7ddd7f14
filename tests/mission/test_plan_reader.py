"""The .plan reader at every check's limit and one step past, and the writer field by field, from
the mutation run of qgc_plan.py. Files are written here by hand in QGroundControl's layout
(MissionController / GeoFenceController / RallyPointController: fileType "Plan", version 1; mission,
geoFence and rallyPoints version 2; SimpleItem params p1-p4, lat, lon, alt; null for NaN)."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from gcs_planner.errors import MissionFileError
from gcs_planner.mission.items import FenceCircle, FencePolygon, Mission, MissionItem, RallyPoint
from gcs_planner.mission.qgc_plan import read_plan, write_plan


def item(command: Any = 16, frame: Any = 3, params: Any = (0, 0, 0, None, 2.81, 101.51, 20), auto: Any = True,
         **extra: Any) -> dict[str, Any]:  # fmt: skip
    return {"type": "SimpleItem", "command": command, "frame": frame,
            "params": list(params) if isinstance(params, tuple) else params, "autoContinue": auto,
            "doJumpId": 1, **extra}  # fmt: skip


def plan(items: Any = None, *, firmware: Any = 12, home: Any = (2.8, 101.5, 12.0), fence: Any = None,
         rally: Any = None, **mission: Any) -> dict[str, Any]:  # fmt: skip
    body = {"version": 2, "firmwareType": firmware, "vehicleType": 2, "cruiseSpeed": 6, "hoverSpeed": 5,
            "plannedHomePosition": list(home) if isinstance(home, tuple) else home,
            "items": [item()] if items is None else items}  # fmt: skip
    body.update(mission)
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "by hand",
        "mission": {k: v for k, v in body.items() if v is not DROP},
        "geoFence": {"version": 2, "polygons": [], "circles": []} if fence is None else fence,
        "rallyPoints": {"version": 2, "points": []} if rally is None else rally,
    }


DROP = object()  # a key left out of the mission section


def read(doc: Any) -> Mission:
    return read_plan(doc if isinstance(doc, str) else json.dumps(doc))


def refused(doc: Any) -> str:
    with pytest.raises(MissionFileError) as err:
        read(doc)
    return str(err.value)


def with_top(**changes: Any) -> dict[str, Any]:
    doc = plan()
    for k, v in changes.items():
        if v is DROP:
            del doc[k]
        else:
            doc[k] = v
    return doc


# --- what a good file gives ---------------------------------------------------------------------


def test_a_px4_plan_is_its_items_numbered_from_0_the_first_current() -> None:
    m = read(plan([item(22, params=(0, 0, 0, None, 2.81, 101.51, 20)), item(auto=False)]))
    nan = math.nan
    assert m.items == (
        MissionItem(0, 3, 22, current=1, param4=nan, x=2.81, y=101.51, z=20),
        MissionItem(1, 3, 16, current=0, autocontinue=0, param4=nan, x=2.81, y=101.51, z=20),
    )
    assert (m.dialect, m.home_lat, m.home_lon, m.home_amsl_m) == ("px4", 2.8, 101.5, 12.0)
    assert m.cruise_speed_m_s == 5.0 and m.fence == () and m.rally == ()


def test_an_ardupilot_plan_gets_the_planned_home_as_seq_0() -> None:
    m = read(plan([item(), item()], firmware=3))
    assert m.dialect == "ardupilot"
    assert m.items[0] == MissionItem(0, 0, 16, current=1, x=2.8, y=101.5, z=12.0)
    assert [(it.seq, it.current) for it in m.items] == [(0, 1), (1, 0), (2, 0)]


@pytest.mark.parametrize(("firmware", "n"), [(12, 0), (3, 1)])
def test_no_items(firmware: int, n: int) -> None:
    m = read(plan([], firmware=firmware))
    assert len(m.items) == n and all(it.current == 1 for it in m.items)


@pytest.mark.parametrize(
    ("speeds", "want"),
    [({"hoverSpeed": 4, "cruiseSpeed": 6}, 4.0), ({"hoverSpeed": DROP}, 6.0),
     ({"hoverSpeed": DROP, "cruiseSpeed": DROP}, 0.0)],
)  # fmt: skip
def test_the_speed_is_hover_then_cruise_then_0(speeds: dict[str, Any], want: float) -> None:
    assert read(plan(**speeds)).cruise_speed_m_s == want


def test_null_params_are_nan_and_a_mission_frame_item_keeps_any_x_y() -> None:
    m = read(plan([item(178, 2, (None, 5, -1, 0, 999, -999, 0)), item(20, 2, (0, 0, 0, 0, 5, None, 0))]))
    assert math.isnan(m.items[0].param1) and (m.items[0].x, m.items[0].y) == (999, -999)
    assert (m.items[1].x, m.items[1].y) == (0, 0)  # MISSION_ITEM_INT has no NaN: MAVSDK sends 0, 0
    m = read(plan([item(20, 2, (0, 0, 0, 0, None, 7, 0))]))
    assert (m.items[0].x, m.items[0].y) == (0, 0)


@pytest.mark.parametrize(("command", "frame"), [(0, 0), (10**17, 3)])  # 18 digits: still an integer
def test_command_and_frame_at_their_limits_are_read(command: int, frame: int) -> None:
    it = read(plan([item(command, frame)])).items[0]
    assert (it.command, it.frame) == (command, frame)


@pytest.mark.parametrize(("lat", "lon"), [(90, 0), (-90, 0), (0, 180), (0, -180)])
def test_the_poles_and_the_antimeridian_are_positions(lat: float, lon: float) -> None:
    m = read(plan([item(params=(0, 0, 0, 0, lat, lon, 20))], home=(lat, lon, 0),
                  fence={"version": 2, "polygons": [{"polygon": [[lat, lon], [0, 1], [1, 1]]}],
                         "circles": [{"circle": {"center": [lat, lon], "radius": 5}}]},
                  rally={"version": 2, "points": [[lat, lon, 30]]}))  # fmt: skip
    assert (m.items[0].x, m.items[0].y, m.home_lat, m.home_lon) == (lat, lon, lat, lon)
    assert m.fence[0].vertices[0] == (lat, lon) and (m.fence[1].lat, m.fence[1].lon) == (lat, lon)  # type: ignore[union-attr]
    assert (m.rally[0].lat, m.rally[0].lon) == (lat, lon)


def test_fence_and_rally_are_read_polygons_first() -> None:
    fence = {"version": 2,
             "circles": [{"circle": {"center": [2.8, 101.5], "radius": 0.5}, "inclusion": False},
                         {"circle": {"center": [2.9, 101.6], "radius": 80}}],
             "polygons": [{"polygon": [[2.8, 101.5], [2.8, 101.6], [2.9, 101.6]]},
                          {"inclusion": False, "polygon": [[2.8, 101.5], [2.8, 101.6], [2.9, 101.6], [2.8, 101.5]]}]}  # fmt: skip # noqa: E501
    m = read(plan(fence=fence, rally={"version": 2, "points": [[2.81, 101.51, 30], [2.82, 101.52, 0]]}))
    tri = ((2.8, 101.5), (2.8, 101.6), (2.9, 101.6))
    assert m.fence == (
        FencePolygon(True, tri),
        FencePolygon(False, tri),  # the closing vertex given is dropped
        FenceCircle(False, 2.8, 101.5, 0.5),
        FenceCircle(True, 2.9, 101.6, 80),
    )
    assert m.rally == (RallyPoint(2.81, 101.51, 30), RallyPoint(2.82, 101.52, 0))


def test_sections_without_lists_are_empty() -> None:
    m = read(plan(fence={"version": 2}, rally={"version": 2}))
    assert m.fence == () and m.rally == ()


# --- what a bad file is told ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "invalid JSON (Expecting property name enclosed in double quotes at line 1)"),
        ("{\n\n  x", "invalid JSON (Expecting property name enclosed in double quotes at line 3)"),
        ("[" * 100_000, "the JSON is nested too deeply"),
        ("[]", "the top level must be a JSON object"),
        ('"Plan"', "the top level must be a JSON object"),
    ],
)
def test_not_json_or_not_an_object(text: str, message: str) -> None:
    assert refused(text) == f"not a .plan file: {message}"


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"fileType": "Mission"}, "not a .plan file: fileType is 'Mission', expected \"Plan\""),
        ({"fileType": DROP}, 'not a .plan file: fileType is None, expected "Plan"'),
        ({"version": 2}, ".plan version 2 is not supported (expected 1)"),
        ({"version": True}, ".plan version True is not supported (expected 1)"),
        ({"version": "1"}, ".plan version '1' is not supported (expected 1)"),
        ({"version": DROP}, ".plan version None is not supported (expected 1)"),
        ({"mission": []}, ".plan has no 'mission' section"),
        ({"geoFence": DROP}, ".plan has no 'geoFence' section"),
        ({"rallyPoints": None}, ".plan has no 'rallyPoints' section"),
        ({"geoFence": {"version": 1}}, "geoFence version 1 is not supported (expected 2)"),
        ({"rallyPoints": {"version": True}}, "rallyPoints version True is not supported (expected 2)"),
    ],
)
def test_the_top_level(changes: dict[str, Any], message: str) -> None:
    assert refused(with_top(**changes)) == message


FIRMWARE = "is not supported (12 PX4, 3 ArduPilot)"
HOME = "mission plannedHomePosition must be [lat, lon, alt]"
AT_HOME = "plannedHomePosition has an invalid lat/lon"


@pytest.mark.parametrize(
    ("mission", "message"),
    [
        ({"version": 1}, "mission version 1 is not supported (expected 2)"),
        ({"firmwareType": 0}, f"mission firmwareType 0 {FIRMWARE}"),
        ({"firmwareType": 3.0}, f"mission firmwareType 3.0 {FIRMWARE}"),
        ({"firmwareType": "12"}, f"mission firmwareType '12' {FIRMWARE}"),
        ({"firmwareType": DROP}, f"mission firmwareType None {FIRMWARE}"),
        ({"plannedHomePosition": [2.8, 101.5]}, HOME),
        ({"plannedHomePosition": [2.8, 101.5, 12, 0]}, HOME),
        ({"plannedHomePosition": [2.8, "101.5", 12]}, HOME),
        ({"plannedHomePosition": [2.8, 101.5, True]}, HOME),
        ({"plannedHomePosition": [2.8, 101.5, math.nan]}, HOME),
        ({"plannedHomePosition": [math.inf, 101.5, 12]}, HOME),
        ({"plannedHomePosition": "abc"}, HOME),
        ({"plannedHomePosition": DROP}, HOME),
        ({"plannedHomePosition": [90.0001, 101.5, 12]}, f"{AT_HOME} (90.0001, 101.5)"),
        ({"plannedHomePosition": [2.8, -180.0001, 12]}, f"{AT_HOME} (2.8, -180.0001)"),
        ({"hoverSpeed": "fast"}, "mission hoverSpeed/cruiseSpeed must be a number"),
        ({"hoverSpeed": DROP, "cruiseSpeed": None}, "mission hoverSpeed/cruiseSpeed must be a number"),
        ({"items": {}}, "mission items must be a list"),
        ({"items": DROP}, "mission items must be a list"),
    ],
)  # fmt: skip
def test_the_mission_section(mission: dict[str, Any], message: str) -> None:
    assert refused(plan(**mission)) == message


def item_with(**changes: Any) -> dict[str, Any]:
    it = item()
    for k, v in changes.items():
        if v is DROP:
            del it[k]
        else:
            it[k] = v
    return it


COMPLEX = "survey/complex items are not supported, only SimpleItem waypoints"


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (5, "must be a JSON object"),
        ({"type": "ComplexItem", "complexItemType": "survey"}, f"is a ComplexItem ('survey'); {COMPLEX}"),
        ({"type": "ComplexItem"}, f"is a ComplexItem ('?'); {COMPLEX}"),
        (item_with(type="Waypoint"), "has type 'Waypoint'; only SimpleItem is supported"),
        (item_with(type=DROP), "has type None; only SimpleItem is supported"),
        (item_with(type="Bogus"), "has type 'Bogus'; only SimpleItem is supported"),
        *[(item_with(**{k: v}), f"{k} must be a non-negative integer")
          for k in ("command", "frame") for v in (DROP, "16", 16.0, True, -1, 10**18)],
        (item_with(autoContinue=1), "autoContinue must be true or false"),
        (item_with(autoContinue=DROP), "autoContinue must be true or false"),
        (item_with(params=[0] * 6), "params must be a list of 7 values, found 6"),
        (item_with(params=[0] * 8), "params must be a list of 7 values, found 8"),
        (item_with(params=dict.fromkeys("abcdefg", 0)), "params must be a list of 7 values, found no"),
        (item_with(params=DROP), "params must be a list of 7 values, found no"),
        *[(item_with(params=[0, 0, 0, v, 2.81, 101.51, 20]), "params must be numbers or null")
          for v in ("0", True, math.nan, -math.inf)],
        (item(params=(0, 0, 0, 0, 90.0001, 101.51, 20)), "has an invalid lat/lon (90.0001, 101.51)"),
        (item(frame=0, params=(0, 0, 0, 0, 91, 101.51, 20)), "has an invalid lat/lon (91.0, 101.51)"),
        (item(params=(0, 0, 0, 0, -90.0001, 101.51, 20)), "has an invalid lat/lon (-90.0001, 101.51)"),
        (item(params=(0, 0, 0, 0, 2.81, 180.0001, 20)), "has an invalid lat/lon (2.81, 180.0001)"),
        (item(params=(0, 0, 0, 0, None, 101.51, 20)), "has an invalid lat/lon (nan, 101.51)"),
        (item(params=(0, 0, 0, 0, 2.81, None, 20)), "has an invalid lat/lon (2.81, nan)"),
    ],
)  # fmt: skip
def test_a_bad_item_is_named_by_its_place(bad: Any, message: str) -> None:
    assert refused(plan([item(), bad], firmware=3)) == f"mission item 2 {message}"


P = [[2.8, 101.5], [2.8, 101.6], [2.9, 101.6]]


@pytest.mark.parametrize(
    ("polygons", "message"),
    [
        ({}, "geoFence polygons must be a list"),
        ([{"polygon": P}, 5], "geoFence polygon 2 must be an object with a 'polygon' list"),
        ([{"polygon": P}, {"inclusion": True}], "geoFence polygon 2 must be an object with a 'polygon' list"),
        ([{"polygon": P}, {"polygon": "abc"}], "geoFence polygon 2 must be an object with a 'polygon' list"),
        ([{"polygon": P, "inclusion": 1}], "geoFence polygon 1 inclusion must be true or false"),
        ([{"polygon": [[2.8], *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),
        ([{"polygon": [[2.8, 101.5, 30], *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),  # as QGC
        ([{"polygon": [[2.8, 101.5, "x"], *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),
        ([{"polygon": ["2.8,101.5", *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),
        ([{"polygon": [["2.8", 101.5], *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),
        ([{"polygon": [[2.8, True], *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),
        ([{"polygon": [[2.8, math.nan], *P]}], "geoFence polygon 1 vertices must be [lat, lon]"),
        ([{"polygon": [[91, 101.5], *P]}], "geoFence polygon 1 has an invalid lat/lon (91, 101.5)"),
        ([{"polygon": P[:2]}], "geoFence polygon 1 needs at least 3 vertices"),
        ([{"polygon": [*P[:2], P[0]]}], "geoFence polygon 1 needs at least 3 vertices"),  # closed: 2
    ],
)
def test_a_bad_polygon(polygons: Any, message: str) -> None:
    assert refused(plan(fence={"version": 2, "polygons": polygons})) == message


C = {"center": [2.8, 101.5], "radius": 5}
CENTRE = "geoFence circle 2 needs a center [lat, lon]"
RADIUS = "geoFence circle 2 radius must be a positive number of metres, got"


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (5, "geoFence circle 2 needs a center [lat, lon]"),
        ({"circle": 5}, "geoFence circle 2 needs a center [lat, lon]"),
        ({"circle": {"radius": 5}}, "geoFence circle 2 needs a center [lat, lon]"),
        ({"circle": {"center": [2.8], "radius": 5}}, "geoFence circle 2 needs a center [lat, lon]"),
        *[({"circle": {"center": [2.8, 101.5, v], "radius": 5}}, CENTRE)
          for v in (0, "x")],  # as QGC: a centre is two values
        ({"circle": {"center": "2.8,101.5", "radius": 5}}, "geoFence circle 2 needs a center [lat, lon]"),
        ({"circle": {"center": [2.8, "101.5"], "radius": 5}}, "geoFence circle 2 needs a center [lat, lon]"),
        ({"circle": {"center": [2.8, 101.5]}}, f"{RADIUS} None"),
        *[({"circle": {"center": [2.8, 101.5], "radius": r}}, f"{RADIUS} {r!r}")
          for r in (0, -1, "5", True, math.nan, math.inf)],
        ({"circle": C, "inclusion": "no"}, "geoFence circle 2 inclusion must be true or false"),
        ({"circle": {"center": [2.8, 181], "radius": 5}}, "geoFence circle 2 has an invalid lat/lon (2.8, 181)"),  # noqa: E501
    ],
)  # fmt: skip
def test_a_bad_circle(bad: Any, message: str) -> None:
    assert refused(plan(fence={"version": 2, "circles": [{"circle": C}, bad]})) == message


def test_circles_must_be_a_list() -> None:
    assert refused(plan(fence={"version": 2, "circles": {}})) == "geoFence circles must be a list"


@pytest.mark.parametrize(
    ("points", "message"),
    [
        ({}, "rallyPoints points must be a list"),
        ([[2.8, 101.5, 30], [2.8, 101.5]], "rally point 2 must be [lat, lon, alt]"),
        ([[2.8, 101.5, 30, 0]], "rally point 1 must be [lat, lon, alt]"),
        ([[2.8, 101.5, "30"]], "rally point 1 must be [lat, lon, alt]"),
        ([[2.8, 101.5, math.nan]], "rally point 1 must be [lat, lon, alt]"),
        (["2.8,101.5,30"], "rally point 1 must be [lat, lon, alt]"),
        ([[-91, 101.5, 30]], "rally point 1 has an invalid lat/lon (-91, 101.5)"),
    ],
)
def test_bad_rally_points(points: Any, message: str) -> None:
    assert refused(plan(rally={"version": 2, "points": points})) == message


# --- the writer -------------------------------------------------------------------------------------


TRI = ((2.8, 101.5), (2.8, 101.6), (2.9, 101.6))


def test_the_writer_field_by_field() -> None:
    nan = math.nan
    m = Mission(
        items=(
            MissionItem(0, 3, 22, current=1, param4=nan, x=2.81, y=101.51, z=20),
            MissionItem(1, 2, 178, param1=1, param2=5.5, param3=-1),
            MissionItem(2, 3, 16, autocontinue=0, param1=2.5, x=2.82, y=101.52, z=20),
            MissionItem(3, 0, 16, x=2.83, y=101.53, z=150),
            MissionItem(4, 10, 16, x=2.84, y=101.54, z=33.25),
            MissionItem(5, 2, 20),
        ),
        dialect="px4",
        home_lat=2.8,
        home_lon=101.5,
        home_amsl_m=12.0,
        cruise_speed_m_s=5.5,
        fence=(FencePolygon(True, TRI), FenceCircle(False, 2.85, 101.55, 7.5)),
        rally=(RallyPoint(2.81, 101.51, 30),),
    )  # fmt: skip
    rel = {"AltitudeMode": 1, "Altitude": 20, "AMSLAltAboveTerrain": None}
    want = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "gcs-planner",
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "vehicleType": 2,
            "cruiseSpeed": 5.5,
            "hoverSpeed": 5.5,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [2.8, 101.5, 12],
            "items": [
                {"type": "SimpleItem", "command": 22, "frame": 3, "params": [0, 0, 0, None, 2.81, 101.51, 20],
                 "autoContinue": True, "doJumpId": 1, **rel},
                {"type": "SimpleItem", "command": 178, "frame": 2, "params": [1, 5.5, -1, 0, 0, 0, 0],
                 "autoContinue": True, "doJumpId": 2},
                {"type": "SimpleItem", "command": 16, "frame": 3, "params": [2.5, 0, 0, 0, 2.82, 101.52, 20],
                 "autoContinue": False, "doJumpId": 3, **rel},
                {"type": "SimpleItem", "command": 16, "frame": 0, "params": [0, 0, 0, 0, 2.83, 101.53, 150],
                 "autoContinue": True, "doJumpId": 4},
                {"type": "SimpleItem", "command": 16, "frame": 10,
                 "params": [0, 0, 0, 0, 2.84, 101.54, 33.25],
                 "autoContinue": True, "doJumpId": 5},  # editor fields only for the relative frame 3
                {"type": "SimpleItem", "command": 20, "frame": 2, "params": [0, 0, 0, 0, 0, 0, 0],
                 "autoContinue": True, "doJumpId": 6},
            ],
        },
        "geoFence": {
            "version": 2,
            "polygons": [{"version": 1, "inclusion": True, "polygon": [list(v) for v in TRI]}],
            "circles": [{"version": 1, "inclusion": False,
                         "circle": {"center": [2.85, 101.55], "radius": 7.5}}],
        },
        "rallyPoints": {"version": 2, "points": [[2.81, 101.51, 30]]},
    }  # fmt: skip
    text = write_plan(m)
    assert text == json.dumps(want, indent=4) + "\n"  # QGC's own layout: 4 spaces, whole numbers bare
    assert read_plan(text) == m


def test_an_ardupilot_plan_keeps_the_home_out_of_the_items() -> None:
    home = MissionItem(0, 0, 16, current=1, x=2.8, y=101.5, z=12)
    m = Mission((home, MissionItem(1, 3, 22, z=20, x=2.81, y=101.51)), "ardupilot", 2.8, 101.5, 12.0, 0.0)
    doc = json.loads(write_plan(m))
    assert doc["mission"]["firmwareType"] == 3 and [i["command"] for i in doc["mission"]["items"]] == [22]
    assert doc["mission"]["items"][0]["doJumpId"] == 1 and doc["mission"]["cruiseSpeed"] == 0


@pytest.mark.parametrize(
    "items", [(), (MissionItem(0, 3, 22, z=20, x=2.81, y=101.51),), (MissionItem(0, 0, 0, x=2.8, y=101.5),)]
)
def test_an_ardupilot_mission_without_its_home_item_is_not_written(items: tuple[MissionItem, ...]) -> None:
    with pytest.raises(ValueError, match=r"^an ArduPilot mission must start with the home item$"):
        write_plan(Mission(items, "ardupilot", 2.8, 101.5, 12.0, 5.0))


def test_a_px4_mission_may_start_with_any_item_or_none() -> None:
    for items in [(), (MissionItem(0, 3, 22, z=20, x=2.81, y=101.51),)]:
        assert read_plan(write_plan(Mission(items, "px4", 2.8, 101.5, 12.0, 5.0))).items == tuple(
            MissionItem(0, 3, 22, current=1, z=20, x=2.81, y=101.51) for _ in items
        )


def test_an_infinite_param_is_refused_not_written_as_infinity() -> None:
    # JSON has no Infinity (RFC 8259): Qt's parser and MAVSDK's jsoncpp would refuse the whole file
    m = Mission((MissionItem(0, 3, 16, param1=1e39, x=2.81, y=101.51, z=20),), "px4", 2.8, 101.5, 12.0, 5.0)
    assert math.isinf(m.items[0].param1)  # beyond float32
    with pytest.raises(ValueError, match="not JSON compliant"):
        write_plan(m)
