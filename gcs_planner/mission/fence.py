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


def _candidates(i: int, line: BaseGeometry, need: float, shapes: _FieldShapes) -> list[_Zone]:
    """Zones containing part `i` that keep `need` off the path, cheapest first (the raw one last)."""
    out: list[_Zone] = []
    poly = shapes.parts[i]
    (x, y, r), disc, rect, centre = shapes.cover((i,))
    gap = float(line.distance(centre)) - r
    if gap >= need:
        out.append(_Zone(disc, (x, y, r), [], gap))
    if rect is not None and rect.distance(line) >= need:
        out.append(_Zone(rect, None, [], float(rect.distance(line))))
    t = min(MAX_TOLERANCE_M, float(line.distance(poly)) / 4.0)
    if len(poly.exterior.coords) > 9 and t >= 0.05:
        coarse = shapes.coarse(i, t)
        if coarse is not None and coarse.distance(line) >= need:
            out.append(_Zone(coarse, None, [], float(coarse.distance(line))))
    raw = shapes.raw(i)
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
    members = sorted(a.members + b.members)  # two sorted runs: a linear merge
    (x, y, r), disc, rect, centre = shapes.cover(tuple(members))
    gap = float(line.distance(centre)) - r
    if gap >= need:
        return _Zone(disc, (x, y, r), members, gap)
    if rect is not None and rect.distance(line) >= need:
        return _Zone(rect, None, members, float(rect.distance(line)))
    return None


_Members = tuple[int, ...]  # a zone's obstacles: its name (each obstacle is in exactly one zone)


def _merge_neighbours(
    zones: list[_Zone], fixed: tuple[int, int], store: FenceStore, shapes: _FieldShapes, line: BaseGeometry
) -> list[_Zone]:
    """Merge neighbours while the fence is too large and a merge saves items: each round the pair
    (a zone, one of its 5 nearest) that saves the most, the first such in zone order.

    A pair's merge depends only on its two zones, and a zone's best pair only on its neighbours,
    so a zone whose 5 nearest are the ones of the round before keeps its best pair: a round
    re-prices the zones next to the last merge, not every pair."""
    merges: dict[tuple[_Members, _Members], _Zone | None] = {}
    best_of: dict[_Members, tuple[tuple[_Members, ...], tuple[int, _Members, _Zone] | None]] = {}
    centres = np.array([z.centre() for z in zones]).reshape(-1, 2)
    dist = np.hypot(centres[:, None, 0] - centres[None, :, 0], centres[:, None, 1] - centres[None, :, 1])
    while _over(_total(zones, fixed), store) and len(zones) > 1:
        best: tuple[int, int, int, _Zone] | None = None
        nearest = np.argsort(dist, axis=1)
        keys = [tuple(z.members) for z in zones]
        for a, (za, near) in enumerate(zip(zones, nearest[:, 1:6].tolist(), strict=True)):
            ids = tuple(map(keys.__getitem__, near))
            kept = best_of.get(keys[a])
            if kept is None or kept[0] != ids:
                mine: tuple[int, _Members, _Zone] | None = None
                for b in near:
                    zb, key = zones[b], (keys[a], keys[b])
                    if key not in merges:
                        need = min(FENCE_CLEARANCE_M, min(za.gap_m, zb.gap_m))
                        merges[key] = _merged(za, zb, shapes, line, need)
                    m = merges[key]
                    if m is None:
                        continue
                    saved = za.cost()[0] + zb.cost()[0] - m.cost()[0]
                    if saved > 0 and (mine is None or saved > mine[0]):
                        mine = (saved, keys[b], m)
                kept = best_of[keys[a]] = (ids, mine)
            mine = kept[1]
            if mine is not None and (best is None or mine[0] > best[0]):
                best = (mine[0], a, near[ids.index(mine[1])], mine[2])
        if best is None:
            break
        _, a, b, m = best
        zones = [z for k, z in enumerate(zones) if k not in (a, b)] + [m]
        # the distances between the zones' centres follow the list: a and b out, m at the end
        centres = np.vstack([np.delete(centres, (a, b), axis=0), m.centre()])
        mx, my = m.centre()
        row = np.hypot(centres[:-1, 0] - mx, centres[:-1, 1] - my)
        dist = np.delete(np.delete(dist, (a, b), axis=0), (a, b), axis=1)
        dist = np.block([[dist, row[:, None]], [row[None, :], np.zeros((1, 1))]])
    return zones


