"""The geofence: the boundary as the inclusion zone, every obstacle inside an exclusion zone, in
no more items than the vehicle's fence store holds.

Stores, measured on the real stacks (ArduCopter 4.7.0-dev, PX4 main 2025-07 SIH): PX4 keeps 64
fence items in all (a polygon vertex or a circle is one item; 65 is refused with NO_SPACE);
ArduCopter keeps 70 items and 560 bytes, 4 + sum(2 + 8 n) over polygons + 13 per circle + 1
(562 and more are refused; exactly 561 hangs the vehicle, so the budget ends at 560).

Each obstacle part gets a zone that contains it and keeps its distance from the planned path (a
circle, a rotated rectangle, the grown and simplified polygon, the polygon itself): at least
`FENCE_CLEARANCE_M`, or half the obstacle's own clearance where the path passes closer. Zones
start as tight as possible (the polygon itself) and are coarsened only as far as the store needs,
the coarsening that fences in the least extra ground per item saved first. When the fence is still
too large, neighbouring zones are merged under one covering zone
that keeps off the path too; what then still does not fit is left out, the zones nearest the path
kept first, and named in `FencePlan.omitted` (the planner's route avoids those obstacles all the
same; the fence is the vehicle's own backstop).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache, partial

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from gcs_planner.field.frame import Frame
from gcs_planner.mission.items import Dialect, FenceCircle, FencePolygon, FenceZone

LatLon = tuple[float, float]
FENCE_CLEARANCE_M = 1.0  # a zone keeps this far from the path (less only where the obstacle does)
MAX_TOLERANCE_M = 2.0  # simplification tolerance cap for a coarsened polygon
GROW_M = 0.05  # zones are grown this much so that lat/lon quantisation (1e-7 deg) never cuts in
CONTAIN_TOL_M = 0.02  # a zone "contains" its obstacle within this (quantised field vertices)


@dataclass(frozen=True)
class FenceStore:
    """What one autopilot's fence store takes."""

    max_items: int
    max_bytes: int | None = None  # ArduCopter's storage formula (see the module docstring)


STORES: dict[Dialect, FenceStore] = {"px4": FenceStore(64), "ardupilot": FenceStore(70, 560)}


def fence_cost(zones: Sequence[FenceZone]) -> tuple[int, int]:
    """(items, ArduCopter storage bytes) of a fence."""
    items = sum(len(z.vertices) if isinstance(z, FencePolygon) else 1 for z in zones)
    size = 4 + sum(2 + 8 * len(z.vertices) if isinstance(z, FencePolygon) else 13 for z in zones) + 1
    return items, size


def fits(zones: Sequence[FenceZone], dialect: Dialect) -> bool:
    store = STORES[dialect]
    items, size = fence_cost(zones)
    return items <= store.max_items and (store.max_bytes is None or size <= store.max_bytes)


@dataclass(frozen=True)
class FencePlan:
    zones: tuple[FenceZone, ...]  # polygons first, then circles (the order .plan files keep)
    omitted: tuple[str, ...] = ()  # obstacles left out because the store is full


@dataclass
class _Zone:
    shape: BaseGeometry  # ENU: a Polygon, or a circle as Point.buffer (for distances only)
    circle: tuple[float, float, float] | None  # (x, y, r) when the zone is a circle
    members: list[int]  # obstacle part indices it contains
    gap_m: float  # its distance from the path
    _cost: tuple[int, int] | None = field(default=None, repr=False)  # the merging loop asks often
    _centre: tuple[float, float] | None = field(default=None, repr=False)

    def cost(self) -> tuple[int, int]:
        if self._cost is None:
            n = 1 if self.circle is not None else len(self.shape.exterior.coords) - 1
            self._cost = (1, 13) if self.circle is not None else (n, 2 + 8 * n)
        return self._cost

    def centre(self) -> tuple[float, float]:
        if self._centre is None:
            c = self.shape.centroid
            self._centre = (float(c.x), float(c.y))
        return self._centre


def _largest_polygon(geom: BaseGeometry) -> Polygon:
    """A repaired ring's polygon (the field check already refused rings that fall apart)."""
    if isinstance(geom, Polygon):
        return geom
    polys = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]
    return max(polys, key=lambda g: g.area) if polys else Polygon()


def _circle_zone(geom: BaseGeometry) -> tuple[float, float, float]:
    c = shapely.minimum_bounding_circle(geom)
    centre = c.centroid
    r = math.sqrt(c.area / math.pi) if c.area > 0 else 0.0
    far = max(Point(centre.x, centre.y).hausdorff_distance(geom), r)  # polygon approx of the circle
    return float(centre.x), float(centre.y), far + GROW_M


