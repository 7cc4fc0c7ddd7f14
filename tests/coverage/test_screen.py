"""`plan`'s screening of (R, w) on one visiting order, against the full sweep it stands in for."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from fieldkit import circle, crown_field, make_field

from gcs_planner.coverage.pareto import choose, default_radii
from gcs_planner.coverage.screen import screen
from gcs_planner.field.grid import build_grid
from gcs_planner.field.nodes import tour_nodes
from gcs_planner.field.scene import build_scene
from gcs_planner.path.legs import LegCache, compute_legs, pair_lengths
from gcs_planner.path.smoothing import polyline_length
from gcs_planner.plan import pipeline
from gcs_planner.plan.planner import PlanCache, PlanOptions, plan_route
from gcs_planner.plan.sweep import sweep

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
RULES = ["knee", "shortest", "min-loss", "weight=0.3"]


def test_pair_lengths_are_the_matrix_legs() -> None:
    """Same per-pair legs as compute_legs; never shorter than its (concatenation-closed) distance."""
    obstacles = [circle(40, 40, 10), circle(75, 30, 8), circle(30, 80, 12)]
    pts = [(40, 60), (40, 15), (90, 40), (10, 80), (55, 85), (75, 5)]
    scene = build_scene(make_field(pts, obstacles))
    grid = build_grid(scene)
    nodes = np.vstack([scene.start[None], scene.points])
    legs = compute_legs(scene, grid, nodes, planner="grid")
    iu, ju = np.triu_indices(len(nodes), 1)
    got = pair_lengths(scene, grid, nodes[iu], nodes[ju], LegCache(), planner="grid")
    assert np.all(got >= legs.dist[iu, ju] - 1e-9)
    straight = legs.straight[iu, ju]
    np.testing.assert_allclose(got[straight], np.hypot(*(nodes[iu] - nodes[ju]).T)[straight])
    # where the matrix leg is direct (not through another point) the two are the same polyline
    direct = np.array([len(legs.path(int(i), int(j))) >= 2 for i, j in zip(iu, ju, strict=True)])
    same = np.isclose(got, legs.dist[iu, ju])
    assert same[direct].mean() > 0.8
    for k in np.flatnonzero(same):
        assert polyline_length(legs.path(int(iu[k]), int(ju[k]))) == pytest.approx(got[k])
    # a shared cache gives the same answer, reversed pairs too
    cache = LegCache()
    compute_legs(scene, grid, nodes, cache=cache, planner="grid")
    np.testing.assert_array_equal(pair_lengths(scene, grid, nodes[ju], nodes[iu], cache, planner="grid"), got)


def test_exact_pair_lengths_are_the_matrix_legs() -> None:
    """Visibility planner: the screening's legs are the matrix's, either way round."""
    obstacles = [circle(40, 40, 10), circle(75, 30, 8), circle(30, 80, 12)]
    pts = [(40, 60), (40, 15), (90, 40), (10, 80), (55, 85), (75, 5)]
    scene = build_scene(make_field(pts, obstacles))
    nodes = np.vstack([scene.start[None], scene.points])
    cache = LegCache()
    legs = compute_legs(scene, None, nodes, cache=cache)
    iu, ju = np.triu_indices(len(nodes), 1)
    assert (~legs.straight[iu, ju]).sum() >= 4
    np.testing.assert_allclose(pair_lengths(scene, None, nodes[iu], nodes[ju], LegCache()), legs.dist[iu, ju])
    np.testing.assert_allclose(pair_lengths(scene, None, nodes[ju], nodes[iu], cache), legs.dist[iu, ju])


@pytest.mark.parametrize("planner", ["visibility", "grid"])
@pytest.mark.parametrize("which", ["crowns", "scenario2"])
def test_screen_tracks_the_full_sweep(which: str, planner: str) -> None:
    if which == "crowns":
        fld = crown_field()
    else:
        from gcs_planner.field.geojson import load_field

        fld = load_field(MISSIONS / "scenario2.geojson")
    scene = build_scene(fld)
    grid = pipeline.planner_grid(scene, planner)
    opts = PlanOptions(time_limit_s=3.0, path_planner=planner)  # type: ignore[arg-type]
    cache = PlanCache()
    base = plan_route(scene, grid, opts, cache)
    nodes = tour_nodes(scene, base.order)
    assert nodes[0] == 0 and len(nodes) == len(scene.points) + 2
    radii = default_radii(scene, scene.mission.search_radius_m, pipeline.PLAN_SWEEP_STEPS)
    screened = screen(
        scene,
        cache.metric(scene, grid, opts.path_planner),
        nodes,
        opts.cp_rounds,
        radii,
        pipeline.PLAN_WEIGHTS,
        lambda a, b: cache.leg_lengths(scene, grid, opts.path_planner, a, b),
    )
    full = sweep(scene, grid, opts, radii, pipeline.PLAN_WEIGHTS, workers=1)
    assert [(c.radius_m, c.d_weight) for c in screened] == [(c.radius_m, c.d_weight) for c in full]
    s = np.array([[c.path_length_m, c.coverage_loss_pct] for c in screened])
    f = np.array([[c.path_length_m, c.coverage_loss_pct] for c in full])
    # priced on one order, the screened length is close to the full plan's (which may re-sequence)
    np.testing.assert_allclose(s[:, 0], f[:, 0], rtol=0.03)
    np.testing.assert_allclose(s[:, 1], f[:, 1], atol=1.5)
    for rule in RULES:
        k = choose(screened, rule)
        j = choose(full, rule)
        # the screened pick is the full pick, or as good on the full front: length within 1 %, and
        # its coverage loss, planned in full, no worse than the full pick's by more than the
        # screening's own error on a loss (1.5 points, above)
        assert k == j or abs(f[k, 0] - f[j, 0]) <= 0.01 * f[j, 0], rule
        assert k == j or f[k, 1] <= f[j, 1] + 1.5, (rule, f[k, 1], f[j, 1])
        if rule == "min-loss":
            assert f[k, 1] <= f[:, 1].min() + 1.5


def test_plan_reports_screening_and_falls_back_on_the_loss_limit(monkeypatch) -> None:
    fld = crown_field()
    scene = build_scene(fld)
    grid = build_grid(scene)
    opts = PlanOptions(time_limit_s=3.0)
    plan, choice = pipeline._plan_with_pick(scene, grid, opts, PlanCache(), "knee", None, True)
    assert choice["front"] == "screened" and choice["candidates"] == 20
    assert (plan.search_radius_m, plan.d_weight) == (choice["search_radius_m"], choice["d_weight"])
    assert plan.paper_mode_length_m is not None

    # a screening that under-states every loss picks a candidate whose full plan breaks the limit:
    # the full sweep decides instead, and the plan flown keeps the limit
    real = pipeline.screen

    def optimistic(*args, **kw):
        return [replace(c, coverage_loss_pct=0.0) for c in real(*args, **kw)]

    monkeypatch.setattr(pipeline, "screen", optimistic)
    limit = 30.0
    plan, choice = pipeline._plan_with_pick(scene, grid, opts, PlanCache(), "shortest", limit, True)
    assert choice["front"] == "full"
    assert plan.mean_coverage_loss_pct <= limit
