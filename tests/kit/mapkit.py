"""Map-test helpers: the bundled scenario 2, reading a page's data back, a synthetic flight, a
hostile page."""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.report.map_html import render_map_html

ROOT = Path(__file__).resolve().parents[2]
SCENARIO2 = ROOT / "missions" / "scenario2.geojson"
MISSED = ("P11", "P41")  # the synthetic flight swerves away from these two


def page_data(html: str) -> dict[str, Any]:
    """The JSON the page embeds, read back as the browser's JSON.parse would."""
    found = re.search(r'<script id="gcs-data" type="application/json">(.*?)</script>', html, re.S)
    assert found, "no data element"
    return json.loads(found.group(1))


def synthetic_track(route: Any, missed: tuple[str, ...]) -> list[Any]:
    """The planned path flown at 5 m/s, 30 m up, swerving 12 m aside at the `missed` visits."""
    from gcs_planner.field.frame import Frame
    from gcs_planner.vehicle.flight_report import TrackPoint

    frame = Frame(route.home_lat, route.home_lon)
    xy = frame.xy(*np.asarray(route.path).T)
    skip = {i for i, v in enumerate(route.visit_at) if v >= 0 and route.visits[v].name in missed}
    for i in skip:
        xy[i] = xy[i] + 12.0
    pts = [xy[0]]
    for a, b in itertools.pairwise(xy):
        n = max(1, int(np.hypot(*(b - a)) / 2.0))
        pts += [a + (b - a) * k / n for k in range(1, n + 1)]
    latlon = frame.latlon(np.asarray(pts))
    return [
        TrackPoint(t_s=k * 0.4, wall_s=k * 0.02, lat=float(la), lon=float(lo), rel_alt_m=30.0, amsl_m=42.0)
        for k, (la, lo) in enumerate(latlon)
    ]


EVIL = "</script><img src=x onerror=alert(1)>"


def tiny_page(name: str) -> str:
    """A one-checkpoint page whose every name is `name`."""
    from gcs_planner.report.map_data import MapData

    data: MapData = {
        "title": name,
        "kind": "plan",
        "origin": [2.8167, 101.5012],
        "start": {"name": name, "lat": 2.8167, "lon": 101.5012},
        "finish": None,
        "boundary": None,
        "obstacles": [
            {"name": name, "polygons": [[[[2.817, 101.502], [2.817, 101.5022], [2.8172, 101.5022]]]]}
        ],
        "margins": [],
        "safety_margin_m": 2.0,
        "fence": [],
        "fence_note": "none",
        "checkpoints": [{"name": name, "lat": 2.8171, "lon": 101.503, "under_obstacle": False}],
        "plans": [
            {
                "id": "p",
                "label": name,
                "route": [{"group": name, "latlon": [[2.8167, 101.5012], [2.8171, 101.503]]}],
                "order": [0],
                "relocations": [],
                "search_radius_m": 18.0,
                "path_length_m": 100.0,
                "coverage_loss_pct": 0.0,
            }
        ],
        "shown_plan": "p",
        "flight": None,
        "pareto": None,
        "basemaps": [],
        "tile_timeout_ms": 1000,
    }
    return render_map_html(data)