#: circle (x, y, r), its disc, the rectangle (None where degenerate), the circle's centre
_Cover = tuple[tuple[float, float, float], Polygon, "Polygon | None", Point]


@dataclass
class _FieldShapes:
    """What of a fence does not depend on the path: the obstacle parts and the covering circle and
    rectangle of any set of them. A field's sorties (or a fleet's vehicles) fit one fence each on
    the same obstacles, and most of a fit's time is these shapes, so they are kept between fits."""

    parts: list[Polygon]
    covers: dict[tuple[int, ...], _Cover] = field(default_factory=dict)
    coarsened: dict[tuple[int, float], Polygon | None] = field(default_factory=dict)
    rings: dict[int, Polygon] = field(default_factory=dict)

    def coarse(self, i: int, t: float) -> Polygon | None:
        """Part `i` grown by 1.05 t and simplified by t, where that still holds it (else None).
        t is capped (MAX_TOLERANCE_M) for every part farther than 4 t from the path, so most
        fits ask for the same t."""
        key = (i, t)
        if key not in self.coarsened:
            poly = self.parts[i]
            coarse = poly.buffer(1.05 * t, quad_segs=8).simplify(t, preserve_topology=True)
            holds = isinstance(coarse, Polygon) and coarse.buffer(CONTAIN_TOL_M).contains(poly)
            self.coarsened[key] = shapely.Polygon(coarse.exterior) if holds else None
        return self.coarsened[key]

    def raw(self, i: int) -> Polygon:
        """Part `i` without its holes: the tightest zone."""
        got = self.rings.get(i)
        if got is None:
            got = self.rings[i] = shapely.Polygon(self.parts[i].exterior)
        return got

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
            centre = Point(x, y)
            disc = centre.buffer(r, quad_segs=32)
            got = self.covers[members] = ((x, y, r), disc, rect if ok else None, centre)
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
    options = [
        _candidates(i, line, min(FENCE_CLEARANCE_M, 0.5 * float(poly.distance(line))), shapes)
        for i, poly in enumerate(shapes.parts)
    ]
    zones = _coarsened(options, fixed, store)
    for i, zone in enumerate(zones):
        zone.members = [i]
    zones = _merge_neighbours(zones, fixed, store, shapes, line)
    omitted: list[str] = []
    if _over(_total(zones, fixed), store):
        zones.sort(key=lambda z: z.gap_m)  # nearest the path first: those are kept
        while zones and _over(_total(zones, fixed), store):
            dropped = zones.pop()
            omitted += [names[i] for i in dropped.members]
    polygons: list[FenceZone] = []
    circles: list[FenceZone] = []
    zones.sort(key=lambda z: min(z.members))
    # every zone's points in one projection (one per zone was most of a small fence's time)
    rings = [
        np.array([z.circle[:2]]) if z.circle is not None else np.asarray(z.shape.exterior.coords)[:-1]
        for z in zones
    ]
    ends = np.cumsum([len(r) for r in rings])
    lls = np.split(frame.latlon(np.vstack(rings)), ends[:-1]) if rings else []
    for z, ll in zip(zones, lls, strict=True):
        if z.circle is not None:
            circles.append(FenceCircle(False, float(ll[0, 0]), float(ll[0, 1]), z.circle[2]))
        else:
            polygons.append(FencePolygon(False, tuple((float(a), float(b)) for a, b in ll)))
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
