"""The Coverage Planner on the exact metric: the pruned pick is the brute-force argmin, points are free."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from fieldkit import circle, crown_field, make_field, rect

from gcs_planner.coverage.metric import ExactMetric
from gcs_planner.field.scene import build_scene
from gcs_planner.path.exact_legs import ExactLegs
from gcs_planner.path.free_space import FreeSpace


def brute_pick(legs: ExactLegs, xy: np.ndarray, d: np.ndarray, prev: np.ndarray, nxt: np.ndarray, w: float):
    """Every candidate priced with its exact legs (no bound, no pruning); ties to the smaller offset."""
    n = len(xy)
    a = legs.pair_lengths(np.vstack([np.repeat(prev[None], n, 0), xy]), np.arange(n), n + np.arange(n))[0]
    b = legs.pair_lengths(np.vstack([xy, np.repeat(nxt[None], n, 0)]), np.arange(n), n + np.arange(n))[0]
    return int(np.lexsort((d, a + b + w * d))[0])


@pytest.mark.parametrize("weight", [0.0, 0.25, 1.0, 4.0, 16.0])
def test_pick_is_the_brute_force_argmin(weight: float) -> None:
    # a checkpoint under a crown between a wall and another crown: the legs to its neighbours bend
    obstacles = [circle(50, 50, 8), rect(20, 30, 24, 75), circle(78, 52, 6)]
    fld = make_field(
        [(50, 51), (5, 50), (95, 45), (50, 95)],
        obstacles,
        mission={"safety_margin_m": 2, "coverage_radius_m": 12, "search_radius_m": 14},
    )
    scene = build_scene(fld)
    legs = ExactLegs(scene)
    metric = ExactMetric(scene, legs)
    cands = metric.candidates(0, 14.0, 24.0)
    assert len(cands.xy) > 100
    rng = np.random.default_rng(int(weight * 10))
    ends = [scene.points[1], scene.points[2], scene.points[3], np.array([50.0, 20.0]), np.array([0.0, 0.0])]
    for _ in range(6):
        prev, nxt = (ends[k] for k in rng.choice(len(ends), 2, replace=False))
        got = metric.pick(0, cands, prev, nxt, weight)
        want = brute_pick(legs, cands.xy, cands.d, prev, nxt, weight)
        assert got == want


def test_free_points_are_free_reachable_and_within_radius() -> None:
    fld = crown_field()
    scene = build_scene(fld)
    free = FreeSpace.from_scene(scene)
    metric = ExactMetric(scene, ExactLegs(scene))
    for i in np.flatnonzero(scene.unreachable):
        c = metric.candidates(int(i), 10.0, 24.0)
        assert c.radius_m == 10.0 or c.widened
        np.testing.assert_allclose(c.d, np.hypot(*(c.xy - scene.points[i]).T))
        assert np.all(c.d <= c.radius_m + 1e-9)
        assert not shapely.contains_xy(scene.inflated, c.xy[:, 0], c.xy[:, 1]).any()
        assert free.reachable(c.xy).all()


def test_a_courtyard_is_not_a_free_point() -> None:
    """A checkpoint on a wall round a closed yard: the free points inside the yard are not offered."""
    ring = shapely.Point(50, 50).buffer(20, quad_segs=16).difference(shapely.Point(50, 50).buffer(14))
    fld = make_field(
        [(50, 33), (0, 0)],
        [ring],
        mission={"safety_margin_m": 1, "coverage_radius_m": 15, "search_radius_m": 10},
    )
    scene = build_scene(fld)
    assert scene.unreachable[0]
    c = ExactMetric(scene, ExactLegs(scene)).candidates(0, 10.0, 30.0)
    inside = np.hypot(*(c.xy - [50.0, 50.0]).T) < 14
    assert len(c.xy) and not inside.any()
