"""ENU plan -> lat/lon GeoRoute through the same frame, with input positions kept bit-exact."""

from __future__ import annotations

import numpy as np

from gcs_planner.georoute import GeoRoute, Visit
from gcs_planner.plan import Plan


def to_georoute(plan: Plan) -> GeoRoute:
    """Back to lat/lon; start, finish and unmoved checkpoints take the field's own coordinates."""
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
    )
