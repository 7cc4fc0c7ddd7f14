"""Polygons judged where they are flown: in the ENU plane, across the antimeridian and at a pole.

The references are independent of the code under test: the same field shifted by 180 degrees of
longitude (the ellipsoid is symmetric about its axis, so every metric figure must come out the
same) and, at the pole, the area of a square written out from the meridian's degree length.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.errors import FieldError
from gcs_planner.field.geojson import parse_field
from gcs_planner.field.scene import build_scene

D = 0.0001  # ~11 m of latitude


def feature(role: str, gtype: str, coords: object, name: str | None = None) -> dict:
    props = {"role": role} | ({"name": name} if name else {})
    return {"type": "Feature", "properties": props, "geometry": {"type": gtype, "coordinates": coords}}


def wrap(lon: float) -> float:
    return (lon + 180.0) % 360.0 - 180.0


def field_doc(lon0: float, lat0: float, obstacle: dict, extra: list[dict] | None = None) -> str:
    """Start at (lon0, lat0), two checkpoints east and west of it, the obstacle north of it."""
    feats = [
        feature("start", "Point", [wrap(lon0), lat0]),
        feature("checkpoint", "Point", [wrap(lon0 + 6 * D), lat0], "E"),
        feature("checkpoint", "Point", [wrap(lon0 - 6 * D), lat0], "W"),
        obstacle,
        *(extra or []),
    ]
    return json.dumps({"type": "FeatureCollection", "features": feats})


def square(lon_a: float, lon_b: float, lat_a: float, lat_b: float) -> list[list[float]]:
    return [[lon_a, lat_a], [lon_b, lat_a], [lon_b, lat_b], [lon_a, lat_b], [lon_a, lat_a]]


def obstacle_areas(text: str, fix: bool = False) -> list[float]:
    scene = build_scene(parse_field(text, fix=fix))
    return sorted(p.area for p in scene.obstacles)


@given(st.floats(-2.0, 2.0), st.floats(-60.0, 60.0), st.floats(0.2, 0.8))
@settings(max_examples=25, deadline=None)
def test_an_obstacle_across_the_antimeridian_is_the_same_obstacle_as_at_lon_0(
    dlon_cells: float, lat0: float, frac: float
) -> None:
    """Vertices at 179.99.. and -179.99..: one small square, not a band round the globe."""
    lo, hi = 180.0 - frac * 3 * D, 180.0 + (1 - frac) * 3 * D  # straddles 180
    lon0 = 180.0 + dlon_cells * D
    ring = [[wrap(x), y] for x, y in square(lo, hi, lat0 + 2 * D, lat0 + 4 * D)]
    here = obstacle_areas(field_doc(lon0, lat0, feature("obstacle", "Polygon", [ring], "crown")))
    ref_ring = [[x - 180.0, y] for x, y in square(lo, hi, lat0 + 2 * D, lat0 + 4 * D)]
    ref = obstacle_areas(field_doc(lon0 - 180.0, lat0, feature("obstacle", "Polygon", [ref_ring], "crown")))
    assert len(here) == len(ref) == 1
    assert here[0] == pytest.approx(ref[0], rel=1e-9)


def test_rfc7946_split_multipolygon_is_one_obstacle() -> None:
    """RFC 7946 3.1.9: a polygon crossing the antimeridian is cut into two parts at +-180."""
    lat0 = -17.0  # Fiji's latitude, where this is not hypothetical
    east = square(179.9998, 180.0, lat0 + 2 * D, lat0 + 4 * D)
    west = square(-180.0, -179.9998, lat0 + 2 * D, lat0 + 4 * D)
    split = feature("obstacle", "MultiPolygon", [[east], [west]], "shed")
    text = field_doc(180.0, lat0, split)
    scene = build_scene(parse_field(text))
    assert len(scene.obstacles) == 1, [p.wkt[:80] for p in scene.obstacles]
    ref_ring = square(-0.0002, 0.0002, lat0 + 2 * D, lat0 + 4 * D)
    ref = obstacle_areas(field_doc(0.0, lat0, feature("obstacle", "Polygon", [ref_ring], "shed")))
    assert scene.obstacles[0].area == pytest.approx(ref[0], rel=1e-6)


def test_a_square_round_the_north_pole_is_valid_with_the_area_of_its_diagonals() -> None:
    lat = 90.0 - 1e-4
    ring = [[lon, lat] for lon in (0.0, 90.0, 180.0, -90.0, 0.0)]
    feats = [
        feature("start", "Point", [0.0, 90.0 - 5e-4]),
        feature("checkpoint", "Point", [90.0, 90.0 - 5e-4], "A"),
        feature("checkpoint", "Point", [-150.0, 90.0 - 4e-4], "B"),
        feature("obstacle", "Polygon", [ring], "mast"),
    ]
    text = json.dumps({"type": "FeatureCollection", "features": feats})
    scene = build_scene(parse_field(text))
    assert len(scene.obstacles) == 1
    # half diagonal: 1e-4 degrees of meridian at the pole, M = a (1 - e^2) / (1 - e^2)^(3/2)
    a, e2 = 6378137.0, 6.69437999014e-3
    r = np.radians(1e-4) * a * (1 - e2) / (1 - e2) ** 1.5
    assert scene.obstacles[0].area == pytest.approx(2 * r * r, rel=1e-4)


def test_a_bowtie_across_the_antimeridian_is_located_in_lon_lat_and_fix_keeps_both_lobes() -> None:
    lat0 = 10.0
    ring = [
        [179.9999, lat0 + 2 * D],
        [-179.9999, lat0 + 4 * D],
        [-179.9999, lat0 + 2 * D],
        [179.9999, lat0 + 4 * D],
        [179.9999, lat0 + 2 * D],
    ]
    text = field_doc(180.0, lat0, feature("obstacle", "Polygon", [ring], "bow"))
    with pytest.raises(FieldError) as err:
        parse_field(text)
    (line,) = err.value.problems
    assert re.search(r"invalid polygon: self-intersection at lon -?180\.0000000, lat 10\.0003000", line), line
    assert "--fix" in line
    fixed = parse_field(text, fix=True)
    assert any("repaired invalid polygon" in w for w in fixed.warnings)
    parts = build_scene(fixed).obstacles
    assert len(parts) == 2  # both lobes (buffer(0) would keep one)
    lobes = sum(p.area for p in parts)
    box_ring = [[wrap(x), y] for x, y in square(179.9999, 180.0001, lat0 + 2 * D, lat0 + 4 * D)]
    box = build_scene(
        parse_field(field_doc(180.0, lat0, feature("obstacle", "Polygon", [box_ring])))
    ).obstacles[0]
    assert lobes == pytest.approx(box.area / 2, rel=1e-3)


def test_a_polygon_on_one_line_says_it_has_zero_area_with_or_without_fix() -> None:
    ring = [[101.5 + k * D, 2.8 + 2 * D + k * D] for k in (0, 1, 2, 0)]
    text = field_doc(101.5, 2.8, feature("obstacle", "Polygon", [ring], "post"))
    for fix in (False, True):
        with pytest.raises(FieldError) as err:
            parse_field(text, fix=fix)
        assert err.value.problems == [
            "feature 3 ('post'): polygon has zero area: its vertices lie on one line"
        ]


def test_boundary_holes_become_obstacles_and_the_boundary_keeps_its_outer_ring() -> None:
    outer = square(101.5 - 20 * D, 101.5 + 20 * D, 2.8 - 20 * D, 2.8 + 20 * D)
    hole = square(101.5 - 2 * D, 101.5 + 2 * D, 2.8 + 3 * D, 2.8 + 6 * D)[::-1]
    fld = parse_field(field_doc(101.5, 2.8, feature("boundary", "Polygon", [outer, hole], "block")))
    assert fld.boundary is not None and not fld.boundary.geometry.interiors
    names = [o.name for o in fld.obstacles]
    assert names == ["block hole 1"]
    assert shapely.equals(fld.obstacles[0].geometry, shapely.Polygon(hole))


def test_deep_nesting_and_huge_numbers_are_one_line_errors(tmp_path: Path) -> None:
    deep = tmp_path / "deep.geojson"
    deep.write_text('{"type": "FeatureCollection", "features": ' + "[" * 100_000 + "]" * 100_000 + "}")
    big = tmp_path / "big.geojson"
    big.write_text(
        field_doc(
            101.5, 2.8, feature("obstacle", "Polygon", [square(101.5, 101.5001, 2.8002, 2.8003)], "o")
        ).replace('"name": "E"', '"name": "E", "coverage_radius_m": ' + "7" * 5000)
    )
    for path, expected in ((deep, "nested too deeply"), (big, "coverage_radius_m must be a positive number")):
        res = subprocess.run(
            [sys.executable, "-m", "gcs_planner", "validate", str(path)], capture_output=True, text=True
        )
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr[-500:]
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], lines
