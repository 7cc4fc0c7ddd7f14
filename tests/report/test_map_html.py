"""map.html without a browser: what the page embeds equals what the files beside it say.

References are the other outputs of the same command, read back as plain JSON (route.geojson,
mission.plan, pareto.json, the field file itself) and distances in a local projection written out
here; none of them goes through report/map_layers.
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mapkit import EVIL, MISSED, SCENARIO2, page_data, tiny_page
from shapely.geometry import Point, Polygon

from gcs_planner.report import map_assets
from gcs_planner.report.map_html import render_map_html

TOL = 1e-7  # degrees: the page rounds to 7 decimals


def close(a: Any, b: Any, tol: float = TOL) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=0, atol=tol))


def visit_positions(data: dict[str, Any], plan: dict[str, Any]) -> list[tuple[str, float, float, bool]]:
    """(name, lat, lon, relocated) per visit, expanded as the page's script does."""
    moved = {r["cp"]: r for r in plan["relocations"]}
    out = []
    for cp in plan["order"]:
        c, r = data["checkpoints"][cp], moved.get(cp)
        out.append((c["name"], (r or c)["lat"], (r or c)["lon"], r is not None))
    return out


def local_metres(lat0: float, lon0: float):
    """Equirectangular metres about (lat0, lon0) with WGS84's radii of curvature: a few mm over 500 m."""
    a, e2 = 6378137.0, 6.69437999014e-3
    s = math.sin(math.radians(lat0))
    m = a * (1 - e2) / (1 - e2 * s * s) ** 1.5
    n = a / math.sqrt(1 - e2 * s * s)

    def xy(ring: list[list[float]]) -> list[tuple[float, float]]:
        return [
            (math.radians(lon - lon0) * n * math.cos(math.radians(lat0)), math.radians(lat - lat0) * m)
            for lat, lon in ring
        ]

    return xy


@pytest.fixture(scope="module")
def plan_page(s2_plan: Path) -> dict[str, Any]:
    return page_data((s2_plan / "map.html").read_text())


def test_plan_page_route_and_visits_equal_route_geojson(s2_plan: Path, plan_page: dict[str, Any]) -> None:
    gj = json.loads((s2_plan / "route.geojson").read_text())
    route = gj["features"][0]
    visits = sorted(gj["features"][1:], key=lambda f: f["properties"]["order"])
    [plan] = plan_page["plans"]
    assert plan_page["kind"] == "plan" and plan_page["shown_plan"] == plan["id"]
    [segment] = plan["route"]
    assert close(segment["latlon"], [[lat, lon] for lon, lat in route["geometry"]["coordinates"]])
    got = visit_positions(plan_page, plan)
    assert [g[0] for g in got] == [v["properties"]["name"] for v in visits]
    assert close([g[1:3] for g in got], [v["geometry"]["coordinates"][::-1] for v in visits])
    assert [g[3] for g in got] == [v["properties"]["relocated"] for v in visits]
    moved = {plan_page["checkpoints"][r["cp"]]["name"]: r for r in plan["relocations"]}
    for v in visits:
        p = v["properties"]
        if p["relocated"]:
            r, c = moved[p["name"]], next(c for c in plan_page["checkpoints"] if c["name"] == p["name"])
            assert math.isclose(r["offset_m"], p["offset_m"], abs_tol=1e-6)
            assert math.isclose(r["coverage_loss_pct"], p["coverage_loss_pct"], abs_tol=1e-6)
            assert close([c["lon"], c["lat"]], p["original"]) and c["under_obstacle"]
    summary = json.loads((s2_plan / "summary.json").read_text())
    assert len(plan["relocations"]) == summary["relocated"] == 10
    assert plan["search_radius_m"] == summary["search_radius_m"]
    assert math.isclose(plan["path_length_m"], summary["path_length_m"], abs_tol=1e-3)
    assert math.isclose(plan["coverage_loss_pct"], summary["coverage_loss_pct"], abs_tol=1e-4)


