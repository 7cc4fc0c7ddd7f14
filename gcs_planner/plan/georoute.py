"""The planned flight in lat/lon: what the planners hand to mission building and export.

`to_georoute` converts an ENU Plan back through the same frame, keeping input positions bit-exact.
Everything here is WGS84 degrees; altitudes are metres relative to home unless named `_amsl_m`.
It is plain data so that mission, export and upload code never sees the ENU frame or the grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the Plan type only: mission and vehicle code import GeoRoute without the planners
    from gcs_planner.plan.planner import Plan

LatLon = tuple[float, float]


@dataclass(frozen=True)
class Visit:
    """One checkpoint as flown: where the photo is taken and how much coverage that costs."""

    order: int  # 0-based position in the visiting order
    name: str
    lat: float  # the point actually visited (P_adj when relocated, else the checkpoint itself)
    lon: float
    relocated: bool = False
    original_lat: float | None = None  # the checkpoint P_i when relocated
    original_lon: float | None = None
    offset_m: float = 0.0
    coverage_loss_pct: float = 0.0


@dataclass(frozen=True)
class GeoRoute:
    """The whole flight path start -> finish with the checkpoint visits marked on it.

    `path` holds every vertex of the flight path in order, start first and finish last.
    `visit_at[i]` is the index into `visits` of the checkpoint reached at `path[i]`, or -1 for a
    fly-through corner (and for start and finish).
    """

    home_lat: float
    home_lon: float
    home_amsl_m: float
    path: tuple[LatLon, ...]
    visit_at: tuple[int, ...]
    visits: tuple[Visit, ...]
    altitude_m: float = 30.0
    speed_m_s: float = 5.0
    boundary: tuple[LatLon, ...] | None = None  # inclusion fence ring (open: first != last)
    obstacles: tuple[tuple[LatLon, ...], ...] = field(default_factory=tuple)  # raw obstacle rings
    obstacle_names: tuple[str, ...] = field(default_factory=tuple)
    finish_is_start: bool = True
    uncoverable: tuple[Uncoverable, ...] = ()  # checkpoints no photo can cover: not on the path


@dataclass(frozen=True)
class Uncoverable:
    """A checkpoint deep under an obstacle: reported (100 % coverage loss), never flown to."""

    name: str
    lat: float
    lon: float
    coverage_loss_pct: float = 100.0


def to_georoute(plan: Plan, uncoverable: Sequence[Any] = ()) -> GeoRoute:
    """Back to lat/lon; start, finish and unmoved checkpoints take the field's own coordinates.
    `uncoverable`: the field's checkpoints (name, lat, lon) the plan leaves out."""
    scene = plan.scene
    fld = scene.field
    latlon = scene.frame.latlon(plan.path)
    latlon[0] = (fld.start.lat, fld.start.lon)
    end = fld.finish or fld.start
    latlon[-1] = (end.lat, end.lon)
    visit_at = np.full(len(latlon), -1, dtype=np.int64)
    visits: list[Visit] = []
    for order, i in enumerate(plan.order):
        cp = fld.checkpoints[int(i)]
        vertex = int(plan.visit_vertex[int(i)])
        if plan.relocated[i]:
            lat, lon = (float(v) for v in latlon[vertex])
            visit = Visit(
                order=order,
                name=cp.name,
                lat=lat,
                lon=lon,
                relocated=True,
                original_lat=cp.lat,
                original_lon=cp.lon,
                offset_m=float(plan.offset_m[i]),
                coverage_loss_pct=float(plan.coverage_loss_pct[i]),
            )
        else:
            latlon[vertex] = (cp.lat, cp.lon)
            visit = Visit(order=order, name=cp.name, lat=cp.lat, lon=cp.lon)
        visit_at[vertex] = order
        visits.append(visit)

    def ring(area_geom) -> tuple[tuple[float, float], ...]:
        coords = list(area_geom.exterior.coords)[:-1]
        return tuple((float(lat), float(lon)) for lon, lat in coords)

    boundary = ring(fld.boundary.geometry) if fld.boundary is not None else None
    obstacles, names = [], []
    for area in fld.obstacles:
        for part in getattr(area.geometry, "geoms", [area.geometry]):
            obstacles.append(ring(part))
            names.append(area.name)
    return GeoRoute(
        home_lat=fld.start.lat,
        home_lon=fld.start.lon,
        home_amsl_m=fld.start_amsl_m,
        path=tuple((float(a), float(b)) for a, b in latlon),
        visit_at=tuple(int(v) for v in visit_at),
        visits=tuple(visits),
        altitude_m=scene.mission.altitude_m,
        speed_m_s=scene.mission.speed_m_s,
        boundary=boundary,
        obstacles=tuple(obstacles),
        obstacle_names=tuple(names),
        finish_is_start=scene.finish_is_start,
        uncoverable=tuple(Uncoverable(c.name, c.lat, c.lon) for c in uncoverable),
    )
