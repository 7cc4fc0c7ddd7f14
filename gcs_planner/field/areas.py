"""Obstacle and boundary polygons checked and repaired in the local ENU frame, not in lon/lat.

In lon/lat a small obstacle across the antimeridian (vertices at 179.9999 and -179.9999) spans the
globe, and one around a pole crosses itself; projected vertex by vertex onto the plane the
planners use, both are the small valid polygons they are. So validity, `--fix` (make_valid) and
the zero-area test run on the projected rings, and a repaired polygon goes back to lon/lat vertex
by vertex. A MultiPolygon's parts are united in the plane: RFC 7946's split form (a polygon cut
at the antimeridian into two parts that share the cut) becomes the one obstacle it describes.
A boundary's holes become obstacles of their own (inflated by the margin, fenced as exclusion
zones) and the boundary keeps only its outer ring.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.validation import explain_validity

from gcs_planner.field.frame import Frame

Ring = list[tuple[float, float]]  # (lon, lat) positions as the file gives them
SNAP_M = 1e-4  # parts closer than this (a cut's two sides, rounding apart) are joined
MIN_AREA_M2 = 1e-6  # a square millimetre


@dataclass(frozen=True)
class RawArea:
    """A (Multi)Polygon as parsed: `parts` is a list of rings lists (outer ring, then holes)."""

    who: str  # how messages name the feature
    parts: list[list[Ring]]


@dataclass(frozen=True)
class LocalArea:
    """A valid polygonal area: lon/lat geometry (vertex for vertex what `enu` holds) and its ENU form."""

    lonlat: Polygon | MultiPolygon
    enu: Polygon | MultiPolygon


def check_area(
    raw: RawArea, frame: Frame, fix: bool, problems: list[str], warnings: list[str]
) -> LocalArea | None:
    """Validate (and with `fix` repair) one area in ENU; None (and a problem) when it is unusable."""
    parts_enu: list[Polygon] = []
    changed = len(raw.parts) > 1
    for k, rings in enumerate(raw.parts):
        where = raw.who if len(raw.parts) == 1 else f"{raw.who} polygon {k}"
        xy_rings = [_project(frame, ring) for ring in rings]
        if _flat(xy_rings[0]):
            problems.append(f"{where}: polygon has zero area: its vertices lie on one line")
            return None
        poly = Polygon(xy_rings[0], xy_rings[1:])
        if not poly.is_valid:
            reason = _where_text(explain_validity(poly), frame)
            repaired = _polygonal(shapely.make_valid(poly))
            if repaired is None or _flat(np.asarray(repaired.envelope.exterior.coords), repaired.area):
                problems.append(f"{where}: polygon has zero area: its ring folds back on itself ({reason})")
                return None
            if not fix:
                problems.append(f"{where}: invalid polygon: {reason} (--fix repairs it with make_valid)")
                return None
            warnings.append(f"{where}: repaired invalid polygon ({reason})")
            changed = True
            parts_enu.extend(getattr(repaired, "geoms", [repaired]))
        else:
            parts_enu.append(poly)
    enu = _joined(parts_enu)
    if enu.area < MIN_AREA_M2:
        problems.append(f"{raw.who}: polygon has zero area")
        return None
    if not changed:  # keep the file's own coordinates bit for bit
        rings0 = raw.parts[0]
        return LocalArea(lonlat=Polygon(rings0[0], rings0[1:]), enu=enu)
    return LocalArea(lonlat=_to_lonlat(enu, frame), enu=enu)


def split_holes(area: LocalArea) -> tuple[LocalArea, list[LocalArea]]:
    """A boundary without its holes, and each hole as an area of its own."""
    if not isinstance(area.lonlat, Polygon) or not area.lonlat.interiors:
        return area, []
    outer = LocalArea(Polygon(area.lonlat.exterior), Polygon(area.enu.exterior))
    holes = [
        LocalArea(Polygon(h_ll), Polygon(h_xy))
        for h_ll, h_xy in zip(area.lonlat.interiors, area.enu.interiors, strict=True)
    ]
    return outer, holes


def _project(frame: Frame, ring: Ring) -> np.ndarray:
    arr = np.asarray(ring, dtype=float)
    return frame.xy(arr[:, 1], arr[:, 0])


def _flat(xy: np.ndarray, area: float | None = None) -> bool:
    """No area to speak of: below 1e-6 of the square of the points' spread (vertices on one line
    bow by ~d^2 / R in the plane, far below that) or below a square millimetre."""
    hull = shapely.MultiPoint(xy).convex_hull
    size = float(hull.length)
    return (hull.area if area is None else area) < max(MIN_AREA_M2, 1e-6 * size * size)


def _joined(parts: Sequence[Polygon]) -> Polygon | MultiPolygon:
    """The parts united, each snapped onto what came before it (a cut's two sides meet exactly)."""
    merged: Polygon | MultiPolygon = parts[0]
    for part in parts[1:]:
        merged = shapely.union(merged, shapely.snap(part, merged, SNAP_M))
    out = _polygonal(merged)
    return out if out is not None else Polygon()


def _to_lonlat(enu: Polygon | MultiPolygon, frame: Frame) -> Polygon | MultiPolygon:
    def back(xy: np.ndarray) -> np.ndarray:
        latlon = frame.latlon(xy)
        return latlon[:, ::-1]

    return shapely.transform(enu, back)


def _polygonal(geom: shapely.Geometry) -> Polygon | MultiPolygon | None:
    """Keep only the polygonal part of a geometry (what make_valid or a union returns)."""
    if isinstance(geom, Polygon | MultiPolygon):
        return geom
    parts = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon | MultiPolygon)]
    if not parts:
        return None
    merged = shapely.union_all(parts)
    return merged if isinstance(merged, Polygon | MultiPolygon) else None


def _where_text(reason: str, frame: Frame) -> str:
    """`Self-intersection[12.3 -4.5]` (ENU) -> `self-intersection at lon 101.6, lat 2.8`."""
    if "[" in reason and reason.endswith("]"):
        kind, _, xy = reason[:-1].partition("[")
        parts = xy.split()
        if len(parts) == 2:
            try:
                lat, lon = frame.latlon(np.array([[float(parts[0]), float(parts[1])]]))[0]
            except ValueError:
                return reason.lower()
            return f"{kind.strip().lower()} at lon {lon:.7f}, lat {lat:.7f}"
    return reason.lower()
