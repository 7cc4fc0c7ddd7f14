"""`upload` checks a mission file's path against its own geofence: an edited .plan is refused."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from gcs_planner.field.frame import Frame
from gcs_planner.mission import FencePolygon, MissionItem, MissionOptions, build_mission
from gcs_planner.mission.qgc_plan import read_plan, write_plan
from gcs_planner.plan.pipeline import plan_field
from gcs_planner.plan.planner import PlanOptions
from gcs_planner.vehicle.fence_check import fence_problems
from gcs_planner.vehicle.flight_report import FlightOutcome, TrackPoint, build_report, ref_from_mission

ROOT = Path(__file__).resolve().parents[2]
CMD_NAV_WAYPOINT = 16


@pytest.fixture(scope="module")
def exported() -> str:
    """scenario2 as `gcs-plan plan` writes mission.plan (boundary + 10+ exclusion zones)."""
    p = plan_field(ROOT / "missions" / "scenario2.geojson", PlanOptions(time_limit_s=3.0))
    return write_plan(build_mission(p.route, MissionOptions(), "px4"))


def _move(mission, seq: int, lat: float, lon: float):
    items = list(mission.items)
    items[seq] = dataclasses.replace(items[seq], x=lat, y=lon)
    return dataclasses.replace(mission, items=tuple(items))


def test_the_tools_own_export_passes(exported: str) -> None:
    mission = read_plan(exported)
    assert any(not f.inclusion for f in mission.fence) and any(f.inclusion for f in mission.fence)
    assert fence_problems(mission) == []


def test_a_waypoint_dragged_into_an_obstacle_is_named(exported: str) -> None:
    mission = read_plan(exported)
    k, zone = next((k, f) for k, f in enumerate(mission.fence) if not f.inclusion)
    frame = Frame(mission.home_lat, mission.home_lon, 0.0)
    ring = frame.xy(*np.asarray(zone.vertices).T)
    inside = Polygon(ring).representative_point()
    lat, lon = frame.latlon(np.array([[inside.x, inside.y]]))[0]
    seq = next(it.seq for it in mission.items if it.command == CMD_NAV_WAYPOINT)
    problems = fence_problems(_move(mission, seq, float(lat), float(lon)))
    assert any(f"to item {seq} enters exclusion zone {k + 1}" in p for p in problems), problems
    assert any(f"from item {seq} to" in p for p in problems), problems


def test_a_waypoint_outside_the_boundary_is_named(exported: str) -> None:
    mission = read_plan(exported)
    k, inc = next((k, f) for k, f in enumerate(mission.fence) if f.inclusion)
    lats = [v[0] for v in inc.vertices]
    seq = [it.seq for it in mission.items if it.command == CMD_NAV_WAYPOINT][-1]
    item = mission.items[seq]
    problems = fence_problems(_move(mission, seq, max(lats) + 0.001, item.y))
    assert any(f"leaves inclusion fence {k + 1}" in p for p in problems), problems
    # the independent check agrees: that leg is not covered by the boundary
    frame = Frame(mission.home_lat, mission.home_lon, 0.0)
    poly = Polygon(frame.xy(*np.asarray(inc.vertices).T))
    p = frame.xy(np.array([max(lats) + 0.001]), np.array([item.y]))[0]
    assert not poly.covers(shapely.Point(p))


def test_upload_refuses_an_edited_plan(exported: str, tmp_path: Path) -> None:
    mission = read_plan(exported)
    zone = next(f for f in mission.fence if not f.inclusion)
    frame = Frame(mission.home_lat, mission.home_lon, 0.0)
    inside = Polygon(frame.xy(*np.asarray(zone.vertices).T)).representative_point()
    lat, lon = frame.latlon(np.array([[inside.x, inside.y]]))[0]
    seq = next(it.seq for it in mission.items if it.command == CMD_NAV_WAYPOINT)
    edited = tmp_path / "edited.plan"
    edited.write_text(write_plan(_move(mission, seq, float(lat), float(lon))))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "gcs_planner",
            "upload",
            str(edited),
            "--sitl",
            "--no-live",
            "-o",
            str(tmp_path / "r"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 2, r.stderr[-1500:]
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith("error: edited.plan: the leg from") and "nothing was uploaded" in lines[-1]
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "r" / "upload.json").exists()


BOWTIE = [(0.0, 0.0), (40.0, 40.0), (40.0, 0.0), (0.0, 40.0)]  # ENU metres, crossing at (20, 20)


def _bowtie_mission(exported: str):
    """The export with one exclusion zone replaced by a bowtie 100 m east of home, and a
    waypoint leg that passes through each lobe in turn (the left lobe, then the right)."""
    mission = read_plan(exported)
    frame = Frame(mission.home_lat, mission.home_lon, 0.0)
    east = np.array([[x + 100.0, y] for x, y in BOWTIE])
    ring = tuple((float(a), float(b)) for a, b in frame.latlon(east))
    fence = [f for f in mission.fence if f.inclusion] + [FencePolygon(False, ring)]
    return dataclasses.replace(mission, fence=tuple(fence)), frame


def test_every_lobe_of_a_self_intersecting_zone_is_checked(exported: str) -> None:
    """buffer(0) would keep one lobe of the bowtie and miss the leg through the other: a mission
    home -> A -> B -> RTL whose only leg near the zone, A -> B, crosses one lobe."""
    zone_mission, frame = _bowtie_mission(exported)
    bowtie = zone_mission.fence[-1]

    def ll(x: float, y: float) -> tuple[float, float]:
        lat, lon = frame.latlon(np.array([[x, y]]))[0]
        return float(lat), float(lon)

    home = (zone_mission.home_lat, zone_mission.home_lon)
    for x in (110.0, 130.0):  # through the left lobe, through the right lobe
        (a_lat, a_lon), (b_lat, b_lon) = ll(x, -50.0), ll(x, 90.0)
        items = (
            MissionItem(seq=0, frame=3, command=22, x=home[0], y=home[1], z=20.0, current=1),
            MissionItem(seq=1, frame=3, command=CMD_NAV_WAYPOINT, x=a_lat, y=a_lon, z=20.0),
            MissionItem(seq=2, frame=3, command=CMD_NAV_WAYPOINT, x=b_lat, y=b_lon, z=20.0),
            MissionItem(seq=3, frame=2, command=20),
        )
        mission = dataclasses.replace(zone_mission, items=items, fence=(bowtie,))
        assert fence_problems(mission) == ["the leg from item 1 to item 2 enters exclusion zone 1"], x


def test_the_flight_report_is_written_whatever_the_fence_geometry(exported: str) -> None:
    """A bowtie zone and a two-vertex ring: the report still comes out, and says the track
    entered the lobe it crossed."""
    mission, frame = _bowtie_mission(exported)
    ref = dataclasses.replace(
        ref_from_mission(mission),
        obstacles=(*ref_from_mission(mission).obstacles, ((mission.home_lat, mission.home_lon),) * 2),
        obstacle_names=("bowtie", "degenerate"),
    )
    track_xy = np.array([[100.0 + 2.0 * k, 35.0] for k in range(21)])  # crosses the top lobe only
    track = [
        TrackPoint(t_s=float(k), wall_s=float(k), lat=float(a), lon=float(b), rel_alt_m=20.0, amsl_m=32.0)
        for k, (a, b) in enumerate(frame.latlon(track_xy))
    ]
    report = build_report(ref, track, FlightOutcome())
    by_name = {o["name"]: o for o in report["obstacles"]}
    assert by_name["bowtie"]["entered"] is True
    assert by_name["degenerate"]["entered"] is None and "3 vertices" in by_name["degenerate"]["error"]
    assert report["obstacles_entered"] == ["bowtie"]
    json.dumps(report, allow_nan=False)
