"""The geofence at the edges of the stores and in crowded fields, against the field with shapely.

The store sizes and ArduCopter's byte formula are written out here from the measurements on the
real stacks (module docstring of `mission.fence`): PX4 64 items; ArduCopter 70 items and
4 + sum(2 + 8 n) over polygons + 13 per circle + 1 <= 560 bytes. Each scenario is made so that
the store binds: the number of zones the fence keeps is then known without the fence code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box

from gcs_planner.field.frame import Frame
from gcs_planner.mission.fence import FenceTooLarge, fit_fence
from gcs_planner.mission.items import FenceCircle, FencePolygon

HOME = (2.8167, 101.5012)
FRAME = Frame(*HOME)
CLEARANCE_M = 1.0  # a zone keeps this far from the path, or half the obstacle's own distance


def ll(xy) -> tuple[tuple[float, float], ...]:
    return tuple((float(a), float(b)) for a, b in FRAME.latlon(np.asarray(xy, dtype=float)))


def enu(ring) -> np.ndarray:
    arr = np.asarray(ring, dtype=float)
    return FRAME.xy(arr[:, 0], arr[:, 1])


def ring_of(poly: Polygon) -> tuple[tuple[float, float], ...]:
    return ll(np.asarray(poly.exterior.coords)[:-1])


def ngon(n: int, r: float, cx: float = 0.0, cy: float = 0.0) -> np.ndarray:
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(ang), cy + r * np.sin(ang)])


def store_bytes(zones) -> int:
    polys = [z for z in zones if isinstance(z, FencePolygon)]
    return 4 + sum(2 + 8 * len(z.vertices) for z in polys) + 13 * (len(zones) - len(polys)) + 1


def store_items(zones) -> int:
    return sum(len(z.vertices) if isinstance(z, FencePolygon) else 1 for z in zones)


def store_ok(zones, dialect: str) -> bool:
    if dialect == "px4":
        return store_items(zones) <= 64
    return store_items(zones) <= 70 and store_bytes(zones) <= 560


def circle_xy(zone: FenceCircle) -> tuple[float, float]:
    c = FRAME.xy(np.array([zone.lat]), np.array([zone.lon]))[0]
    return float(c[0]), float(c[1])


def holds(zone, obstacle: Polygon) -> bool:
    if isinstance(zone, FenceCircle):
        c = circle_xy(zone)
        far = max(math.dist(c, p) for p in obstacle.exterior.coords)
        return far <= zone.radius_m + 0.02
    return Polygon(enu(zone.vertices)).buffer(0.02).contains(obstacle)


def gap(zone, line: LineString) -> float:
    if isinstance(zone, FenceCircle):
        return line.distance(Point(circle_xy(zone))) - zone.radius_m
    return line.distance(Polygon(enu(zone.vertices)))


def check(plan, obstacles: list[Polygon], names: list[str], line: LineString, dialect: str) -> list:
    """Every rule of the fence; returns the exclusion zones."""
    assert store_ok(plan.zones, dialect)
    exclusion = [z for z in plan.zones if not z.inclusion]
    for name, obstacle in zip(names, obstacles, strict=True):
        held = [z for z in exclusion if holds(z, obstacle)]
        assert bool(held) != (name in plan.omitted), name
    for z in exclusion:
        members = [o for o in obstacles if holds(z, o)]
        assert members, "a zone that holds no obstacle"
        need = min(CLEARANCE_M, 0.5 * min(o.distance(line) for o in members))
        assert gap(z, line) >= need - 1e-6
    if plan.omitted:
        clear = {n: o.distance(line) for n, o in zip(names, obstacles, strict=True)}
        kept = [n for n in names if n not in plan.omitted]
        assert max(clear[n] for n in kept) <= min(clear[n] for n in plan.omitted) + 1e-6
    return exclusion


@pytest.mark.parametrize(
    ("dialect", "largest", "refusal"),
    [
        ("px4", 64, "needs 65 fence items (527 bytes); px4 stores 64"),
        ("ardupilot", 69, "needs 70 fence items (567 bytes); ardupilot stores 70 and 560 bytes"),
    ],
)
def test_the_boundary_alone_fills_the_store_to_the_last_item(dialect, largest, refusal) -> None:
    """ArduCopter: 70 items are allowed, but a 70-gon is 4 + 2 + 560 + 1 = 567 bytes."""
    path = ll(np.array([[-10.0, 0.0], [10.0, 0.0]]))
    boundary = ll(ngon(largest, 400.0))
    plan = fit_fence(boundary, [], [], path, HOME, dialect)
    assert plan.zones == (FencePolygon(True, boundary),) and plan.omitted == ()
    with pytest.raises(FenceTooLarge) as err:
        fit_fence(ll(ngon(largest + 1, 400.0)), [], [], path, HOME, dialect)
    assert refusal in str(err.value)


def crowns(n: int) -> tuple[list[Polygon], list[str], np.ndarray]:
    """`n` crowns in a row, a path weaving between every two (no zone can hold two), the middle
    ones farther from the path: every crown is a circle of one item, and what is left out is known."""
    obstacles = [Point(40.0 * i, 0).buffer(3, quad_segs=8) for i in range(n)]
    ys = [(-15.0, 15.0) if i % 2 else (15.0, -15.0) for i in range(-1, n)]
    path_xy = np.array([[40.0 * i + 20.0, y] for i, pair in zip(range(-1, n), ys, strict=True) for y in pair])
    path_xy[np.abs(path_xy[:, 0] - 200) < 150, 1] *= 2
    return obstacles, [f"crown {i}" for i in range(n)], path_xy


@pytest.mark.parametrize(
    ("dialect", "kept"),
    [
        ("px4", 64 - 4),  # 64 items, the boundary's 4 among them
        ("ardupilot", (560 - 4 - (2 + 8 * 4) - 1) // 13),  # bytes bind: 40 circles of 13 bytes
    ],
)
def test_a_full_store_keeps_as_many_zones_as_fit_beside_the_boundary(dialect, kept) -> None:
    obstacles, names, path_xy = crowns(80)
    boundary = ll(np.array([[-100, -100], [3300, -100], [3300, 100], [-100, 100]]))
    line = LineString(path_xy)
    plan = fit_fence(boundary, [ring_of(o) for o in obstacles], names, ll(path_xy), HOME, dialect)
    assert plan.zones[0] == FencePolygon(True, boundary)
    exclusion = check(plan, obstacles, names, line, dialect)
    assert all(isinstance(z, FenceCircle) for z in exclusion)
    assert len(exclusion) == kept and len(plan.omitted) == 80 - kept


def test_without_a_boundary_arducopter_keeps_42_circles() -> None:
    """4 + 13 k + 1 <= 560: 42 circles, one more than a 4-gon boundary would allow."""
    obstacles, names, path_xy = crowns(80)
    plan = fit_fence(None, [ring_of(o) for o in obstacles], names, ll(path_xy), HOME, "ardupilot")
    assert len(check(plan, obstacles, names, LineString(path_xy), "ardupilot")) == 42


def test_a_circle_zone_is_the_obstacles_own_bounding_circle() -> None:
    """Round obstacles in a store too small for their vertices become circles around them: the
    centre on the obstacle's, the radius its own plus a few centimetres (lat/lon quantisation)."""
    centres = [(float(x), 60.0) for x in range(0, 400, 20)]
    obstacles = [Polygon(ngon(64, 6.0, cx, cy)) for cx, cy in centres]
    path_xy = np.array([[-50.0, 0.0], [450.0, 0.0]])
    for dialect in ("px4", "ardupilot"):
        plan = fit_fence(None, [ring_of(o) for o in obstacles], [f"t{i}" for i in range(20)], ll(path_xy),
                         HOME, dialect)  # fmt: skip
        zones = check(plan, obstacles, [f"t{i}" for i in range(20)], LineString(path_xy), dialect)
        assert len(zones) == 20
        for z, (cx, cy) in zip(zones, centres, strict=True):
            assert isinstance(z, FenceCircle)
            assert math.dist(circle_xy(z), (cx, cy)) <= 0.02
            assert 6.0 <= z.radius_m <= 6.0 + 0.1


