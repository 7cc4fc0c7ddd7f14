"""Exports read back by readers that share nothing with the writers, compared with the field file.

- `.waypoints`: pymavlink's mission loader (mavwp);
- `.kml`: the XML parser of the standard library, coordinates taken as KML defines them,
  "lon,lat[,alt]" (the field's longitudes are near 101.5, its latitudes near 2.8, so a swap
  cannot pass);
- `.geojson`: the export's points made into a field again (start at the route's home, each visit
  a checkpoint) beside the field's own obstacles and boundary, loaded by the field loader: every
  checkpoint comes back where the field has it (or, relocated, says where it was), and the
  LineString keeps the safety margin with shapely.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely
from bundled import MISSIONS, planned
from missionkit import sample_route
from pymavlink import mavwp
from shapely.geometry import LineString, Point

from gcs_planner.field.frame import Frame
from gcs_planner.field.geojson import load_field, parse_field
from gcs_planner.mission import MissionOptions
from gcs_planner.mission.export import export_mission

NS = {"k": "http://www.opengis.net/kml/2.2"}
E7_HALF = 0.5e-7 + 1e-12  # mission items carry degE7 integers
FIELDS = ["fig5_nine", "scenario2"]  # scenario2 relocates 10 checkpoints


def field_points(name: str) -> dict[str, tuple[float, float]]:
    """checkpoint name -> (lat, lon), read from the GeoJSON text itself ([lon, lat] order)."""
    doc = json.loads((MISSIONS / f"{name}.geojson").read_text())
    out = {}
    for i, f in enumerate(doc["features"]):
        props = f.get("properties") or {}
        if props.get("role") == "checkpoint" and f["geometry"]["type"] == "Point":
            lon, lat = f["geometry"]["coordinates"][:2]
            out[props.get("name", f"P{i}")] = (lat, lon)
    return out


def where_flown(name: str) -> dict[str, tuple[float, float]]:
    """name -> (lat, lon) the visit is flown at: the field's checkpoint unless relocated."""
    pts = field_points(name)
    return {v.name: ((v.lat, v.lon) if v.relocated else pts[v.name]) for v in planned(name).route.visits}


def kml_coords(text: str) -> list[tuple[float, float, float]]:
    out = []
    for triple in text.split():
        lon, lat, *alt = (float(t) for t in triple.split(","))
        out.append((lat, lon, alt[0] if alt else 0.0))
    return out


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_waypoints_through_pymavlink(tmp_path: Path, name: str, autopilot: str) -> None:
    p = planned(name)
    out = export_mission(p.route, tmp_path / "m.waypoints", MissionOptions(hold_s=2), autopilot)  # type: ignore[arg-type]
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(out)) == loader.count() > 0
    rows = [loader.wp(i) for i in range(loader.count())]
    home = rows[0]
    assert (home.frame, home.command) == (0, 16)
    assert abs(home.x - p.field.start.lat) <= E7_HALF and abs(home.y - p.field.start.lon) <= E7_HALF
    assert abs(home.z - p.field.start_amsl_m) < 1e-3
    stops = [(r.x, r.y) for r in rows[1:] if r.command == 16 and r.param1 > 0]
    flown = where_flown(name)
    want = [flown[v.name] for v in sorted(p.route.visits, key=lambda v: v.order)]
    assert len(stops) == len(want) == len(field_points(name)) - len(p.uncoverable)
    for (lat, lon), (wlat, wlon) in zip(stops, want, strict=True):  # on the wire: degE7, rounded
        assert abs(lat - wlat) <= E7_HALF and abs(lon - wlon) <= E7_HALF
    takeoff = next(r for r in rows if r.command == 22)
    assert takeoff.z == p.route.altitude_m and takeoff.frame == 3
    assert all(r.frame in (0, 2, 3) for r in rows)