def _candidates(poly: Polygon, line: BaseGeometry, need: float, shapes: _Cover) -> list[_Zone]:
    """Zones containing `poly` that keep `need` off the path, cheapest first (the raw one last)."""
    out: list[_Zone] = []
    (x, y, r), disc, rect = shapes
    gap = float(line.distance(Point(x, y))) - r
    if gap >= need:
        out.append(_Zone(disc, (x, y, r), [], gap))
    if rect is not None and rect.distance(line) >= need:
        out.append(_Zone(rect, None, [], float(rect.distance(line))))
    t = min(MAX_TOLERANCE_M, float(line.distance(poly)) / 4.0)
    if len(poly.exterior.coords) > 9 and t >= 0.05:
        coarse = poly.buffer(1.05 * t, quad_segs=8).simplify(t, preserve_topology=True)
        if isinstance(coarse, Polygon) and coarse.buffer(CONTAIN_TOL_M).contains(poly):
            coarse = shapely.Polygon(coarse.exterior)
            if coarse.distance(line) >= need:
                out.append(_Zone(coarse, None, [], float(coarse.distance(line))))
    raw = shapely.Polygon(poly.exterior)
    out.append(_Zone(raw, None, [], float(raw.distance(line))))
    return sorted(out, key=lambda z: z.cost())


def _tightness(zones: list[_Zone], j: int) -> tuple[float, tuple[int, int]]:
    return zones[j].shape.area, zones[j].cost()


def _coarsened(options: list[list[_Zone]], fixed: tuple[int, int], store: FenceStore) -> list[_Zone]:
    """One zone per obstacle part: the tightest while the store has room, then the coarsening
    that adds the least fenced area per item saved, one step at a time, until the fence fits."""
    pick = [min(range(len(c)), key=partial(_tightness, c)) for c in options]

    def step(i: int) -> tuple[float, int, int] | None:
        cur = options[i][pick[i]]
        best = None
        for j, z in enumerate(options[i]):
            saved = cur.cost()[0] - z.cost()[0]
            if saved > 0:
                ratio = max(z.shape.area - cur.shape.area, 0.0) / saved
                if best is None or ratio < best[0]:
                    best = (ratio, i, j)
        return best

    heap = [s for s in map(step, range(len(options))) if s is not None]
    heapq.heapify(heap)
    cost = _total([c[k] for c, k in zip(options, pick, strict=True)], fixed)
    while heap and _over(cost, store):
        _, i, j = heapq.heappop(heap)
        old, new = options[i][pick[i]].cost(), options[i][j].cost()
        cost = (cost[0] - old[0] + new[0], cost[1] - old[1] + new[1])
        pick[i] = j
        nxt = step(i)
        if nxt is not None:
            heapq.heappush(heap, nxt)
    return [c[k] for c, k in zip(options, pick, strict=True)]


def _merged(a: _Zone, b: _Zone, shapes: _FieldShapes, line: BaseGeometry, need: float) -> _Zone | None:
    """The cheapest zone covering both zones' obstacles that keeps `need` off the path."""
    members = a.members + b.members
    (x, y, r), disc, rect = shapes.cover(tuple(sorted(members)))
    gap = float(line.distance(Point(x, y))) - r
    if gap >= need:
        return _Zone(disc, (x, y, r), members, gap)
    if rect is not None and rect.distance(line) >= need:
        return _Zone(rect, None, members, float(rect.distance(line)))
    return None


_Cover = tuple[tuple[float, float, float], Polygon, "Polygon | None"]  # circle, its disc, rectangle


@dataclass
class _FieldShapes:
    """What of a fence does not depend on the path: the obstacle parts and the covering circle and
    rectangle of any set of them. A field's sorties (or a fleet's vehicles) fit one fence each on
    the same obstacles, and most of a fit's time is these shapes, so they are kept between fits."""

    parts: list[Polygon]
    covers: dict[tuple[int, ...], _Cover] = field(default_factory=dict)

    def cover(self, members: tuple[int, ...]) -> _Cover:
        got = self.covers.get(members)
        if got is None:
            geom = (
                self.parts[members[0]]
                if len(members) == 1
                else shapely.union_all([self.parts[i] for i in members])
            )
            x, y, r = _circle_zone(geom)
            rect = geom.minimum_rotated_rectangle.buffer(GROW_M, join_style="mitre")
            ok = isinstance(rect, Polygon) and len(rect.exterior.coords) == 5
            got = self.covers[members] = (
                (x, y, r),
                Point(x, y).buffer(r, quad_segs=32),
                rect if ok else None,
            )
        return got


@lru_cache(maxsize=4)
def _field_shapes(home: LatLon, obstacles: tuple[tuple[LatLon, ...], ...]) -> _FieldShapes:
    frame = Frame(home[0], home[1], 0.0)
    parts = []
    for ring in obstacles:
        arr = np.asarray(ring, dtype=float)
        parts.append(_largest_polygon(shapely.make_valid(Polygon(frame.xy(arr[:, 0], arr[:, 1])))))
    return _FieldShapes(parts)