def test_plan_page_field_and_fence_equal_the_files(s2_plan: Path, plan_page: dict[str, Any]) -> None:
    field = json.loads(SCENARIO2.read_text())
    feats = field["features"]
    start = next(f for f in feats if f["properties"]["role"] == "start")["geometry"]["coordinates"]
    assert close(plan_page["origin"], [start[1], start[0]])
    obstacles = [f for f in feats if f["properties"]["role"] == "obstacle"]
    assert [o["name"] for o in plan_page["obstacles"]] == [o["properties"].get("name") for o in obstacles]
    for got, want in zip(plan_page["obstacles"], obstacles, strict=True):
        parts = want["geometry"]["coordinates"]
        parts = parts if want["geometry"]["type"] == "MultiPolygon" else [parts]
        assert len(got["polygons"]) == len(parts)
        for g, w in zip(got["polygons"], parts, strict=True):
            assert close(g[0], [[lat, lon] for lon, lat in w[0]])
    boundary = next(f for f in feats if f["properties"]["role"] == "boundary")["geometry"]["coordinates"]
    assert close(plan_page["boundary"]["polygons"][0][0], [[lat, lon] for lon, lat in boundary[0]])
    names = [f["properties"].get("name") for f in feats if f["properties"]["role"] == "checkpoint"]
    assert [c["name"] for c in plan_page["checkpoints"]] == names
    geofence = json.loads((s2_plan / "mission.plan").read_text())["geoFence"]
    zones = list(plan_page["fence"])
    assert len(zones) == len(geofence["polygons"]) + len(geofence["circles"])
    for want in geofence["polygons"]:  # each polygon drawn as written
        hit = [z for z in zones if z["inclusion"] == want["inclusion"] and close(z["ring"], want["polygon"])]
        assert hit, want
        zones.remove(hit[0])
    xy = local_metres(*plan_page["origin"])
    for want in geofence["circles"]:  # each circle drawn as a ring on its radius
        (cx, cy), radius = xy([want["circle"]["center"]])[0], want["circle"]["radius"]
        hit = [
            z
            for z in zones
            if z["inclusion"] == want["inclusion"]
            and max(abs(math.hypot(x - cx, y - cy) - radius) for x, y in xy(z["ring"])) < 0.05
        ]
        assert hit, want
        zones.remove(hit[0])
    assert plan_page["fence_note"] == "as written to mission.plan"


def test_margins_lie_the_safety_margin_around_each_obstacle(plan_page: dict[str, Any]) -> None:
    margin = plan_page["safety_margin_m"]
    assert margin == 2.0
    xy = local_metres(*plan_page["origin"])
    obstacles = [Polygon(xy(p[0])) for o in plan_page["obstacles"] for p in o["polygons"]]
    margins = [Polygon(xy(m["polygons"][0][0])) for m in plan_page["margins"]]
    assert len(margins) == len(obstacles) == 18
    for grown, raw in zip(margins, obstacles, strict=True):
        assert grown.contains(raw)
        gaps = [raw.exterior.distance(Point(p)) for p in grown.exterior.coords]
        # vertices on the margin circle; 7 decimals move each end of a distance by up to 0.8 cm
        assert margin - 0.02 <= min(gaps) and max(gaps) <= margin + 0.02


def test_page_is_self_contained(s2_plan: Path) -> None:
    html = (s2_plan / "map.html").read_text()
    assert not re.search(r"<(script|img|iframe|link)\b[^>]*\b(src|href)\s*=", html, re.I)
    styles = "".join(re.findall(r"<style>(.*?)</style>", html, re.S))
    assert "url(data:image/png;base64," in styles
    assert re.findall(r"url\(\s*['\"]?(?!data:|#)", styles) == []  # images inline; #: IE-only VML
    assert "@import" not in styles
    assert html.count("<script") == 3 and html.count("</script>") == 3  # data, Leaflet, ours
    assert "BSD-2-Clause" in html and "@preserve" in html  # Leaflet's licence and own header travel with it
    assert len(html.encode()) < 400_000


def test_pareto_page_equals_pareto_json(s2_pareto: Path) -> None:
    html = (s2_pareto / "map.html").read_text()
    data, doc = page_data(html), json.loads((s2_pareto / "pareto.json").read_text())
    assert data["kind"] == "pareto" and data["pareto"]["chosen"] == doc["chosen"]
    points = data["pareto"]["candidates"]
    assert len(points) == len(doc["candidates"]) == 12
    for p, c in zip(points, doc["candidates"], strict=True):
        assert (p["radius_m"], p["d_weight"], p["dominated"]) == (c["R"], c["weight"], c["dominated"])
        assert math.isclose(p["path_length_m"], c["path_length_m"], abs_tol=1e-3)
        assert math.isclose(p["coverage_loss_pct"], c["coverage_loss_pct"], abs_tol=1e-4)
        assert (p["plan"] is None) == c["dominated"]
    views = {v["id"]: v for v in data["plans"]}
    assert len(views) == len(doc["front"])
    for front in doc["front"]:
        view = views[points[front["index"]]["plan"]]
        assert close(view["route"][0]["latlon"][1:-1], front["route_latlon"][1:-1])
        got = visit_positions(data, view)
        assert [g[0] for g in got] == front["visiting_order"]
        moved = {g[0]: g[1:3] for g in got if g[3]}
        assert moved.keys() == front["relocations"].keys()
        for name, pos in front["relocations"].items():
            assert close(moved[name], pos)
        assert view["search_radius_m"] == front["R"]
    assert data["shown_plan"] == points[doc["chosen"]]["plan"]
    for p in points:  # one clickable group per candidate in the chart
        assert f'id="gcs-cand-{p["index"]}"' in html


