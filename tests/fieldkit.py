"""Build field GeoJSON from shapes drawn in metres (ENU at the start) for tests."""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
from shapely.geometry import Point, Polygon, box

from gcs_planner.field import Field, parse_field
from gcs_planner.frame import Frame

SITE = (2.8167, 101.5012)


def circle(x: float, y: float, r: float) -> Polygon:
    return Point(x, y).buffer(r, quad_segs=6)


def rect(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    return box(x0, y0, x1, y1)


def field_text(
    checkpoints: Sequence[tuple[float, float]],
    obstacles: Sequence[Polygon] = (),
    boundary: Polygon | None = None,
    finish: tuple[float, float] | None = None,
    mission: dict | None = None,
    site: tuple[float, float] = SITE,
) -> str:
    frame = Frame(*site)

    def ll(xy: Sequence[float]) -> list[float]:
        lat, lon = frame.latlon(np.asarray([xy], dtype=float))[0]
        return [float(lon), float(lat)]

    def ring(coords: object) -> list[list[float]]:
        pts = [ll(p) for p in np.asarray(coords)]
        pts[-1] = pts[0]
        return pts

    def rings(poly: Polygon) -> list[list[list[float]]]:
        return [ring(poly.exterior.coords)] + [ring(hole.coords) for hole in poly.interiors]

    feats = [
        {
            "type": "Feature",
            "properties": {"role": "start"},
            "geometry": {"type": "Point", "coordinates": [site[1], site[0]]},
        }
    ]
    if finish is not None:
        feats.append(
            {
                "type": "Feature",
                "properties": {"role": "finish"},
                "geometry": {"type": "Point", "coordinates": ll(finish)},
            }
        )
    for i, p in enumerate(checkpoints):
        feats.append(
            {
                "type": "Feature",
                "properties": {"role": "checkpoint", "name": f"C{i + 1}"},
                "geometry": {"type": "Point", "coordinates": ll(p)},
            }
        )
    for i, poly in enumerate(obstacles):
        feats.append(
            {
                "type": "Feature",
                "properties": {"role": "obstacle", "name": f"O{i + 1}"},
                "geometry": {"type": "Polygon", "coordinates": rings(poly)},
            }
        )
    if boundary is not None:
        feats.append(
            {
                "type": "Feature",
                "properties": {"role": "boundary"},
                "geometry": {"type": "Polygon", "coordinates": rings(boundary)},
            }
        )
    doc = {"type": "FeatureCollection", "mission": mission or {}, "features": feats}
    return json.dumps(doc)


def make_field(*args, **kwargs) -> Field:
    return parse_field(field_text(*args, **kwargs))
