"""The route as GeoJSON (RFC 7946: [lon, lat] order), for maps and for checking relocations.

One LineString feature (`role = "route"`) with the whole path, then one Point per visit in visiting
order (`role = "visit"`) carrying what the coverage-aware relocation did to it, then one Point per
checkpoint no photo can cover (`role = "uncoverable"`, 100 % coverage loss, not flown). Sorties
write one route LineString per sortie, each tagged `"sortie": k` like its visits.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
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


def sorties_geojson(
    routes: Sequence[GeoRoute], choice: dict[str, Any] | None = None, tags: Sequence[dict[str, int]] = ()
) -> dict[str, Any]:
    """Sorties (or vehicles) as one collection: a "route" LineString per sortie with `"sortie": k`
    (from 1), its visits carrying the same; `tags` (one per route, e.g. {"vehicle": 2, "sortie":
    1}) replace that numbering; the uncoverable once."""
    features: list[dict[str, Any]] = []
    for k, route in enumerate(routes, 1):
        tag = tags[k - 1] if tags else {"sortie": k}
        part = route_geojson(route, choice)["features"]
        for f in part:
            if f["properties"]["role"] in ("route", "visit"):
                f["properties"].update(tag)
                features.append(f)
    if routes:
        features += [
            f for f in route_geojson(routes[0])["features"] if f["properties"]["role"] == "uncoverable"
        ]
    return {"type": "FeatureCollection", "features": features}


def write_route_geojson(route: GeoRoute, choice: dict[str, Any] | None = None) -> str:
    return json.dumps(route_geojson(route, choice), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_sorties_geojson(
    routes: Sequence[GeoRoute], choice: dict[str, Any] | None = None, tags: Sequence[dict[str, int]] = ()
) -> str:
    doc = sorties_geojson(routes, choice, tags)
    return json.dumps(doc, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
