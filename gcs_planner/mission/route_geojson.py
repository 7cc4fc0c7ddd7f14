"""The route as GeoJSON (RFC 7946: [lon, lat] order), for maps and for checking relocations.

One LineString feature (`role = "route"`) with the whole path, then one Point per visit in visiting
order (`role = "visit"`) carrying what the coverage-aware relocation did to it, then one Point per
checkpoint no photo can cover (`role = "uncoverable"`, 100 % coverage loss, not flown).
"""

from __future__ import annotations

import json
from typing import Any

from gcs_planner.plan.georoute import GeoRoute


def route_geojson(route: GeoRoute, choice: dict[str, Any] | None = None) -> dict[str, Any]:
    """The FeatureCollection as plain data; `choice` (the Pareto pick) goes on the route feature."""
    features: list[dict[str, Any]] = [
        {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": [[lon, lat] for lat, lon in route.path]},
            "properties": {
                "role": "route",
                "altitude_m": route.altitude_m,
                "speed_m_s": route.speed_m_s,
                "home": [route.home_lon, route.home_lat],
                "finish_is_start": route.finish_is_start,
                **({"choice": choice} if choice else {}),
            },
        }
    ]
    for visit in sorted(route.visits, key=lambda v: v.order):
        props: dict[str, Any] = {
            "role": "visit",
            "order": visit.order,
            "name": visit.name,
            "relocated": visit.relocated,
            "offset_m": visit.offset_m,
            "coverage_loss_pct": visit.coverage_loss_pct,
        }
        if visit.relocated and visit.original_lat is not None and visit.original_lon is not None:
            props["original"] = [visit.original_lon, visit.original_lat]
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [visit.lon, visit.lat]},
                "properties": props,
            }
        )
    for u in route.uncoverable:
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [u.lon, u.lat]},
                "properties": {
                    "role": "uncoverable",
                    "name": u.name,
                    "coverage_loss_pct": u.coverage_loss_pct,
                },
            }
        )
    return {"type": "FeatureCollection", "features": features}


def write_route_geojson(route: GeoRoute, choice: dict[str, Any] | None = None) -> str:
    return json.dumps(route_geojson(route, choice), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
