"""Missions: the MAVLink item model, building it from a GeoRoute, and the file formats."""

from gcs_planner.mission.build import build_mission, mission_items_fence, mission_items_rally
from gcs_planner.mission.export import export_mission, load_mission_file
from gcs_planner.mission.items import (
    FenceCircle,
    FencePolygon,
    FenceZone,
    Mission,
    MissionItem,
    MissionOptions,
    RallyPoint,
)
from gcs_planner.mission.qgc_plan import read_plan, write_plan
from gcs_planner.mission.waypoints import read_waypoints, write_waypoints

__all__ = [
    "FenceCircle",
    "FencePolygon",
    "FenceZone",
    "Mission",
    "MissionItem",
    "MissionOptions",
    "RallyPoint",
    "build_mission",
    "export_mission",
    "load_mission_file",
    "mission_items_fence",
    "mission_items_rally",
    "read_plan",
    "read_waypoints",
    "write_plan",
    "write_waypoints",
]
