"""The flight record in DIR: mission.plan + upload.json (+ map.html) before anything flies, flight
files (and map.html again, with the track) after.

upload.json is written first with verification "pending" and rewritten with the result, so a
crash, a refused upload or a Ctrl-C still leaves a record of what the tool meant to send and to
whom. Every file is replaced atomically (write_atomic): never half a record.
"""

from __future__ import annotations

import datetime as dt
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcs_planner.mission import Mission, write_plan
from gcs_planner.mission.export import write_atomic
from gcs_planner.vehicle.flight_report import TrackPoint

TRACK_POINT_EVERY_S = 1.0  # vehicle seconds between Point features (the LineString has every sample)

# map.html of the record: (mission as uploaded, flown track, flight report) -> page. The CLI passes
# report/'s renderer in, so this stage does not import the one above it.
MapPage = Callable[[Mission, Sequence[TrackPoint] | None, dict[str, Any] | None], str]


def _now() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


@dataclass
class Recorder:
    directory: Path
    upload: dict[str, Any] = field(default_factory=dict)
    map_page: MapPage | None = None
    mission: Mission | None = None

    def __post_init__(self) -> None:
        self.directory = Path(self.directory)
        self.directory.mkdir(parents=True, exist_ok=True)

    def _write_json(self, name: str, data: dict[str, Any]) -> Path:
        path = self.directory / name
        write_atomic(path, json.dumps(data, indent=2, allow_nan=False, default=str) + "\n")
        return path

    def start(
        self, mission: Mission, *, url: str, autopilot: str, source: str, plan_summary: dict[str, Any] | None
    ) -> None:
        """mission.plan, upload.json (verification pending) and map.html: before the vehicle is touched."""
        page = None if self.map_page is None else self.map_page(mission, None, None)
        write_atomic(self.directory / "mission.plan", write_plan(mission))
        if page is not None:
            write_atomic(self.directory / "map.html", page)
        self.mission = mission
        self.upload = {
            "time": _now(),
            "connection_url": url,
            "autopilot": autopilot,
            "field": source,
            "items": len(mission.items),
            "fence_polygons": len(mission.fence),
            "rally_points": len(mission.rally),
            "planned_home": [mission.home_lat, mission.home_lon, mission.home_amsl_m],
            "plan_summary": plan_summary,
            "verification": {"ok": None, "state": "pending"},
        }
        self._write_json("upload.json", self.upload)

    def update(self, **fields: Any) -> None:
        self.upload.update(fields)
        self.upload["updated"] = _now()
        self._write_json("upload.json", self.upload)

    def flight(self, track: Sequence[TrackPoint], report: dict[str, Any]) -> None:
        self._write_json("flight.geojson", track_geojson(track))
        self._write_json("flight.json", {"time": _now(), **report})
        if self.map_page is not None and self.mission is not None:
            write_atomic(self.directory / "map.html", self.map_page(self.mission, track, report))


def track_geojson(track: Sequence[TrackPoint]) -> dict[str, Any]:
    """LineString of the whole track ([lon, lat, rel alt]) + timed Point samples."""
    coords = [[round(p.lon, 8), round(p.lat, 8), round(p.rel_alt_m, 2)] for p in track]
    features: list[dict[str, Any]] = []
    if len(coords) >= 2:
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": {"kind": "track", "samples": len(coords), "altitude": "relative to home, m"},
            }
        )
    last = -1e9
    for p in track:
        if p.t_s - last < TRACK_POINT_EVERY_S:
            continue
        last = p.t_s
        features.append(
            {
                "type": "Feature",
                "geometry": {
                    "type": "Point",
                    "coordinates": [round(p.lon, 8), round(p.lat, 8), round(p.rel_alt_m, 2)],
                },
                "properties": {
                    "kind": "sample",
                    "t_s": round(p.t_s, 2),
                    "wall_s": round(p.wall_s, 2),
                    "amsl_m": round(p.amsl_m, 2),
                    "ground_speed_m_s": round(p.ground_speed_m_s, 2),
                },
            }
        )
    return {"type": "FeatureCollection", "features": features}
