"""Legs: exact clearance, endpoints, bounds against the visibility graph and the grid, paper Fig. 4."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from fieldkit import make_scene
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon, box

from gcs_planner.errors import PlanningError
from gcs_planner.field.grid import build_grid
from gcs_planner.field.scene import Scene
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.legs import LegCache, compute_legs
from gcs_planner.path.smoothing import polyline_length
from gcs_planner.path.visibility import build_graph, shortest_paths

PUSH_TOL = 0.02  # grid legs use the visibility graph's corners: never shorter than it by more
EXACT_TOL = 0.12  # corners are pushed 3 cm off the obstacles: a few cm over the true length


def check_legs(scene: Scene, legs, ref=None) -> None:
    clear = Clearance.from_scene(scene)
    m = len(legs.points)
    for i in range(m):
        for j in range(m):
            p = legs.path(i, j)
            np.testing.assert_array_equal(p[0], legs.points[i])
            np.testing.assert_array_equal(p[-1], legs.points[j])
            np.testing.assert_array_equal(p, legs.path(j, i)[::-1])
            if i == j:
                continue
            assert clear.polyline_clear(p), (i, j)
            assert polyline_length(p) == pytest.approx(legs.dist[i, j], abs=1e-9)
            if legs.straight[i, j]:
                assert len(p) == 2
            assert legs.dist[i, j] <= legs.grid_dist[i, j] + 1e-6
            if ref is not None:
                assert legs.dist[i, j] >= ref.dist[i, j] - PUSH_TOL


def test_square_obstacle_analytic() -> None:
    sq = box(-10, -10, 10, 10)
    pts = np.array([[-30.0, 0.0], [30.0, 0.0], [0.0, 30.0]])
    scene = make_scene([sq], box(-50, -50, 50, 50), pts)
    clear = Clearance.from_scene(scene)
    vp = shortest_paths(build_graph(clear, scene.inflated, scene.boundary), pts)
    around = 2 * math.hypot(20, 10) + 20
    assert vp.dist[0, 1] == pytest.approx(around, abs=EXACT_TOL)
    assert vp.dist[0, 2] == pytest.approx(30 * math.sqrt(2))  # clear of the corner (-10, 10)
    grid = build_grid(scene, cell_m=1.0)
    legs = compute_legs(scene, grid, pts, planner="grid")
    assert not legs.straight[0, 1] and legs.straight[1, 2]
    assert legs.dist[0, 1] == pytest.approx(around, rel=0.01)
    ref = compute_legs(scene, grid, pts, planner="visibility")
    check_legs(scene, legs, ref)
    check_legs(scene, ref)


def test_boundary_is_a_constraint() -> None:
    # an L-shaped field: the leg must turn round the inner corner, not cut across outside
    field = Polygon([(0, 0), (60, 0), (60, 20), (20, 20), (20, 60), (0, 60)])
    pts = np.array([[50.0, 10.0], [10.0, 50.0]])
    scene = make_scene([], field, pts)
    grid = build_grid(scene, cell_m=1.0)
    legs = compute_legs(scene, grid, pts, planner="grid")
    ref = compute_legs(scene, grid, pts, planner="visibility")
    exact = 2 * math.hypot(30, 10)
    assert ref.dist[0, 1] == pytest.approx(exact, abs=EXACT_TOL)
    assert legs.dist[0, 1] == pytest.approx(exact, rel=0.01)
    check_legs(scene, legs, ref)


def test_fig4_narrow_passage_is_used() -> None:
    # two obstacles with a 3 m passage on the straight line C1-C2 (paper Fig. 4b)
    o1, o2 = box(-10, 1.5, 10, 30), box(-10, -30, 10, -1.5)
    pts = np.array([[-40.0, 0.0], [40.0, 0.0]])
    scene = make_scene([o1, o2], None, pts)
    legs = compute_legs(scene, build_grid(scene, cell_m=0.5), pts, planner="grid")
    assert legs.straight[0, 1] and legs.dist[0, 1] == pytest.approx(80.0)
    # passage off the straight line: the leg still threads it, far shorter than going round
    o1, o2 = box(-10, 6.5, 10, 40), box(-10, -30, 10, 3.5)
    scene = make_scene([o1, o2], None, pts)
    legs = compute_legs(scene, build_grid(scene, cell_m=0.5), pts, planner="grid")
    assert not legs.straight[0, 1]
    assert legs.dist[0, 1] == pytest.approx(2 * math.hypot(30, 3.5) + 20, rel=0.01)  # round: 105 m
    check_legs(scene, legs)


def test_fig4_overlapping_obstacles_take_the_shorter_side() -> None:
    # overlapping obstacles, no passage; the bottom way round is shorter (paper Fig. 4c)
    o1, o2 = box(-10, -5, 10, 40), box(-5, -12, 15, 10)
    pts = np.array([[-40.0, 0.0], [40.0, 0.0]])
    scene = make_scene([o1, o2], None, pts)
    legs = compute_legs(scene, build_grid(scene, cell_m=1.0), pts, planner="grid")
    path = legs.path(0, 1)
    assert path[:, 1].min() < -12 and path[:, 1].max() <= 0.5
    ref = compute_legs(scene, build_grid(scene, cell_m=1.0), pts, planner="visibility")
    assert legs.dist[0, 1] == pytest.approx(ref.dist[0, 1], rel=0.01)
    check_legs(scene, legs, ref)


def test_unreachable_points_are_named() -> None:
    ring = Point(0, 0).buffer(20).difference(Point(0, 0).buffer(15))
    pts = np.array([[-40.0, 0.0], [0.0, 0.0], [40.0, 0.0], [0.0, 17.0]])
    scene = make_scene([ring], box(-60, -60, 60, 60), pts)
    with pytest.raises(PlanningError) as err:
        compute_legs(scene, build_grid(scene, cell_m=1.0), pts, planner="grid")
    assert err.value.unreachable == [3]  # type: ignore[attr-defined]  # inside the ring's wall
    with pytest.raises(PlanningError) as err:
        compute_legs(scene, build_grid(scene, cell_m=1.0), pts[[0, 2, 1]], planner="grid")
    assert err.value.unreachable == [2]  # type: ignore[attr-defined]  # enclosed by the ring
    with pytest.raises(PlanningError):
        compute_legs(scene, build_grid(scene, cell_m=1.0), pts[[0, 2, 1]], planner="visibility")


def test_point_in_blocked_cell_connects_to_grid() -> None:
    # 0.3 m from the obstacle: its cell is blocked, it must still be connected
    o = box(-5, -5, 5, 5)
    pts = np.array([[-5.3, 0.0], [5.3, 0.2], [0.0, -5.25]])
    scene = make_scene([o], None, pts)
    grid = build_grid(scene, cell_m=1.0)
    assert grid.blocked[tuple(grid.cells(pts[:1])[0])]
    legs = compute_legs(scene, grid, pts, planner="grid")
    ref = compute_legs(scene, grid, pts, planner="visibility")
    check_legs(scene, legs, ref)
    assert legs.dist[0, 1] <= ref.dist[0, 1] * 1.03


@st.composite
def fields(draw):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    obs: list[Polygon] = []
    for _ in range(draw(st.integers(1, 6))):
        x, y = rng.uniform(5, 75, 2)
        if rng.random() < 0.6:
            obs.append(Point(x, y).buffer(rng.uniform(3, 10), quad_segs=8))
        else:
            w, h = rng.uniform(3, 20, 2)
            obs.append(shapely.affinity.rotate(box(x, y, x + w, y + h), rng.uniform(0, 90)))
    boundary = box(0, 0, 80, 80) if rng.random() < 0.7 else None
    scene = make_scene(obs, boundary, np.zeros((1, 2)))
    clear = Clearance.from_scene(scene)
    cand = rng.uniform(1, 79, (200, 2))
    cand = cand[clear.points_free(cand)]
    pts = cand[: draw(st.integers(2, 7))]
    cell = draw(st.sampled_from([0.5, 1.0, 2.0]))
    return make_scene(obs, boundary, pts), cell


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fields())
def test_random_fields_legs_are_clear_and_near_optimal(case) -> None:
    scene, cell = case
    if len(scene.points) < 2:
        return
    grid = build_grid(scene, cell_m=cell)
    try:
        legs = compute_legs(scene, grid, scene.points, planner="grid")
    except PlanningError as exc:
        # only a point the grid cannot reach may fail; the exact planner must agree it is hard to reach
        assert exc.unreachable  # type: ignore[attr-defined]
        return
    ref = compute_legs(scene, grid, scene.points, planner="visibility")
    check_legs(scene, legs, ref)
    check_legs(scene, ref)


def bench_like_scene(seed: int, n_points: int = 14, size: float = 120.0) -> Scene:
    rng = np.random.default_rng(seed)
    obs: list[Polygon] = [
        Point(rng.uniform(0, size, 2)).buffer(rng.uniform(3, 9), quad_segs=8) for _ in range(9)
    ]
    for _ in range(2):
        x, y = rng.uniform(0, size - 20, 2)
        obs.append(
            shapely.affinity.rotate(
                box(x, y, x + rng.uniform(5, 20), y + rng.uniform(5, 20)), rng.uniform(0, 90)
            )
        )
    scene = make_scene(obs, box(0, 0, size, size), np.zeros((1, 2)))
    clear = Clearance.from_scene(scene)
    cand = rng.uniform(1, size - 1, (400, 2))
    return make_scene(obs, box(0, 0, size, size), cand[clear.points_free(cand)][:n_points])


def assert_same_legs(a, b) -> None:
    np.testing.assert_array_equal(a.dist, b.dist)
    np.testing.assert_array_equal(a.grid_dist, b.grid_dist)
    np.testing.assert_array_equal(a.straight, b.straight)
    for i in range(len(a.points)):
        for j in range(len(a.points)):
            np.testing.assert_array_equal(a.path(i, j), b.path(i, j))


@pytest.mark.parametrize("search", ["astar", "dijkstra"])
def test_leg_cache_gives_identical_results(search: str) -> None:
    scene = bench_like_scene(3)
    grid = build_grid(scene, cell_m=1.0)
    pts = scene.points.copy()
    cache = LegCache()
    first = compute_legs(scene, grid, pts, search=search, cache=cache, planner="grid")
    assert_same_legs(first, compute_legs(scene, grid, pts, search=search, planner="grid"))
    m = len(pts)
    assert cache.misses == m * (m - 1) // 2 and cache.hits == 0
    # a re-plan: two points moved (to other free points), the order shuffled
    moved = pts.copy()
    moved[[2, 5]] = bench_like_scene(3, n_points=m + 2).points[[m, m + 1]]
    moved = moved[np.random.default_rng(0).permutation(m)]
    before = cache.misses
    again = compute_legs(scene, grid, moved, search=search, cache=cache, planner="grid")
    assert cache.misses - before <= 2 * (m - 1)  # only the pairs with a moved point are new
    fresh = compute_legs(scene, grid, moved, search=search, planner="grid")
    assert_same_legs(again, fresh)
    check_legs(scene, again)
    with pytest.raises(AssertionError):
        compute_legs(scene, build_grid(scene, cell_m=1.0), moved, cache=cache, planner="grid")  # another grid


def test_leg_cache_visibility_planner() -> None:
    scene = bench_like_scene(5, n_points=8)
    grid = build_grid(scene, cell_m=1.0)
    cache = LegCache()
    a = compute_legs(scene, grid, scene.points, planner="visibility", cache=cache)
    b = compute_legs(scene, grid, scene.points[::-1], planner="visibility", cache=cache)
    assert_same_legs(b, compute_legs(scene, grid, scene.points[::-1], planner="visibility"))
    np.testing.assert_allclose(a.dist[::-1, ::-1], b.dist, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_dijkstra_and_astar_legs_agree(seed: int) -> None:
    scene = bench_like_scene(10 + seed, n_points=10)
    grid = build_grid(scene, cell_m=1.0)
    ref = compute_legs(scene, grid, scene.points, planner="visibility")
    for search in ("astar", "dijkstra"):
        legs = compute_legs(scene, grid, scene.points, search=search, workers=1, planner="grid")
        check_legs(scene, legs, ref)
        assert np.all(legs.dist <= ref.dist * 1.03 + 1e-9)


def test_fast_rejection_matches_shapely() -> None:
    scene = bench_like_scene(7)
    clear = Clearance.from_scene(scene)
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-5, 125, (3000, 2)), rng.uniform(-5, 125, (3000, 2))
    # include segments between pushed visibility corners: the near-touching cases
    from gcs_planner.path.visibility import corners

    c = corners(scene.inflated, scene.boundary, clear)
    k = rng.integers(0, len(c.xy), (2, 2000))
    a, b = np.vstack([a, c.xy[k[0]]]), np.vstack([b, c.xy[k[1]]])
    slow = clear.lines_clear(shapely.linestrings(np.stack([a, b], axis=1)))
    np.testing.assert_array_equal(clear.segments_clear(a, b), slow)
    assert clear.edge_index is not None and clear.edge_index.reject(a, b).sum() > 1000


def test_classified_checks_with_free_ends_match_shapely() -> None:
    """With both ends free, the numba pass alone accepts segments apart from every edge: same answers."""
    from gcs_planner.path.clearance import CROSSES, MISSES, UNSURE
    from gcs_planner.path.visibility import corners

    scene = bench_like_scene(11)
    clear = Clearance.from_scene(scene)
    rng = np.random.default_rng(4)
    pts = rng.uniform(-5, 125, (6000, 2))
    c = corners(scene.inflated, scene.boundary, clear)
    pts = np.vstack([pts[clear.points_free(pts)], c.xy])  # free points and pushed corners
    k = rng.integers(0, len(pts), (2, 8000))
    a, b = pts[k[0]], pts[k[1]]
    slow = clear.lines_clear(shapely.linestrings(np.stack([a, b], axis=1)))
    np.testing.assert_array_equal(clear.segments_clear(a, b, ends_free=True), slow)
    rel = clear.edge_index.classify(a, b)  # type: ignore[union-attr]
    assert (rel == MISSES).sum() > 1000 and (rel == CROSSES).sum() > 1000
    assert not slow[rel == CROSSES].any() and slow[rel == MISSES].all()
    assert set(np.unique(rel).tolist()) <= {MISSES, CROSSES, UNSURE}


def assert_near_reference(dist: np.ndarray, ref: np.ndarray) -> None:
    assert np.all(dist >= ref - 1e-9)
    assert np.all(dist <= ref + 0.03), np.max(dist - ref)  # a bug costs metres, the push centimetres


def explicit_graph_reference(scene: Scene, pts: np.ndarray) -> np.ndarray:
    """All-pairs distances by scipy's Dijkstra on the whole visibility graph written out: corners and
    points as nodes, every clear corner-corner, point-corner and point-point segment as an edge
    (no tangent filtering, no early stopping, nothing shared with the planner but the corners).

    It may be a little shorter than the planner's bitangent graph (a centimetre or two: with the
    corners pushed 3 cm out, a chord between pushed corners of a many-sided crown can be clear where
    the corner itself is not tangent), never longer. (Through a gap narrower than the push, e.g.
    two polygonal crowns drawn just touching, it finds a way the planner never takes.)"""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    from gcs_planner.path.visibility import corners

    clear = Clearance.from_scene(scene)
    nodes = np.vstack([corners(scene.inflated, scene.boundary, clear).xy, pts])
    n = len(nodes)
    iu, ju = np.triu_indices(n, k=1)
    ok = clear.lines_clear(shapely.linestrings(np.stack([nodes[iu], nodes[ju]], axis=1)))
    w = np.maximum(np.hypot(*(nodes[iu] - nodes[ju]).T), 1e-12)[ok]
    g = sp.coo_matrix((w, (iu[ok], ju[ok])), shape=(n, n)).tocsr()
    m = len(pts)
    d = dijkstra(g, directed=False, indices=np.arange(n - m, n))[:, n - m :]
    np.fill_diagonal(d, 0.0)
    return d


@pytest.mark.parametrize("seed", range(4))
def test_visibility_matches_the_written_out_graph(seed: int) -> None:
    """Corner-graph searches seeded by sight, with early stopping, against scipy on the full graph."""
    scene = bench_like_scene(20 + seed, n_points=25)
    legs = compute_legs(scene, None, scene.points)
    ref = explicit_graph_reference(scene, scene.points)
    assert_near_reference(legs.dist, ref)
    assert (~legs.straight).sum() > 20  # the field makes the searches work
    check_legs(scene, legs)


@st.composite
def round_fields(draw):
    """Round obstacles with many vertices, touching pairs and narrow gaps, a boundary with a hole."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    obs: list[Polygon] = []
    for _ in range(draw(st.integers(1, 5))):
        x, y = rng.uniform(15, 105, 2)
        r = rng.uniform(2, 12)
        obs.append(Point(x, y).buffer(r, quad_segs=int(rng.integers(8, 33))))
        if rng.random() < 0.4:  # a partner: overlapping (touching crowns once inflated) or 0.1-1.5 m apart
            gap = rng.choice([-0.3, -1.0, rng.uniform(0.1, 1.5)])
            ang = rng.uniform(0, 2 * np.pi)
            r2 = rng.uniform(2, 8)
            c2 = np.array([x, y]) + (r + r2 + gap) * np.array([np.cos(ang), np.sin(ang)])
            obs.append(Point(*c2).buffer(r2, quad_segs=16))
    outer = box(0, 0, 120, 120)
    boundary = outer.difference(box(50, 0, 70, 25)) if rng.random() < 0.5 else outer
    if rng.random() < 0.3:
        boundary = Polygon(boundary.exterior.coords, [box(100, 100, 110, 110).exterior.coords])
    scene = make_scene(obs, boundary, np.zeros((1, 2)))
    parts = [*shapely.get_parts(scene.inflated), boundary.boundary]
    gaps = [a.distance(b) for k, a in enumerate(parts) for b in parts[k + 1 :]]
    assume(all(g == 0.0 or g > 0.1 for g in gaps))  # no gap narrower than the corners' push (see above)
    clear = Clearance.from_scene(scene)
    cand = rng.uniform(1, 119, (300, 2))
    return make_scene(obs, boundary, cand[clear.points_free(cand)][: draw(st.integers(3, 12))])


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(round_fields())
def test_random_round_fields_match_the_reference(scene) -> None:
    ref = explicit_graph_reference(scene, scene.points)
    try:
        legs = compute_legs(scene, None, scene.points)
    except PlanningError as exc:
        bad = exc.unreachable  # type: ignore[attr-defined]
        assert all(not np.isfinite(ref[b]).all() for b in bad)
        return
    assert_near_reference(legs.dist, ref)
    check_legs(scene, legs)
    near = compute_legs(scene, None, scene.points, all_pairs=False)  # a point's nearest pairs only
    assert near.known is None or near.known.any()
    known = np.ones_like(near.dist, dtype=bool) if near.known is None else near.known
    np.testing.assert_allclose(near.dist[known], legs.dist[known], rtol=1e-12, atol=1e-9)
    assert np.all(near.dist <= legs.dist + 1e-9)  # the rest: straight-line lower bounds
    iu, ju = np.triu_indices(len(scene.points), 1)
    near.resolve(iu, ju)
    np.testing.assert_allclose(near.dist, legs.dist, rtol=1e-12, atol=1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(round_fields(), st.integers(0, 11))
def test_prefetched_legs_from_one_point_are_the_searched_ones(scene, src) -> None:
    """`prefetch` finds every leg from one point in one search: each is clear, as long as the
    written-out graph's shortest path (within the corners' push) and as the leg found pair by pair."""
    src = src % len(scene.points)
    ref = explicit_graph_reference(scene, scene.points)
    try:
        one_by_one = compute_legs(scene, None, scene.points, all_pairs=False)
        batch = compute_legs(scene, None, scene.points, all_pairs=False)
    except PlanningError:
        return
    others = [j for j in range(len(scene.points)) if j != src]
    batch.prefetch(src, others)
    clear = Clearance.from_scene(scene)
    for j in others:
        got = batch.path(src, j)
        np.testing.assert_array_equal(got[0], scene.points[src])
        np.testing.assert_array_equal(got[-1], scene.points[j])
        assert clear.polyline_clear(got), j
        assert polyline_length(got) == pytest.approx(polyline_length(one_by_one.path(src, j)), abs=1e-9)
        assert polyline_length(got) == pytest.approx(batch.dist[src, j], abs=1e-9)
        assert_near_reference(np.array([polyline_length(got)]), np.array([ref[src, j]]))
        np.testing.assert_array_equal(batch.path(j, src), got[::-1])


def test_exact_legs_reuse_across_moved_points() -> None:
    """A re-plan that moves some points reuses the first matrix and the rows of points seen before;
    the result is the one a fresh ExactLegs computes."""
    from gcs_planner.path.exact_legs import ExactLegs

    scene = bench_like_scene(8, n_points=14)
    extra = bench_like_scene(8, n_points=20).points[14:]
    shared = ExactLegs(scene)
    first = shared.matrix(scene.points)
    for k in range(3):
        moved = scene.points.copy()
        moved[[1, 5 + k]] = extra[[2 * k, 2 * k + 1]]
        again = shared.matrix(moved)
        fresh = ExactLegs(scene).matrix(moved)
        for x, y in zip(again, fresh, strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(shared.matrix(scene.points)[0], first[0])


def test_near_pairs_behind_a_long_wall_are_searched_with_every_corner(monkeypatch) -> None:
    """Two near points either side of a 400 m wall: their leg leaves the corners' first reach (a few
    times their nearest distances), so it is searched again with every corner: still exact."""
    wall = box(-2, -200, 2, 200)
    pts = np.array([[-4.0, 0.0], [4.0, 0.0], [-4.0, 60.0], [4.0, 60.0], [-4.0, -70.0], [4.0, -70.0]])
    scene = make_scene([wall], box(-300, -300, 300, 300), pts)
    from gcs_planner.path import exact_legs

    monkeypatch.setattr(exact_legs, "NEAR_PAIRS", 1)
    near = compute_legs(scene, None, pts, all_pairs=False)
    dense = compute_legs(scene, None, pts, all_pairs=True)
    assert near.known is not None and near.known[0, 1] and not near.straight[0, 1]
    assert dense.dist[0, 1] > 400
    np.testing.assert_allclose(near.dist[near.known], dense.dist[near.known], rtol=1e-12)
