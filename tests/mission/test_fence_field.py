"""The geofence against the field file itself, with shapely: the inclusion zone is the boundary,
and every obstacle part lies inside an exclusion zone (a polygon or a circle) or is named as left
out of a full fence store, in summary.json and in the warning.

Nothing here reads the route's own obstacle rings (`GeoRoute.obstacles`) or the fence code's
helpers: the obstacles come from the field as loaded, the circles are measured here.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from bundled import FIELDS, planned
from fieldkit import circle, field_text, rect
from shapely.geometry import LineString, Point, Polygon
from typer.testing import CliRunner

from gcs_planner.cli.main import app
from gcs_planner.field.frame import Frame
from gcs_planner.field.geojson import load_field
from gcs_planner.mission import MissionOptions, build_mission
from gcs_planner.mission.items import FenceCircle, FencePolygon, quantize_deg

TOL_M = 0.02  # lat/lon quantisation of the fence (1e-7 deg is 1.1 cm)
STORE_ITEMS = {"px4": 64, "ardupilot": 70}  # measured on the real stacks (README, Mission files)


def parts(geom) -> list[Polygon]:
    return list(getattr(geom, "geoms", [geom]))


def to_xy(frame: Frame, geom):
    return shapely.transform(geom, lambda ll: frame.xy(ll[:, 1], ll[:, 0]))


def zone_holds(frame: Frame, zone, part_xy: Polygon) -> bool:
    if isinstance(zone, FenceCircle):
        centre = frame.xy(zone.lat, zone.lon)[0]
        far = max(math.dist(centre, p) for p in np.asarray(part_xy.exterior.coords))  # a vertex is farthest
        return far <= zone.radius_m + TOL_M
    ring = frame.xy(np.array([v[0] for v in zone.vertices]), np.array([v[1] for v in zone.vertices]))
    return Polygon(ring).buffer(TOL_M).covers(part_xy)


def zone_shape(frame: Frame, zone):
    if isinstance(zone, FenceCircle):
        return Point(frame.xy(zone.lat, zone.lon)[0]).buffer(zone.radius_m, quad_segs=64)
    ring = frame.xy(np.array([v[0] for v in zone.vertices]), np.array([v[1] for v in zone.vertices]))
    return Polygon(ring)


def check_fence(fld, route, mission) -> list[str]:
    """Every rule of the fence against the field; returns the names of obstacles held by no zone."""
    frame = Frame(fld.start.lat, fld.start.lon, 0.0)
    inclusion = [z for z in mission.fence if z.inclusion]
    exclusion = [z for z in mission.fence if not z.inclusion]
    if fld.boundary is None:
        assert inclusion == []
    else:
        (incl,) = inclusion
        assert isinstance(incl, FencePolygon)
        ring = list(fld.boundary.geometry.exterior.coords)[:-1]
        assert incl.vertices == tuple((quantize_deg(lat), quantize_deg(lon)) for lon, lat in ring)
        # and as a shape: the inclusion zone is the boundary (within the quantisation)
        bound = to_xy(frame, fld.boundary.geometry)
        held = zone_shape(frame, incl)
        assert held.symmetric_difference(Polygon(bound.exterior)).area < TOL_M * bound.length
    unheld = []
    for area in fld.obstacles:
        for part in parts(to_xy(frame, area.geometry)):
            if not any(zone_holds(frame, z, part) for z in exclusion):
                unheld.append(area.name)
    assert set(unheld) <= set(mission.fence_omitted), sorted(set(unheld) - set(mission.fence_omitted))
    assert set(mission.fence_omitted) <= {a.name for a in fld.obstacles}
    items = sum(len(z.vertices) if isinstance(z, FencePolygon) else 1 for z in mission.fence)
    assert items <= STORE_ITEMS[mission.dialect]
    if mission.fence_omitted:
        assert items > STORE_ITEMS[mission.dialect] - 8 or mission.dialect == "ardupilot"  # only when full
    path = np.asarray(route.path, dtype=float)
    line = LineString(frame.xy(path[:, 0], path[:, 1]))
    for z in exclusion:
        assert zone_shape(frame, z).distance(line) > 0.0, z  # the path never enters a zone
    if inclusion:
        assert zone_shape(frame, inclusion[0]).buffer(1e-3).covers(line)
    return unheld


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_bundled_fence_matches_the_field(name: str, dialect: str) -> None:
    p = planned(name)
    fld = load_field(Path(__file__).resolve().parents[2] / "missions" / f"{name}.geojson")
    assert fld.obstacles, name
    mission = build_mission(p.route, MissionOptions(), dialect)  # type: ignore[arg-type]
    unheld = check_fence(fld, p.route, mission)
    if name != "estate":  # the estate's 80 obstacles overflow both stores (see the omission test)
        assert unheld == [] and mission.fence_omitted == ()
    else:
        assert unheld and set(unheld) == set(mission.fence_omitted)
    assert not mission.fence or any(isinstance(z, FenceCircle) for z in mission.fence) or name == "fig5_nine"
    no_fence = build_mission(p.route, MissionOptions(fence=False), dialect)  # type: ignore[arg-type]
    assert no_fence.fence == ()


# -- a field whose obstacles overflow the store: the omitted are named --------------------------


def grid_field() -> str:
    """81 small crowns on a 12 m grid, a checkpoint between every four: the path passes between
    every pair, so no zone may merge two crowns and 81 circles + the boundary overflow both stores."""
    crowns = [circle(12 * i + 12, 12 * j + 12, 1.5) for i in range(9) for j in range(9)]
    pts = [(12 * i + 18, 12 * j + 18) for i in range(8) for j in range(8)]
    return field_text(pts, crowns, rect(-10, -10, 130, 130), mission={"safety_margin_m": 1.0})


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_a_full_store_names_the_obstacles_left_out(tmp_path: Path, dialect: str) -> None:
    path = tmp_path / "grid.geojson"
    path.write_text(grid_field())
    out = tmp_path / "out"
    res = CliRunner().invoke(
        app, ["plan", str(path), "-o", str(out), "--time-limit-s", "2", "--autopilot", dialect]
    )
    assert res.exit_code == 0, res.output
    omitted = json.loads((out / "summary.json").read_text())["fence_omitted"]
    expected = {"px4": 81 + 4 - 64, "ardupilot": 81 - (560 - 4 - 34 - 1) // 13}[dialect]
    assert len(omitted) == expected, omitted
    (warn,) = [ln for ln in res.stderr.splitlines() if "fence store is full" in ln]
    assert warn.startswith(f"warning: the {dialect} fence store is full: {expected} obstacle(s) are not in ")
    assert ", ".join(omitted[:8]) + f" and {expected - 8} more" in warn
    # the written fence holds every other crown, each in a zone of its own
    from gcs_planner.mission import read_plan

    mission = read_plan((out / "mission.plan").read_text())
    fld = load_field(path)
    frame = Frame(fld.start.lat, fld.start.lon, 0.0)
    exclusion = [z for z in mission.fence if not z.inclusion]
    assert len(exclusion) == 81 - expected
    for area in fld.obstacles:
        held = [z for z in exclusion if zone_holds(frame, z, to_xy(frame, area.geometry))]
        assert (len(held) == 1) == (area.name not in omitted), area.name
