"""A checkpoint no photo can cover is reported, not flown, and does not stop the plan; every
planning command prints the warnings `validate` prints, in its words."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from fieldkit import circle, field_text, rect
from shapely.geometry import LineString

from gcs_planner.field.frame import Frame
from gcs_planner.mission import read_plan
from gcs_planner.mission.items import FenceCircle

ROOT = Path(__file__).resolve().parents[2]
SITE = (2.8167, 101.5012)


def gcs(*args: str) -> subprocess.CompletedProcess[str]:
    res = subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert "Traceback" not in res.stderr, res.stderr[-3000:]
    return res


@pytest.fixture(scope="module")
def deep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """C2 sits at the centre of a 60 m crown: with a 10 m coverage radius nothing within 20 m is free."""
    path = tmp_path_factory.mktemp("deep") / "deep.geojson"
    pts = [(40, 0), (0, 120), (-40, 0), (15, 120)]
    path.write_text(
        field_text(pts, [circle(0, 120, 30)], mission={"coverage_radius_m": 10, "search_radius_m": 5})
    )
    return path


def warning_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("warning: ")]


def test_plan_flies_the_others_and_reports_the_uncoverable_one(deep: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = gcs("plan", str(deep), "-o", str(out), "--time-limit-s", "2")
    assert res.returncode == 0, res.stderr
    (warn,) = warning_lines(res.stderr)
    assert "('C2'): checkpoint is under an obstacle with no reachable free point within 20 m" in warn
    assert "not flown (uncoverable)" in warn
    summary = json.loads((out / "summary.json").read_text())
    assert summary["uncoverable"] == ["C2"]
    assert sorted(summary["visiting_order"]) == ["C1", "C3", "C4"]
    feats = json.loads((out / "route.geojson").read_text())["features"]
    visits = [f["properties"]["name"] for f in feats if f["properties"]["role"] == "visit"]
    (unc,) = [f for f in feats if f["properties"]["role"] == "uncoverable"]
    assert sorted(visits) == ["C1", "C3", "C4"]
    assert unc["properties"] == {"role": "uncoverable", "name": "C2", "coverage_loss_pct": 100}
    field_doc = json.loads(deep.read_text())
    (c2,) = [f for f in field_doc["features"] if f["properties"].get("name") == "C2"]
    assert unc["geometry"]["coordinates"] == c2["geometry"]["coordinates"]
    # the mission flies nowhere near C2 (it is 30 m inside the crown) and stays clear of the crown
    mission = read_plan((out / "mission.plan").read_text())
    frame = Frame(*SITE)
    wps = np.array([[it.x, it.y] for it in mission.items if it.command == 16])
    xy = frame.xy(wps[:, 0], wps[:, 1])
    c2_xy = frame.xy(c2["geometry"]["coordinates"][1], c2["geometry"]["coordinates"][0])[0]
    assert np.hypot(*(xy - c2_xy).T).min() > 30
    crown = circle(0, 120, 30)  # the field's own polygon
    assert LineString(np.vstack([[0, 0], xy, [0, 0]])).distance(crown) >= 2 - 0.05


def test_strict_makes_it_an_error_before_anything_is_written(deep: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = gcs("plan", str(deep), "-o", str(out), "--strict")
    assert res.returncode == 2
    (line,) = res.stderr.strip().splitlines()
    assert line.startswith("error: feature ") and "('C2')" in line and "(--strict)" in line
    assert not out.exists()


def test_validate_warns_the_same_words_and_strict_fails(deep: Path) -> None:
    ok = gcs("validate", str(deep))
    assert ok.returncode == 0, ok.stderr
    planned = gcs("export", str(deep), "-o", str(deep.with_suffix(".plan")), "--time-limit-s", "2")
    assert planned.returncode == 0, planned.stderr
    assert warning_lines(ok.stdout) == warning_lines(planned.stderr) != []
    strict = gcs("validate", str(deep), "--strict")
    assert strict.returncode == 2 and "(--strict)" in strict.stderr


def test_pareto_sweeps_the_others_and_lists_it(deep: Path, tmp_path: Path) -> None:
    res = gcs(
        "pareto", str(deep), "-o", str(tmp_path), "--r-steps", "2", "--weights", "1", "--time-limit-s", "2"
    )
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "pareto.json").read_text())["uncoverable"] == ["C2"]


def test_plan_repeats_what_fix_changed_as_validate_does(tmp_path: Path) -> None:
    bow = shapely.Polygon([(20, 20), (30, 30), (30, 20), (20, 30)])  # self-intersecting
    path = tmp_path / "bow.geojson"
    path.write_text(field_text([(50, 0), (0, 50)], [rect(-40, -40, -30, -30)]))
    doc = json.loads(path.read_text())
    frame = Frame(*SITE)
    ll = frame.latlon(np.asarray(bow.exterior.coords))
    doc["features"].append(
        {
            "type": "Feature",
            "properties": {"role": "obstacle", "name": "bow"},
            "geometry": {"type": "Polygon", "coordinates": [[[lon, lat] for lat, lon in ll]]},
        }
    )
    path.write_text(json.dumps(doc))
    val = gcs("validate", str(path), "--fix")
    plan = gcs("plan", str(path), "--fix", "-o", str(tmp_path / "out"), "--time-limit-s", "2")
    assert val.returncode == plan.returncode == 0, plan.stderr
    warnings = warning_lines(val.stdout)
    assert len(warnings) == 1 and "('bow'): repaired invalid polygon (self-intersection at lon" in warnings[0]
    assert warning_lines(plan.stderr) == warnings


def test_a_boundary_hole_is_an_obstacle_with_its_margin_and_a_fence_zone(tmp_path: Path) -> None:
    """The route keeps the safety margin from a hole in the boundary, and the fence excludes it."""
    hole = rect(-15, 20, 15, 60)
    boundary = rect(-60, -20, 60, 100).difference(hole)
    path = tmp_path / "holed.geojson"
    path.write_text(
        field_text([(0, 80), (-40, 40), (40, 40)], boundary=boundary, mission={"safety_margin_m": 3})
    )
    out = tmp_path / "out"
    res = gcs("plan", str(path), "-o", str(out), "--time-limit-s", "2")
    assert res.returncode == 0, res.stderr
    route = json.loads((out / "route.geojson").read_text())["features"][0]["geometry"]["coordinates"]
    frame = Frame(*SITE)
    xy = frame.xy(np.array([p[1] for p in route]), np.array([p[0] for p in route]))
    assert LineString(xy).distance(hole) >= 3 - 0.01
    fence = read_plan((out / "mission.plan").read_text()).fence
    exclusions = [p for p in fence if not p.inclusion]
    assert len(exclusions) == 1
    zone = exclusions[0]
    if isinstance(zone, FenceCircle):  # a round hole may be fenced by its circle
        zone = shapely.Point(frame.xy(np.array([zone.lat]), np.array([zone.lon]))[0]).buffer(
            zone.radius_m, 256
        )
    else:
        zone = shapely.Polygon(frame.xy(*np.array(zone.vertices).T))
    assert zone.covers(hole.buffer(-0.01)) and zone.area < hole.area * 1.1
