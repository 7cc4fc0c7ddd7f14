"""RP + PP on whole fields: collision-free, every checkpoint once, the paper's Fig. 4 situations."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from fieldkit import circle, field_text, make_field, rect
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from refkit import shapely_reference_check
from shapely.geometry import box

from gcs_planner.errors import PlanningError
from gcs_planner.field.geojson import load_field, parse_field
from gcs_planner.field.grid import build_grid
from gcs_planner.field.scene import build_scene
from gcs_planner.plan.georoute import to_georoute
from gcs_planner.plan.planner import PlanOptions, euclidean, plan_route
from gcs_planner.plan.safety import check_route

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FAST = PlanOptions(time_limit_s=5.0)


def planned(fld, options: PlanOptions = FAST):
    scene = build_scene(fld)
    grid = build_grid(scene)
    plan = plan_route(scene, grid, options)
    return scene, plan, to_georoute(plan)


@pytest.mark.parametrize("name", ["fig5_nine", "scenario1"])
def test_bundled_fields_plan_safely(name: str) -> None:
    fld = load_field(MISSIONS / f"{name}.geojson")
    scene, plan, route = planned(fld)
    shapely_reference_check(fld, route)
    assert check_route(route, fld, fld.mission.safety_margin_m).violations == ()
    assert sorted(plan.order) == list(range(len(scene.points)))
    assert plan.straight_line_tour_m <= plan.length_m + 1e-6
    assert plan.length_m <= plan.paper_mode_length_m + 1e-6


def test_narrow_passage_is_used() -> None:
    """Fig. 4b: two obstacles with a 6 m gap; the leg goes straight through it."""
    obstacles = [rect(-10, 53, 10, 90), rect(-10, 10, 10, 47)]
    fld = make_field([(-40, 50), (40, 50)], obstacles, mission={"safety_margin_m": 1, "cell_m": 0.5})
    _scene, plan, route = planned(fld)
    shapely_reference_check(fld, route)
    i1, i2 = plan.visit_vertex
    leg = plan.path[min(i1, i2) : max(i1, i2) + 1]
    assert np.hypot(*np.diff(leg, axis=0).T).sum() == pytest.approx(80.0, abs=0.5)


def test_overlapping_obstacles_force_shorter_way_round() -> None:
    """Fig. 4c: overlapping crowns, no passage; the leg takes the shorter (southern) side."""
    obstacles = [circle(0, 60, 15), circle(0, 80, 15)]
    fld = make_field([(-40, 65), (40, 65)], obstacles, mission={"safety_margin_m": 2})
    _scene, plan, route = planned(fld)
    shapely_reference_check(fld, route)
    i1, i2 = plan.visit_vertex
    leg = plan.path[min(i1, i2) : max(i1, i2) + 1]
    assert leg[:, 1].min() < 45 - 1.5
    assert leg[:, 1].max() <= 65 + 1e-6


def test_detour_resequences_route() -> None:
    """Fig. 4d: a wall cuts the top edge of a square tour; its detour passes D, which moves there.

    Straight lines: start, D, P3, P2, P1 (428 m), D on the bottom edge. Around the wall the paper's
    sequence costs 465 m; visiting D on the detour (start, P3, P2, D, P1) costs 456 m.
    """
    pts = [(0, 100), (100, 100), (100, 0), (50, 40)]
    fld = make_field(pts, [rect(48, 55, 52, 150)], mission={"safety_margin_m": 2})
    scene, plan, route = planned(fld)
    shapely_reference_check(fld, route)
    names = [scene.names[i] for i in plan.straight_line_order]
    assert names in (["C4", "C3", "C2", "C1"], ["C1", "C2", "C3", "C4"])
    final = [scene.names[i] for i in plan.order]
    assert final in (["C3", "C2", "C4", "C1"], ["C1", "C4", "C2", "C3"])
    assert plan.paper_mode_length_m == pytest.approx(465.3, abs=2.0)
    assert plan.length_m == pytest.approx(456.2, abs=2.0)


def test_enclosed_checkpoint_is_a_clear_error() -> None:
    ring = box(20, 20, 80, 80).difference(box(30, 30, 70, 70))
    fld = make_field([(50, 50), (-30, 10)], [ring])
    scene = build_scene(fld)
    with pytest.raises(PlanningError, match="'C1'"):
        plan_route(scene, build_grid(scene), FAST)


free_fields = st.builds(
    lambda seed, n_obs, n_pts: (seed, n_obs, n_pts),
    st.integers(0, 10_000),
    st.integers(1, 6),
    st.integers(2, 8),
)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(free_fields)
def test_random_fields_never_hit_inflated_obstacles(params: tuple[int, int, int]) -> None:
    seed, n_obs, n_pts = params
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(n_obs):
        x, y, r = rng.uniform(20, 180), rng.uniform(20, 180), rng.uniform(4, 18)
        obstacles.append(circle(x, y, r) if rng.random() < 0.6 else rect(x - r, y - r / 2, x + r, y + r / 2))
    keep = shapely.union_all(obstacles).buffer(4)
    pts: list[tuple[float, float]] = []
    while len(pts) < n_pts:
        p = rng.uniform(-10, 200, 2)
        if (
            not keep.contains(shapely.Point(p))
            and all(np.hypot(*(p - q)) > 3 for q in pts)
            and np.hypot(*p) > 3
        ):
            pts.append((float(p[0]), float(p[1])))
    boundary = box(-30, -30, 230, 230)
    fld = parse_field(field_text(pts, obstacles, boundary, mission={"safety_margin_m": 2}))
    _scene, _plan, route = planned(fld, PlanOptions(time_limit_s=2.0, paper_mode=False))
    shapely_reference_check(fld, route)


def test_plan_cli_writes_outputs(tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = subprocess.run(
        [sys.executable, "-m", "gcs_planner", "plan", str(MISSIONS / "scenario1.geojson"), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "path_length_m",
        "paper_mode_length_m",
        "straight_line_tour_m",
        "coverage_loss_pct",
        "checkpoints",
        "relocated",
        "waypoints",
        "planning_time_s",
        "cell_m",
        "seed",
    ):
        assert key in summary
    assert summary["checkpoints"] == 50
    route = json.loads((out / "route.geojson").read_text())
    roles = [f["properties"]["role"] for f in route["features"]]
    assert roles[0] == "route" and roles.count("visit") == 50
    orders = [f["properties"]["order"] for f in route["features"][1:]]
    assert orders == list(range(50))
    assert (out / "route.png").stat().st_size > 1000
    assert json.loads((out / "mission.plan").read_text())["fileType"] == "Plan"


def test_the_straight_line_tour_searched_beside_the_legs_is_the_one_searched_alone() -> None:
    """plan_route searches the straight-line tour on a thread beside the legs and the obstacle-aware
    route (two GA runs at once, each with its own random stream): the figures are those of each
    search run alone, and a second plan is the same plan."""
    from dataclasses import replace as dc_replace

    from gcs_planner.field.nodes import node_points
    from gcs_planner.route import solve_route

    fld = load_field(MISSIONS / "scenario2.geojson")
    scene = build_scene(fld)
    options = PlanOptions(path_planner="visibility")
    plan = plan_route(scene, None, options)
    base, finish, _first = node_points(scene, scene.points)
    ropts = dc_replace(options.route, seed=options.seed, time_limit_s=options.time_limit_s)
    alone = solve_route(euclidean(base), 0, finish, ropts)
    assert plan.straight_line_tour_m == alone.length
    again = plan_route(scene, None, options)
    assert again.length_m == plan.length_m and list(again.order) == list(plan.order)
    assert again.straight_line_tour_m == plan.straight_line_tour_m
