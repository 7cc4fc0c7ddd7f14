"""The independent safety check every route passes before it leaves the tool.

It starts again from the field file's own lat/lon geometry — a fresh ENU frame, the raw obstacles
projected anew — and tests the final lat/lon route with shapely: no segment may enter a raw
obstacle or come nearer to one than the safety margin, nor leave the boundary, and every checkpoint
must be visited once, except those reported uncoverable, each of which must lie under an obstacle
or its margin. It shares no geometry with the planners, so a planner bug cannot hide here.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from gcs_planner.errors import SafetyError
from gcs_planner.field.frame import Frame
from gcs_planner.field.geojson import Field
from gcs_planner.plan.georoute import GeoRoute

MARGIN_TOLERANCE_M = 0.005  # the inflated polygons enclose the true margin; this absorbs rounding only


@dataclass(frozen=True)
class SafetyReport:
    min_clearance_m: float  # smallest distance from the route to a raw obstacle (inf: none)
    inside_boundary: bool
    violations: tuple[str, ...]


def check_route(
    route: GeoRoute, fld: Field, safety_margin_m: float, expected: Collection[str] | None = None
) -> SafetyReport:
    """Re-project the lat/lon route and the field, then test clearance, boundary and visits.
    `expected`: the checkpoints this route must visit once (default: all but the uncoverable; a
    sortie visits its own share)."""
    frame = Frame(fld.start.lat, fld.start.lon, 0.0)
    path_ll = np.asarray(route.path, dtype=float)
    xy = frame.xy(path_ll[:, 0], path_ll[:, 1])
    violations: list[str] = []
    segments = [LineString(xy[i : i + 2]) for i in range(len(xy) - 1) if not np.array_equal(xy[i], xy[i + 1])]
    min_clear = np.inf
    obstacles = _projected(fld, frame)
    for area, poly in zip(fld.obstacles, obstacles, strict=True):
        if not segments:
            break
        dist = shapely.distance(np.array(segments, dtype=object), poly)
        k = int(np.argmin(dist))
        min_clear = min(min_clear, float(dist[k]))
        if dist[k] <= 0.0:
            violations.append(f"route segment {k} enters obstacle {area.name!r}")
        elif dist[k] < safety_margin_m - MARGIN_TOLERANCE_M:
            violations.append(
                f"route segment {k} passes {dist[k]:.2f} m from obstacle {area.name!r}, "
                f"inside the {safety_margin_m:g} m safety margin"
            )
    inside = True
    if fld.boundary is not None:
        boundary = shapely.transform(fld.boundary.geometry, lambda ll: frame.xy(ll[:, 1], ll[:, 0]))
        line = LineString(xy) if len(xy) > 1 else Point(xy[0])
        if not boundary.buffer(1e-3).covers(line):
            inside = False
            violations.append("the route leaves the boundary")
    _check_visits(route, fld, frame, xy, violations, safety_margin_m, expected, obstacles)
    return SafetyReport(min_clearance_m=min_clear, inside_boundary=inside, violations=tuple(violations))


def _projected(fld: Field, frame: Frame) -> list[BaseGeometry]:
    """The obstacles in `frame`, all in one projection (one per obstacle was most of a short
    route's check: a field's sorties are checked one by one against all of its obstacles)."""
    geoms = np.array([a.geometry for a in fld.obstacles], dtype=object)
    return list(shapely.transform(geoms, lambda ll: frame.xy(ll[:, 1], ll[:, 0]))) if len(geoms) else []


def _check_visits(
    route: GeoRoute,
    fld: Field,
    frame: Frame,
    xy: np.ndarray,
    violations: list[str],
    margin: float,
    expected: Collection[str] | None,
    obstacles: list[BaseGeometry],
) -> None:
    skipped = {u.name for u in route.uncoverable}
    names = sorted(v.name for v in route.visits)
    want = (
        sorted(c.name for c in fld.checkpoints if c.name not in skipped)
        if expected is None
        else sorted(expected)
    )
    if names != want:
        missing = sorted(set(want) - set(names))
        violations.append(f"the route does not visit every checkpoint once (missing: {', '.join(missing)})")
    by_name = {c.name: c for c in fld.checkpoints}
    _check_skipped(route, frame, by_name, violations, margin, obstacles)
    at = [(i, int(v)) for i, v in enumerate(route.visit_at) if v >= 0]
    flown = frame.xy(
        np.array([route.visits[v].lat for _, v in at]), np.array([route.visits[v].lon for _, v in at])
    )
    for (i, v), visit_xy in zip(at, flown, strict=True):
        visit = route.visits[v]
        if np.hypot(*(visit_xy - xy[i])) > 1e-3:
            violations.append(f"checkpoint {visit.name!r} is not on the route")
        cp = by_name.get(visit.name)
        if cp is not None and not visit.relocated and (cp.lat, cp.lon) != (visit.lat, visit.lon):
            violations.append(
                f"checkpoint {visit.name!r} is flown at a moved position but not reported relocated"
            )
    if not np.allclose(xy[0], 0.0, atol=1e-3):
        violations.append("the route does not begin at the start")


def _check_skipped(
    route: GeoRoute,
    frame: Frame,
    by_name: dict,
    violations: list[str],
    margin: float,
    obstacles: list[BaseGeometry],
) -> None:
    """A checkpoint left out as uncoverable must be one of the field's and lie under an obstacle or
    its margin: the planner may not drop a checkpoint it could have flown."""
    for u in route.uncoverable:
        cp = by_name.get(u.name)
        if cp is None or (cp.lat, cp.lon) != (u.lat, u.lon):
            violations.append(f"uncoverable checkpoint {u.name!r} is not a checkpoint of the field")
            continue
        if any(v.name == u.name for v in route.visits):
            violations.append(f"checkpoint {u.name!r} is both visited and reported uncoverable")
        pt = Point(frame.xy(cp.lat, cp.lon)[0])
        if not any(o.distance(pt) <= margin + MARGIN_TOLERANCE_M for o in obstacles):
            violations.append(f"checkpoint {u.name!r} is reported uncoverable but lies in the open")


def ensure_safe(route: GeoRoute, fld: Field, safety_margin_m: float) -> SafetyReport:
    """Raise SafetyError (a bug, never a written file) when the check finds anything."""
    report = check_route(route, fld, safety_margin_m)
    if report.violations:
        raise SafetyError(
            "safety check failed (this is a bug; nothing was written): " + "; ".join(report.violations)
        )
    return report