def test_flight_page_marks_what_the_report_judged(s2_flight: dict[str, Any]) -> None:
    report, track = s2_flight["report"], s2_flight["track"]
    missed = [c["name"] for c in report["checkpoints"] if c["status"] == "missed"]
    assert sorted(missed) == sorted(MISSED)
    before = page_data(s2_flight["before"])
    assert before["kind"] == "plan" and before["flight"] is None and before["fence_note"] == "as uploaded"
    data = page_data((s2_flight["dir"] / "map.html").read_text())
    assert data["kind"] == "flight"
    assert [t["group"] for t in data["flight"]["tracks"]] == [""]
    assert close(data["flight"]["tracks"][0]["latlon"], [[p.lat, p.lon] for p in track])
    [plan] = data["plans"]
    names = [data["checkpoints"][cp]["name"] for cp in plan["order"]]
    assert names == [c["name"] for c in report["checkpoints"]]
    assert [v["status"] for v in data["flight"]["visits"]] == [c["status"] for c in report["checkpoints"]]
    assert "48/50 checkpoints reached, 2 missed" in data["flight"]["summary"]
    assert len(data["fence"]) == len(s2_flight["mission"].fence)


def test_mission_file_page_has_its_stops_and_fence(s2_plan: Path) -> None:
    from gcs_planner.mission.export import load_mission_file
    from gcs_planner.report.map_layers import upload_map

    mission = load_mission_file(s2_plan / "mission.plan")
    data = upload_map(mission, None, "edited.plan")
    items = json.loads((s2_plan / "mission.plan").read_text())["mission"]["items"]
    stops = [it for it in items if it["command"] == 16 and it["params"][0] > 0]  # waypoints with a hold
    assert [c["name"] for c in data["checkpoints"]] == [f"item {it['doJumpId'] - 1}" for it in stops]
    assert close([[c["lat"], c["lon"]] for c in data["checkpoints"]], [it["params"][4:6] for it in stops])
    assert data["obstacles"] == [] and len(data["fence"]) == 19
    assert "</script>" in render_map_html(data)


@pytest.mark.parametrize("name", [EVIL, "%%LEAFLET_JS%%", "%%DATA%%"])
def test_names_stay_data(name: str) -> None:
    html = tiny_page(name)
    assert html.count("</script>") == 3 and html.count("@preserve") == 1
    data = page_data(html)
    assert data["checkpoints"][0]["name"] == data["plans"][0]["route"][0]["group"] == name


def test_missing_leaflet_is_one_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    def gone(name: str) -> Any:
        raise importlib.metadata.PackageNotFoundError(name)

    map_assets.leaflet.cache_clear()
    monkeypatch.setattr(importlib.metadata, "distribution", gone)
    try:
        with pytest.raises(map_assets.MapAssetError, match=r"pip install 'xstatic-leaflet>=1\.9\.3,<2'"):
            map_assets.leaflet()
    finally:
        map_assets.leaflet.cache_clear()


def test_plan_writes_nothing_when_the_map_cannot_be_made(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from typer.testing import CliRunner

    from gcs_planner.cli.main import app

    def refuse() -> Any:
        raise map_assets.MapAssetError("map.html needs Leaflet, which is not installed: pip install ...")

    monkeypatch.setattr("gcs_planner.report.map_html.leaflet", refuse)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["plan", str(SCENARIO2), "-o", str(out)])
    assert res.exit_code == 2
    assert res.output.strip().splitlines()[-1] == (
        "error: map.html needs Leaflet, which is not installed: pip install ..."
    )
    assert not out.exists() or list(out.iterdir()) == []