def _total(zones: list[_Zone], fixed: tuple[int, int]) -> tuple[int, int]:
    items, size = fixed
    for z in zones:
        i, s = z.cost()
        items, size = items + i, size + s
    return items, size


def _over(cost: tuple[int, int], store: FenceStore) -> bool:
    return cost[0] > store.max_items or (store.max_bytes is not None and cost[1] > store.max_bytes)


def fit_fence(
    boundary: Sequence[LatLon] | None,
    obstacles: Sequence[Sequence[LatLon]],
    names: Sequence[str],
    path: Sequence[LatLon],
    home: LatLon,
    dialect: Dialect,
) -> FencePlan:
    """The fence for `dialect`'s store: the boundary exactly, each obstacle part in a zone."""
    store = STORES[dialect]
    frame = Frame(home[0], home[1], 0.0)

    def xy(ring: Sequence[LatLon]) -> np.ndarray:
        arr = np.asarray(ring, dtype=float)
        return frame.xy(arr[:, 0], arr[:, 1])

    path_xy = xy(path)
    line = LineString(path_xy) if len(path_xy) > 1 else Point(path_xy[0])
    head: list[FenceZone] = [FencePolygon(True, tuple(boundary))] if boundary is not None else []
    fixed = fence_cost(head) if head else (0, 5)
    shapes = _field_shapes(home, tuple(tuple(map(tuple, ring)) for ring in obstacles))
    parts = shapes.parts
    options = [
        _candidates(poly, line, min(FENCE_CLEARANCE_M, 0.5 * float(poly.distance(line))), shapes.cover((i,)))
        for i, poly in enumerate(parts)
    ]
    zones = _coarsened(options, fixed, store)
    for i, zone in enumerate(zones):
        zone.members = [i]
    # merge neighbours while the fence is too large and a merge saves items; a pair's merge depends
    # only on its two zones, so it is computed once however many rounds see the pair again
    merges: dict[tuple[tuple[int, ...], tuple[int, ...]], _Zone | None] = {}
    while _over(_total(zones, fixed), store) and len(zones) > 1:
        best: tuple[int, int, int, _Zone] | None = None
        centres = np.array([z.centre() for z in zones])
        nearest = np.argsort(
            np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1)), axis=1
        )
        for a in range(len(zones)):
            for b in nearest[a, 1:6].tolist():
                key = (tuple(zones[a].members), tuple(zones[b].members))
                if key not in merges:
                    need = min(FENCE_CLEARANCE_M, min(zones[a].gap_m, zones[b].gap_m))
                    merges[key] = _merged(zones[a], zones[b], shapes, line, need)
                m = merges[key]
                if m is None:
                    continue
                saved = zones[a].cost()[0] + zones[b].cost()[0] - m.cost()[0]
                if saved > 0 and (best is None or saved > best[0]):
                    best = (saved, a, b, m)
        if best is None:
            break
        _, a, b, m = best
        zones = [z for k, z in enumerate(zones) if k not in (a, b)] + [m]
    omitted: list[str] = []
    if _over(_total(zones, fixed), store):
        zones.sort(key=lambda z: z.gap_m)  # nearest the path first: those are kept
        while zones and _over(_total(zones, fixed), store):
            dropped = zones.pop()
            omitted += [names[i] for i in dropped.members]
    polygons: list[FenceZone] = []
    circles: list[FenceZone] = []
    for z in sorted(zones, key=lambda z: min(z.members)):
        if z.circle is not None:
            cx, cy, r = z.circle
            lat, lon = frame.latlon(np.array([[cx, cy]]))[0]
            circles.append(FenceCircle(False, float(lat), float(lon), r))
        else:
            ring = np.asarray(z.shape.exterior.coords)[:-1]
            polygons.append(FencePolygon(False, tuple((float(a), float(b)) for a, b in frame.latlon(ring))))
    if head and not fits(head, dialect):
        items, size = fence_cost(head)
        raise FenceTooLarge(
            f"the boundary alone needs {items} fence items ({size} bytes); {dialect} stores "
            f"{store.max_items}" + (f" and {store.max_bytes} bytes" if store.max_bytes else "")
        )
    return FencePlan(tuple(head + polygons + circles), tuple(sorted(set(omitted))))


class FenceTooLarge(ValueError):
    """The boundary polygon alone is larger than the vehicle's fence store."""


def zone_ring(zone: FenceZone, sides: int = 64) -> tuple[LatLon, ...]:
    """A zone as an open lat/lon ring; a circle as the `sides`-gon around it (it contains the
    circle, so a path clear of the ring is clear of the circle)."""
    if isinstance(zone, FencePolygon):
        return zone.vertices
    frame = Frame(zone.lat, zone.lon, 0.0)
    r = zone.radius_m / math.cos(math.pi / sides)
    ang = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    ring = frame.latlon(np.column_stack([r * np.cos(ang), r * np.sin(ang)]))
    return tuple((float(a), float(b)) for a, b in ring)
