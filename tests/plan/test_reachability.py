"""`validate`'s reachability check agrees with what `plan` can fly."""

from __future__ import annotations

import numpy as np
import pytest
from fieldkit import circle, make_field
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from gcs_planner.errors import GcsError
from gcs_planner.field.grid import build_grid
from gcs_planner.field.scene import build_scene
from gcs_planner.plan.pipeline import coverable_scene
from gcs_planner.plan.planner import PlanOptions, plan_route
from gcs_planner.plan.reachability import reachability_problems, uncoverable, uncoverable_line

FAST = PlanOptions(time_limit_s=2.0)


def test_walled_yard_and_deep_crown_are_named() -> None:
    yard = Point(60, 0).buffer(25, quad_segs=8).difference(Point(60, 0).buffer(15, quad_segs=8))
    fld = make_field(
        [(60, 0), (-40, 30), (0, 80)],
        [yard, circle(0, 80, 40)],
        mission={"coverage_radius_m": 10, "search_radius_m": 5},
    )
    scene = build_scene(fld)
    grid = build_grid(scene)
    problems = reachability_problems(scene, grid)
    assert len(problems) == 1
    assert "('C1'): checkpoint is enclosed" in problems[0]
    assert [scene.names[i] for i in uncoverable(scene, grid)] == ["C3"]
    assert "('C3'): checkpoint is under an obstacle with no reachable free point within 20 m" in (
        uncoverable_line(scene, uncoverable(scene, grid)[0])
    )


@st.composite
def rings_and_points(draw):
    """Ring obstacles (sometimes closed, sometimes with a gap) round or near checkpoints."""
    obstacles = []
    pts = []
    for _ in range(draw(st.integers(1, 3))):
        dist, bearing = draw(st.floats(50, 90)), draw(st.floats(0, 2 * np.pi))
        cx, cy = dist * np.cos(bearing), dist * np.sin(bearing)  # the start (0, 0) stays outside
        r = draw(st.floats(8, 18))
        ring = Point(cx, cy).buffer(r + 4, quad_segs=8).difference(Point(cx, cy).buffer(r, quad_segs=8))
        gap = draw(st.sampled_from([0.0, 0.0, 2.0, 4.0, 7.0, 12.0]))  # < ~2 m + margins: still closed
        if gap > 0.0:
            ang = draw(st.floats(0, 2 * np.pi))
            cut = Point(cx + (r + 2) * np.cos(ang), cy + (r + 2) * np.sin(ang)).buffer(gap / 2 + 2)
            ring = ring.difference(cut)
        obstacles.append(ring)
        pts.append((cx + draw(st.floats(-3, 3)), cy + draw(st.floats(-3, 3))))
    pts.append((draw(st.floats(-30, 30)), draw(st.floats(30, 40))))
    return pts, obstacles


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rings_and_points())
def test_validate_passes_exactly_when_plan_can_fly(case) -> None:
    pts, obstacles = case
    try:
        scene = build_scene(make_field(pts, obstacles, mission={"safety_margin_m": 1.0}))
    except GcsError:
        return  # a checkpoint landed outside the field's rules: not this test's business
    grid = build_grid(scene)
    problems = reachability_problems(scene, grid)
    dropped = uncoverable(scene, grid)
    event("cut off" if problems else ("uncoverable" if dropped else "reachable"))
    try:
        if len(dropped) == len(scene.points):
            raise GcsError("nothing coverable")
        coverable, _, _ = coverable_scene(scene, grid, strict=False)
        plan_route(coverable, grid, FAST)
    except GcsError as exc:
        assert problems or len(dropped) == len(scene.points), f"plan failed ({exc}) but validate passed"
        return
    assert not problems, f"validate reported {problems} but plan flew it"
    if dropped:  # each one really has no free point the planner could use within twice its radius
        with pytest.raises(GcsError):
            plan_route(scene, grid, FAST)