@pytest.mark.parametrize("name", FIELDS)
def test_kml_read_as_xml_is_lon_lat(tmp_path: Path, name: str) -> None:
    p = planned(name)
    out = export_mission(p.route, tmp_path / "r.kml", MissionOptions(), "px4")
    root = ET.parse(out).getroot()
    assert root.tag == "{http://www.opengis.net/kml/2.2}kml"
    marks = root.findall(".//k:Placemark", NS)
    by_name: dict[str, list[ET.Element]] = {}
    for m in marks:
        by_name.setdefault(m.findtext("k:name", namespaces=NS) or "", []).append(m)
    (route_mark,) = by_name["Route"]
    line = kml_coords(route_mark.findtext(".//k:LineString/k:coordinates", namespaces=NS) or "")
    start = p.field.start
    assert abs(line[0][0] - start.lat) < 1e-8 and abs(line[0][1] - start.lon) < 1e-8  # lon,lat order
    assert all(alt == p.route.altitude_m for _, _, alt in line)
    assert len(line) == len(p.route.path)
    flown = where_flown(name)
    for vname, (lat, lon) in flown.items():
        (mark,) = by_name[vname]
        ((klat, klon, kalt),) = kml_coords(mark.findtext(".//k:Point/k:coordinates", namespaces=NS) or "")
        assert abs(klat - lat) < 1e-8 and abs(klon - lon) < 1e-8, vname
        assert kalt == p.route.altitude_m
    # the field's own boundary and obstacles, on the ground, closed rings, lon,lat
    doc = json.loads((MISSIONS / f"{name}.geojson").read_text())
    for f in doc["features"]:
        role, geom = f["properties"].get("role"), f["geometry"]
        if role not in ("boundary", "obstacle"):
            continue
        label = "Boundary" if role == "boundary" else f["properties"]["name"]
        rings = [geom["coordinates"][0]] if geom["type"] == "Polygon" else [c[0] for c in geom["coordinates"]]
        got = [
            kml_coords(m.findtext(".//k:outerBoundaryIs//k:coordinates", namespaces=NS) or "")
            for m in by_name[label]
        ]
        for ring in rings:
            want = [(lat, lon) for lon, lat, *_ in ring]
            assert any(
                len(g) == len(want) and all(abs(a[0] - b[0]) < 1e-8 and abs(a[1] - b[1]) < 1e-8
                                            for a, b in zip(g, want, strict=True))
                for g in got
            ), label  # fmt: skip


@pytest.mark.parametrize("name", FIELDS)
def test_geojson_loads_again_as_a_field(tmp_path: Path, name: str) -> None:
    p = planned(name)
    out = export_mission(p.route, tmp_path / "r.geojson", MissionOptions(), "px4")
    doc = json.loads(out.read_text())
    (route_f,) = [f for f in doc["features"] if f["properties"]["role"] == "route"]
    visits = [f for f in doc["features"] if f["properties"]["role"] == "visit"]
    original = json.loads((MISSIONS / f"{name}.geojson").read_text())
    keep = [f for f in original["features"] if f["properties"].get("role") in ("obstacle", "boundary")]
    start = {"type": "Feature", "properties": {"role": "start"},
             "geometry": {"type": "Point", "coordinates": route_f["properties"]["home"]}}  # fmt: skip
    cps = [
        {"type": "Feature", "properties": {"role": "checkpoint", "name": v["properties"]["name"]},
         "geometry": v["geometry"]}
        for v in visits
    ]  # fmt: skip
    again = parse_field(json.dumps({"type": "FeatureCollection", "mission": original.get("mission", {}),
                                    "features": [start, *cps, *keep]}))  # fmt: skip
    fld = load_field(MISSIONS / f"{name}.geojson")
    assert (again.start.lat, again.start.lon) == (fld.start.lat, fld.start.lon)
    pts = field_points(name)
    assert {c.name for c in again.checkpoints} == set(pts) - set(p.uncoverable)
    for v, c in zip(visits, again.checkpoints, strict=True):
        props = v["properties"]
        if props["relocated"]:
            lon0, lat0 = props["original"]
            assert (lat0, lon0) == pts[c.name]
            assert props["offset_m"] > 0 and 0 <= props["coverage_loss_pct"] <= 100
        else:
            assert (c.lat, c.lon) == pts[c.name]  # bit-exact
    assert [v["properties"]["order"] for v in visits] == list(range(len(visits)))
    # the LineString, in lon/lat order, keeps the margin from the field's raw obstacles
    frame = Frame(fld.start.lat, fld.start.lon)
    coords = np.asarray(route_f["geometry"]["coordinates"], dtype=float)
    line = LineString(frame.xy(coords[:, 1], coords[:, 0]))
    for area in fld.obstacles:
        poly = shapely.transform(area.geometry, lambda ll: frame.xy(ll[:, 1], ll[:, 0]))
        assert line.distance(poly) >= fld.mission.safety_margin_m - 0.01, area.name
    for c in again.checkpoints:  # each visit point lies on the LineString
        assert line.distance(Point(frame.xy(c.lat, c.lon)[0])) < 1e-3, c.name


