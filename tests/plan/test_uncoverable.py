"""Uncoverable checkpoints: left out of the plan, and the safety check holds the planner to it."""

from __future__ import annotations

import dataclasses

import pytest
from fieldkit import circle, make_field

from gcs_planner.errors import FieldError, SafetyError
from gcs_planner.field.grid import build_grid
from gcs_planner.field.scene import build_scene
from gcs_planner.plan.georoute import to_georoute
from gcs_planner.plan.pipeline import coverable_scene
from gcs_planner.plan.planner import PlanOptions, plan_route
from gcs_planner.plan.safety import ensure_safe

FAST = PlanOptions(time_limit_s=1.0)


@pytest.fixture(scope="module")
def field():
    """C2 deep under a 60 m crown (coverage radius 10 m: nothing free within 20 m); C4 under a
    small crown, relocatable."""
    return make_field(
        [(40, 0), (0, 120), (-40, 0), (60, 60)],
        [circle(0, 120, 30), circle(60, 60, 3)],
        mission={"coverage_radius_m": 10, "search_radius_m": 5},
    )


def test_the_scene_loses_exactly_the_uncoverable_checkpoint(field) -> None:
    scene = build_scene(field)
    grid = build_grid(scene)
    reduced, dropped, lines = coverable_scene(scene, grid, strict=False)
    assert [c.name for c in dropped] == ["C2"] and reduced.names == ("C1", "C3", "C4")
    assert len(reduced.points) == len(reduced.radii) == len(reduced.field.checkpoints) == 3
    assert len(lines) == 1 and "('C2')" in lines[0]
    with pytest.raises(FieldError, match=r"\('C2'\).*\(--strict\)"):
        coverable_scene(scene, grid, strict=True)
    plan = plan_route(reduced, grid, FAST)
    route = to_georoute(plan, uncoverable=dropped)
    ensure_safe(route, field, field.mission.safety_margin_m)  # passes: C2 is under the crown
    assert [u.name for u in route.uncoverable] == ["C2"]
    assert {v.name for v in route.visits} == {"C1", "C3", "C4"}


def test_the_safety_check_refuses_a_checkpoint_dropped_in_the_open(field) -> None:
    scene = build_scene(field)
    grid = build_grid(scene)
    reduced, dropped, _ = coverable_scene(scene, grid, strict=False)
    # a planner that also dropped C1, which lies in the open, and called it uncoverable
    keep = [1, 2]  # C3, C4 of the reduced scene
    liar = dataclasses.replace(
        reduced,
        points=reduced.points[keep],
        names=tuple(reduced.names[i] for i in keep),
        radii=reduced.radii[keep],
        field=dataclasses.replace(
            reduced.field, checkpoints=tuple(reduced.field.checkpoints[i] for i in keep)
        ),
    )
    lying = to_georoute(plan_route(liar, grid, FAST), uncoverable=(*dropped, field.checkpoints[0]))
    with pytest.raises(SafetyError, match="'C1' is reported uncoverable but lies in the open"):
        ensure_safe(lying, field, field.mission.safety_margin_m)
    route = to_georoute(plan_route(reduced, grid, FAST), uncoverable=dropped)
    missing = dataclasses.replace(route, uncoverable=())
    with pytest.raises(SafetyError, match=r"missing: C2"):
        ensure_safe(missing, field, field.mission.safety_margin_m)
