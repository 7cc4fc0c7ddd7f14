"""The geofence fits each autopilot's fence store, contains every obstacle, keeps off the path.

Checked against the store sizes measured on the real stacks, with the formula written out here,
and with shapely on the zones as lat/lon again."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box

from gcs_planner.field.frame import Frame
from gcs_planner.mission.fence import FENCE_CLEARANCE_M, fit_fence
from gcs_planner.mission.items import FenceCircle, FencePolygon

HOME = (2.8167, 101.5012)
FRAME = Frame(*HOME)


def ll(xy: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((float(a), float(b)) for a, b in FRAME.latlon(np.asarray(xy, dtype=float)))


def enu(ring) -> np.ndarray:
    arr = np.asarray(ring, dtype=float)
    return FRAME.xy(arr[:, 0], arr[:, 1])


def store_ok(zones, dialect: str) -> bool:
    """PX4: 64 items; ArduCopter: 70 items and 4 + sum(2 + 8 n) + 13 c + 1 <= 560 bytes."""
    items = sum(len(z.vertices) if isinstance(z, FencePolygon) else 1 for z in zones)
    if dialect == "px4":
        return items <= 64
    size = 4 + sum(2 + 8 * len(z.vertices) for z in zones if isinstance(z, FencePolygon))
    size += 13 * sum(isinstance(z, FenceCircle) for z in zones) + 1
    return items <= 70 and size <= 560


def contains(zone, obstacle: Polygon) -> bool:
    if isinstance(zone, FenceCircle):
        c = FRAME.xy(np.array([zone.lat]), np.array([zone.lon]))[0]
        far = max(math.dist(c, p) for p in obstacle.exterior.coords)
        return far <= zone.radius_m + 0.02
    return Polygon(enu(zone.vertices)).buffer(0.02).contains(obstacle)


def gap(zone, line: LineString) -> float:
    if isinstance(zone, FenceCircle):
        c = FRAME.xy(np.array([zone.lat]), np.array([zone.lon]))[0]
        return line.distance(Point(c)) - zone.radius_m
    return line.distance(Polygon(enu(zone.vertices)))


shapes = st.tuples(
    st.sampled_from(["round", "rect"]),
    st.floats(-300, 300), st.floats(-300, 300), st.floats(2, 30), st.floats(0.3, 1.0),
    st.floats(0, 180), st.integers(8, 64),
)  # fmt: skip


def obstacle(kind, x, y, r, aspect, angle, n) -> Polygon:
    if kind == "round":
        ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return Polygon(np.column_stack([x + r * np.cos(ang), y + r * np.sin(ang)]))
    return affinity.rotate(box(x - r, y - r * aspect, x + r, y + r * aspect), angle, origin="centroid")


@settings(max_examples=60, deadline=None)
@given(st.lists(shapes, min_size=1, max_size=90), st.sampled_from(["px4", "ardupilot"]), st.booleans())
def test_fence_fits_contains_and_keeps_off_the_path(specs, dialect, with_boundary):
    path_xy = np.array([[-400.0, -5.0], [400.0, 7.0], [390.0, 320.0], [-380.0, -330.0]])
    line = LineString(path_xy)
    obstacles = [obstacle(*s) for s in specs]
    keep = [o for o in obstacles if o.distance(line) > 0.2]
    if not keep:
        return
    names = [f"o{i}" for i in range(len(keep))]
    boundary = ll(np.array([[-450, -450], [450, -450], [450, 450], [-450, 450]])) if with_boundary else None
    rings = [ll(np.asarray(o.exterior.coords)[:-1]) for o in keep]
    plan = fit_fence(boundary, rings, names, ll(path_xy), HOME, dialect)
    assert store_ok(plan.zones, dialect)
    inclusion = [z for z in plan.zones if z.inclusion]
    exclusion = [z for z in plan.zones if not z.inclusion]
    if with_boundary:
        assert inclusion == [FencePolygon(True, boundary)]  # the boundary exactly
    else:
        assert inclusion == []
    for name, ring in zip(names, rings, strict=True):
        raw = Polygon(enu(ring))
        held = [z for z in exclusion if contains(z, raw)]
        assert held or name in plan.omitted, name
    for z in exclusion:
        members = [Polygon(enu(r)) for r in rings if contains(z, Polygon(enu(r)))]
        need = min(FENCE_CLEARANCE_M, 0.5 * min(m.distance(line) for m in members))
        assert gap(z, line) >= need - 1e-6
    if plan.omitted:
        nearest = names[int(np.argmin([p.distance(line) for p in keep]))]
        assert nearest not in plan.omitted  # the zones nearest the path are kept first


def test_round_obstacles_become_circles_and_fences_stay_small():
    rings = [
        ll(np.asarray(Point(x, 60).buffer(6, quad_segs=16).exterior.coords)[:-1]) for x in range(0, 400, 20)
    ]
    path = ll(np.array([[-50.0, 0.0], [450.0, 0.0]]))
    for dialect in ("px4", "ardupilot"):
        plan = fit_fence(None, rings, [f"t{i}" for i in range(20)], path, HOME, dialect)
        assert plan.omitted == () and all(isinstance(z, FenceCircle) for z in plan.zones)
        assert len(plan.zones) <= 20


def test_a_zone_that_would_reach_the_path_stays_tight():
    # a long wall 1.5 m from the path: a circle around it would cover the path, its rectangle not
    wall = box(-100, 2, 100, 6)
    path = ll(np.array([[-150.0, 0.5], [150.0, 0.5]]))
    plan = fit_fence(None, [ll(np.asarray(wall.exterior.coords)[:-1])], ["wall"], path, HOME, "px4")
    (zone,) = plan.zones
    assert isinstance(zone, FencePolygon) and len(zone.vertices) == 4
    assert gap(zone, LineString(enu(path))) >= 0.75 - 1e-6


def test_too_many_obstacles_for_px4_leave_the_farthest_out_by_name():
    # 80 crowns in a row, the path weaving between every two: no zone may hold two of them
    rings = [
        ll(np.asarray(Point(40.0 * i, 0).buffer(3, quad_segs=8).exterior.coords)[:-1]) for i in range(80)
    ]
    names = [f"crown {i}" for i in range(80)]
    ys = [(-15.0, 15.0) if i % 2 else (15.0, -15.0) for i in range(-1, 80)]  # a square wave
    path_xy = np.array(
        [[40.0 * i + 20.0, y] for i, pair in zip(range(-1, 80), ys, strict=True) for y in pair]
    )
    path_xy[np.abs(path_xy[:, 0] - 200) < 150, 1] *= 2  # the middle crowns sit farther from the path
    plan = fit_fence(None, rings, names, ll(path_xy), HOME, "px4")
    assert store_ok(plan.zones, "px4")
    assert len(plan.zones) == 64 and len(plan.omitted) == 16
    line = LineString(path_xy)
    kept = [n for n in names if n not in plan.omitted]
    clearance = {n: Polygon(enu(r)).distance(line) for n, r in zip(names, rings, strict=True)}
    assert max(clearance[n] for n in kept) <= min(clearance[n] for n in plan.omitted) + 1e-6
    assert store_ok(fit_fence(None, rings, names, ll(path_xy), HOME, "ardupilot").zones, "ardupilot")