@pytest.mark.parametrize("off", [5.5, 5.8])
def test_bars_near_the_path_in_a_full_store_keep_their_distance(off: float) -> None:
    """Thin bars 5.5 (or 5.8) m off the path, 10 m long: the bounding circle (radius 5) would come
    within 0.5 (0.8) m of the path, closer than the 1 m a zone keeps: they stay rectangles (or
    merge, or are left out), never such circles. (5.8: a clearance of 0.5 m would let the circle in.)"""
    bars = [box(30.0 * i - 5, off, 30.0 * i + 5, off + 0.1) for i in range(40)]
    path_xy = np.array([[-50.0, 0.0], [1250.0, 0.0]])
    names = [f"bar {i}" for i in range(40)]
    line = LineString(path_xy)
    for dialect in ("px4", "ardupilot"):
        plan = fit_fence(None, [ring_of(b) for b in bars], names, ll(path_xy), HOME, dialect)
        zones = check(plan, bars, names, line, dialect)
        assert all(gap(z, line) >= CLEARANCE_M - 1e-6 for z in zones)


def crescent(n: int = 120) -> Polygon:
    """A thick 270-degree arc (radii 12 and 20 around the origin), its mouth open to +x."""
    ang = np.linspace(np.radians(45), np.radians(315), n // 2)
    outer = np.column_stack([20 * np.cos(ang), 20 * np.sin(ang)])
    inner = np.column_stack([12 * np.cos(ang), 12 * np.sin(ang)])[::-1]
    return Polygon(np.vstack([outer, inner]))


def test_a_crescent_round_the_path_is_coarsened_not_left_out() -> None:
    """The path flies into the crescent's mouth: its circle and rectangle would cover the path,
    its 120 vertices do not fit PX4's 64 items. The fence holds it in a coarser polygon that still
    keeps off the path."""
    shape = crescent()
    path_xy = np.array([[60.0, 0.0], [0.0, 0.0], [60.0, 1.0]])
    line = LineString(path_xy)
    plan = fit_fence(None, [ring_of(shape)], ["crescent"], ll(path_xy), HOME, "px4")
    (zone,) = check(plan, [shape], ["crescent"], line, "px4")
    assert isinstance(zone, FencePolygon) and len(zone.vertices) < 64
    assert gap(zone, line) >= CLEARANCE_M - 1e-6


def test_four_crescents_round_the_path_fit_px4() -> None:
    """Four crescents of 120 vertices, the path flying into each mouth, 8.3 m from each: coarsened
    by up to 2 m (a quarter of that distance) they fit PX4's 64 items; none is left out."""
    shapes = [affinity.translate(crescent(), 100.0 * i) for i in range(4)]
    path = [(-40.0, 40.0)]
    for i in range(4):
        cx = 100.0 * i
        path += [(cx + 30, 30.0), (cx + 30, 0.0), (cx, 0.0), (cx + 30, 1.0), (cx + 30, 30.0)]
    path_xy = np.array(path)
    names = [f"crescent {i}" for i in range(4)]
    plan = fit_fence(None, [ring_of(s) for s in shapes], names, ll(path_xy), HOME, "px4")
    zones = check(plan, shapes, names, LineString(path_xy), "px4")
    assert plan.omitted == () and len(zones) == 4


def test_a_small_crescent_close_to_the_path_is_coarsened_by_less() -> None:
    """A crescent of 120 vertices at 0.4 scale, 3.3 m from the path in its mouth: coarsened by a
    quarter of that distance (0.8 m) it fits PX4 and keeps its metre off the path; by 2 m it
    would not keep off, and not coarsened at all it would not fit."""
    shape = affinity.scale(crescent(), 0.4, 0.4, origin=(0, 0))
    path_xy = np.array([[24.0, 0.0], [0.0, 0.0], [24.0, 0.4]])
    line = LineString(path_xy)
    plan = fit_fence(None, [ring_of(shape)], ["crescent"], ll(path_xy), HOME, "px4")
    (zone,) = check(plan, [shape], ["crescent"], line, "px4")
    assert isinstance(zone, FencePolygon) and len(zone.vertices) < 64


def test_the_bytes_end_at_560_exactly() -> None:
    """ArduCopter: 560 bytes fit, 561 hang the vehicle (module docstring of mission.fence)."""
    from gcs_planner.mission.fence import fits

    circle = FenceCircle(False, HOME[0], HOME[1], 3.0)
    at_560 = [FencePolygon(False, ll(ngon(61, 100.0))), *[circle] * 5]  # 4 + 490 + 65 + 1
    at_561 = [FencePolygon(False, ll(ngon(66, 100.0))), *[circle] * 2]  # 4 + 530 + 26 + 1
    assert (store_bytes(at_560), store_bytes(at_561)) == (560, 561)
    assert fits(at_560, "ardupilot") and not fits(at_561, "ardupilot")
    assert fits([circle] * 64, "px4") and not fits([circle] * 65, "px4")


def test_bars_that_fit_only_merged_are_all_held() -> None:
    """Twenty pairs of parallel bars 3 m off the path: each bar is a rectangle (its circle reaches
    the path), 160 items for PX4's 64; a rectangle round both bars of a pair saves four items and
    keeps off the path: merged, every bar is held and none left out."""
    bars, names = [], []
    for i in range(20):
        x = 30.0 * i
        bars += [box(x - 5, 3.0, x + 5, 3.5), box(x - 5, 4.5, x + 5, 5.0)]
        names += [f"bar {i}a", f"bar {i}b"]
    path_xy = np.array([[-50.0, 0.0], [650.0, 0.0]])
    plan = fit_fence(None, [ring_of(b) for b in bars], names, ll(path_xy), HOME, "px4")
    zones = check(plan, bars, names, LineString(path_xy), "px4")
    assert plan.omitted == () and 16 <= len(zones) < 40


def test_crowns_are_merged_only_where_a_merge_saves_items() -> None:
    """Crowns in pairs 4 m apart, 2.5 m off the path: one circle round a pair would reach the
    path, a rectangle round it costs four items for the two circles' two. No merge saves items:
    PX4 keeps 64 circles and leaves the six farthest crowns out."""
    crowns_, names = [], []
    for i in range(35):
        x, y = 30.0 * i, 4.0 + (0.5 if i >= 32 else 0.0)  # the last three pairs a little farther
        crowns_ += [Point(x, y).buffer(1.5, quad_segs=8), Point(x + 4, y).buffer(1.5, quad_segs=8)]
        names += [f"crown {i}a", f"crown {i}b"]
    path_xy = np.array([[-50.0, 0.0], [1100.0, 0.0]])
    plan = fit_fence(None, [ring_of(c) for c in crowns_], names, ll(path_xy), HOME, "px4")
    zones = check(plan, crowns_, names, LineString(path_xy), "px4")
    assert len(zones) == 64 and all(isinstance(z, FenceCircle) for z in zones)
    assert plan.omitted == tuple(sorted(names[-6:]))


def test_fence_cost_is_the_stores_own_count() -> None:
    from gcs_planner.mission.fence import fence_cost

    poly = FencePolygon(False, ll(ngon(5, 10.0)))
    circle = FenceCircle(False, HOME[0], HOME[1], 3.0)
    assert fence_cost([poly, circle, circle]) == (5 + 2, store_bytes([poly, circle, circle]))
    assert fence_cost([poly, circle]) == (5 + 1, store_bytes([poly, circle]))  # an odd count of bytes
    assert fence_cost([]) == (0, 5)


def test_a_path_of_one_point_is_kept_off_too() -> None:
    """A vehicle that only takes off and lands: the fence keeps off that one point."""
    obstacles = [Point(x, 5.0).buffer(2, quad_segs=8) for x in (0.0, 30.0)]
    plan = fit_fence(None, [ring_of(o) for o in obstacles], ["a", "b"], ll([[0.0, 0.0]]), HOME, "px4")
    check(plan, obstacles, ["a", "b"], LineString([(0, 0), (0, 1e-9)]), "px4")
    assert len(plan.zones) == 2


def u_round(x: float) -> Polygon:
    """A U of bars 2 m thick open to -x, its arms 2 m either side of y = 0, 8 vertices."""
    return Polygon([(x - 10, 2), (x + 12, 2), (x + 12, -2), (x - 10, -2), (x - 10, -4), (x + 14, -4),
                    (x + 14, 4), (x - 10, 4)])  # fmt: skip


def test_us_round_the_path_are_never_fenced_by_their_rectangle() -> None:
    """The path flies into each U and out again: its circle and its rectangle would cover the
    path, and it has too few vertices to coarsen. Nine Us are 72 items for PX4's 64: the farthest
    is left out, the others are fenced as they are."""
    us, path = [], [(-40.0, 10.0)]
    for i in range(9):
        x = 60.0 * i
        us.append(u_round(x))
        back = 0.2 if i == 4 else 0.5  # the middle U: 1.8 m from the path, the others 1.5 m
        path += [(x - 20, 10.0), (x - 20, 0.0), (x + 8, 0.0), (x - 20, back), (x - 20, 10.0)]
    path_xy = np.array(path)
    names = [f"U {i}" for i in range(9)]
    plan = fit_fence(None, [ring_of(u) for u in us], names, ll(path_xy), HOME, "px4")
    zones = check(plan, us, names, LineString(path_xy), "px4")
    assert len(zones) == 8 and all(len(z.vertices) == 8 for z in zones)
    assert plan.omitted == ("U 4",)


def wavy_wall(x: float, near: float = 3.0) -> Polygon:
    """A wall 20 m long, 2 m thick, `near` m off the path, its far side a wave of 40 vertices."""
    xs = np.linspace(x - 10, x + 10, 40)
    far = np.column_stack([xs, near + 2.0 + 0.3 * np.sin(xs)])
    return Polygon(np.vstack([[[x - 10, near], [x + 10, near]], far[::-1]]))


@pytest.mark.parametrize("near", [3.0, 0.6])
def test_long_walls_near_the_path_in_a_full_store_become_rectangles(near) -> None:
    """Sixteen walls of 42 vertices off the path: their circles reach the path, so each is held by
    its own rectangle, 4 items, 64 for PX4 exactly (no merge is needed then). At 0.6 m the
    rectangle (grown 5 cm) keeps 0.55 m: more than half the wall's distance, which is enough."""
    walls = [wavy_wall(40.0 * i, near) for i in range(16)]
    names = [f"wall {i}" for i in range(16)]
    path_xy = np.array([[-50.0, 0.0], [700.0, 0.0]])
    plan = fit_fence(None, [ring_of(w) for w in walls], names, ll(path_xy), HOME, "px4")
    zones = check(plan, walls, names, LineString(path_xy), "px4")
    assert plan.omitted == () and len(zones) == 16 and all(len(z.vertices) == 4 for z in zones)


def test_two_crowns_beside_a_full_boundary_share_one_circle() -> None:
    """A 63-vertex boundary leaves PX4 one item: two crowns side by side, far from the path, are
    held together by one circle rather than one left out."""
    obstacles = [Point(x, 60.0).buffer(2, quad_segs=8) for x in (0.0, 5.0)]
    path_xy = np.array([[-50.0, 0.0], [50.0, 0.0]])
    boundary = ll(ngon(63, 300.0))
    plan = fit_fence(boundary, [ring_of(o) for o in obstacles], ["a", "b"], ll(path_xy), HOME, "px4")
    zones = check(plan, obstacles, ["a", "b"], LineString(path_xy), "px4")
    assert plan.omitted == () and len(zones) == 1 and isinstance(zones[0], FenceCircle)


def test_the_merge_that_saves_the_most_items_comes_first() -> None:
    """A 52-vertex boundary, two parallel bars near the path (a rectangle each, one rectangle round
    both saves 4 items) and three pairs of crowns far from it (a circle each, one round a pair saves
    1): 66 items for PX4's 64. The one merge of the bars is enough; the crowns keep their circles."""
    bars = [box(-5, 3.0, 5, 3.5), box(-5, 4.5, 5, 5.0)]
    crowns_ = [Point(x + dx, 60.0).buffer(1.5, quad_segs=8) for x in (0.0, 40.0, 80.0) for dx in (0.0, 4.0)]
    obstacles = crowns_ + bars  # the crowns' merges are looked at first
    names = [f"o{i}" for i in range(len(obstacles))]
    path_xy = np.array([[-50.0, 0.0], [150.0, 0.0]])
    boundary = ll(ngon(52, 300.0))
    plan = fit_fence(boundary, [ring_of(o) for o in obstacles], names, ll(path_xy), HOME, "px4")
    zones = check(plan, obstacles, names, LineString(path_xy), "px4")
    assert plan.omitted == () and len(zones) == 7
    assert sum(isinstance(z, FenceCircle) for z in zones) == 6


def test_a_merge_partner_fifth_in_line_is_found() -> None:
    """Two bars on one side of the path, each with four crowns nearer to it across the path: the
    other bar is each bar's fifth nearest zone, and the one merge that saves four items."""
    bars = [box(-4, 3.0, 4, 3.5), box(8, 3.0, 16, 3.5)]
    crowns_ = [Point(x, -3.0).buffer(0.5, quad_segs=8) for x in (-3, -1, 1, 3, 13, 15, 17, 19)]
    obstacles = bars + crowns_
    names = [f"o{i}" for i in range(len(obstacles))]
    path_xy = np.array([[-20.0, 0.0], [40.0, 0.0]])
    boundary = ll(ngon(52, 300.0))  # 52 + 8 + 8 = 68 items for PX4's 64
    plan = fit_fence(boundary, [ring_of(o) for o in obstacles], names, ll(path_xy), HOME, "px4")
    zones = check(plan, obstacles, names, LineString(path_xy), "px4")
    assert plan.omitted == () and len(zones) == 9
    (rect,) = [z for z in zones if isinstance(z, FencePolygon)]
    assert all(holds(rect, b) for b in bars)


def test_a_merge_that_saves_nothing_is_not_made() -> None:
    """A 61-vertex boundary, a flat triangle along the path (3 items: its circle would reach the
    path, its rectangle costs more) and a crown beside it (a circle): 65 items for PX4's 64. One
    rectangle round both would cost 4, saving nothing: the crown, farther from the path, is left
    out, and the triangle kept."""
    obstacles = [Polygon([(-5, 3.0), (5, 3.0), (0, 3.5)]), Point(6.5, 3.7).buffer(0.5, quad_segs=8)]
    path_xy = np.array([[-20.0, 0.0], [20.0, 0.0]])
    boundary = ll(ngon(61, 300.0))
    plan = fit_fence(
        boundary, [ring_of(o) for o in obstacles], ["triangle", "crown"], ll(path_xy), HOME, "px4"
    )
    (zone,) = check(plan, obstacles, ["triangle", "crown"], LineString(path_xy), "px4")
    assert plan.omitted == ("crown",) and len(zone.vertices) == 3


def test_without_a_boundary_561_bytes_are_refused_too() -> None:
    """No boundary: eleven bars near the path (rectangles, 34 bytes each) and fourteen crowns
    (circles, 13 bytes) are 4 + 374 + 182 + 1 = 561 bytes, one more than ArduCopter takes: the
    fence must give up some bytes (a merge of two bars), not stop there."""
    bars = [box(30.0 * i - 5, 3.0, 30.0 * i + 5, 3.5) for i in range(11)]
    crowns_ = [Point(20.0 * i, 60.0).buffer(1.5, quad_segs=8) for i in range(14)]
    obstacles = bars + crowns_
    names = [f"o{i}" for i in range(len(obstacles))]
    path_xy = np.array([[-50.0, 0.0], [400.0, 0.0]])
    plan = fit_fence(None, [ring_of(o) for o in obstacles], names, ll(path_xy), HOME, "ardupilot")
    zones = check(plan, obstacles, names, LineString(path_xy), "ardupilot")
    assert plan.omitted == () and store_bytes(zones) < 561
