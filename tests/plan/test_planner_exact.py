"""The visibility planner beyond the all-pairs size: the legs it flies are exact, the route as good."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from fieldkit import circle, make_field, rect
from refkit import shapely_reference_check

from gcs_planner.field.nodes import node_points
from gcs_planner.field.scene import build_scene
from gcs_planner.path import exact_legs
from gcs_planner.path.legs import compute_legs
from gcs_planner.plan.georoute import to_georoute
from gcs_planner.plan.planner import PlanOptions, plan_route


def scattered_field(seed: int):
    rng = np.random.default_rng(seed)
    obstacles = [circle(*rng.uniform(20, 280, 2), rng.uniform(4, 12)) for _ in range(8)]
    corners = rng.uniform(20, 250, (3, 2))
    obstacles += [rect(x, y, x + rng.uniform(5, 30), y + rng.uniform(5, 30)) for x, y in corners]
    keep = shapely.union_all(obstacles).buffer(4)
    pts: list[tuple[float, float]] = []
    while len(pts) < 40:
        p = rng.uniform(0, 300, 2)
        if not keep.contains(shapely.Point(p)) and np.hypot(*p) > 5:
            pts.append((float(p[0]), float(p[1])))
    return make_field(pts, obstacles, mission={"safety_margin_m": 2})


@pytest.mark.parametrize("seed", range(3))
def test_nearest_pairs_plan_flies_exact_legs(seed: int, monkeypatch) -> None:
    """With only each point's nearest pairs exact, every leg of the route is made exact before it is
    flown: the plan's length is the sum of the all-pairs matrix along its order, no worse than the
    all-pairs plan's by more than the GA's noise, and safe."""
    fld = scattered_field(seed)
    scene = build_scene(fld)
    opts = PlanOptions(time_limit_s=5.0, paper_mode=False)
    full = plan_route(scene, None, opts)
    monkeypatch.setattr(exact_legs, "DENSE_MAX_POINTS", 5)
    monkeypatch.setattr(exact_legs, "NEAR_PAIRS", 4)
    scene2 = build_scene(fld)  # a fresh scene: nothing cached from the all-pairs plan
    near = plan_route(scene2, None, opts)
    pts = node_points(scene2, scene2.points)[0]
    ref = compute_legs(scene2, None, pts, all_pairs=True).dist
    nodes = np.concatenate([[0], near.order + 1, [0]])
    assert near.length_m == pytest.approx(ref[nodes[:-1], nodes[1:]].sum(), rel=1e-9)
    assert near.length_m <= full.length_m * 1.01
    shapely_reference_check(fld, to_georoute(near))


def test_the_route_planner_never_believes_a_lower_bound(monkeypatch) -> None:
    """Two clusters either side of a long wall with a gap at one end: the edges that cross are not
    anyone's nearest, so they start as straight lines through the wall. The route the planner keeps
    is priced with exact legs only: its length is the all-pairs matrix along its order."""
    from gcs_planner.plan import planner

    rng = np.random.default_rng(3)
    left = rng.uniform([40, -80], [90, 80], (12, 2))
    right = rng.uniform([110, -80], [160, 80], (12, 2))
    pts = [tuple(map(float, p)) for p in np.vstack([left, right])]
    fld = make_field(pts, [rect(97, -90, 103, 150)], mission={"safety_margin_m": 2})
    scene = build_scene(fld)
    monkeypatch.setattr(exact_legs, "DENSE_MAX_POINTS", 5)
    monkeypatch.setattr(exact_legs, "NEAR_PAIRS", 3)
    nodes = node_points(scene, scene.points)[0]
    legs = compute_legs(scene, None, nodes)
    assert legs.known is not None and not legs.known.all()
    route = planner._route(legs, 0, PlanOptions().route, planner.PlanCache())
    ref = compute_legs(scene, None, nodes, all_pairs=True).dist
    order = np.asarray(route.order)
    assert route.length == pytest.approx(ref[order[:-1], order[1:]].sum(), rel=1e-9)