def test_kml_of_a_relocated_visit_says_so(tmp_path: Path) -> None:
    r = sample_route()
    root = ET.parse(export_mission(r, tmp_path / "r.kml", MissionOptions(), "px4")).getroot()
    desc = {
        m.findtext("k:name", namespaces=NS): m.findtext("k:description", namespaces=NS)
        for m in root.findall(".//k:Placemark", NS)
    }
    assert desc["P1"] == "visit 1"
    assert desc["P2"] == "visit 2; relocated 3.9 m, coverage loss 1.2%"  # 1.25 to one decimal
    (route_mark,) = [
        m for m in root.findall(".//k:Placemark", NS) if m.findtext("k:name", namespaces=NS) == "Route"
    ]
    assert route_mark.findtext(".//k:altitudeMode", namespaces=NS) == "relativeToGround"
    assert route_mark.findtext(".//k:tessellate", namespaces=NS) == "1"
    line = kml_coords(route_mark.findtext(".//k:coordinates", namespaces=NS) or "")
    assert [(la, lo) for la, lo, _ in line] == [(round(a, 8), round(b, 8)) for a, b in r.path]
    shed = [
        m for m in root.findall(".//k:Placemark", NS) if m.findtext("k:name", namespaces=NS) == "mill shed"
    ]
    ring = kml_coords(shed[0].findtext(".//k:coordinates", namespaces=NS) or "")
    assert ring[0] == ring[-1] and all(alt == 0 for *_, alt in ring)
    assert shed[0].findtext(".//k:altitudeMode", namespaces=NS) == "clampToGround"


def test_kml_rings_are_closed_once_and_unnamed_obstacles_numbered(tmp_path: Path) -> None:
    import dataclasses

    r = sample_route()
    shed = r.obstacles[0]
    assert shed[0] == shed[-1]  # given closed: not closed again
    opened = (*shed[:-1],)
    r2 = dataclasses.replace(r, obstacles=(shed, opened), obstacle_names=())
    root = ET.parse(export_mission(r2, tmp_path / "r.kml", MissionOptions(), "px4")).getroot()
    rings = {
        m.findtext("k:name", namespaces=NS): kml_coords(m.findtext(".//k:coordinates", namespaces=NS) or "")
        for m in root.findall(".//k:Placemark", NS)
        if m.find(".//k:Polygon", NS) is not None
    }
    assert set(rings) == {"Boundary", "Obstacle 1", "Obstacle 2"}
    assert [(la, lo) for la, lo, _ in rings["Obstacle 1"]] == [(round(a, 8), round(b, 8)) for a, b in shed]
    assert rings["Obstacle 2"] == rings["Obstacle 1"]  # the open ring closed once
    assert len(rings["Boundary"]) == len(r.boundary) + 1
