"""What a mission file (`.plan`, `.waypoints`) must hold before anything of it goes to a vehicle.

A file edited by hand or in QGroundControl skips the planner's safety check, and autopilots
accept a great deal: an item at -100 m relative altitude was uploaded, verified and flown into
the ground; NaN altitudes flew; an unknown command number or frame only failed on the vehicle.
So every loaded mission is checked here, before `upload` connects: items present, MAVLink
command numbers and frames the tool knows how to judge, finite altitudes above the ground and
below the planner's own ceiling, finite parameters, and fence polygons that do not cross
themselves (an autopilot's inside test is undefined there, and the leg check would guess).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from gcs_planner.errors import MissionFileError
from gcs_planner.field.frame import Frame
from gcs_planner.field.geojson import ALTITUDE_CEILING_M
from gcs_planner.mission.items import (
    CMD_NAV_LAND,
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    FRAME_MISSION,
    FencePolygon,
    Mission,
    MissionItem,
)

AMSL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_GLOBAL_INT})  # altitude above mean sea level
RELATIVE_FRAMES = frozenset({3, 6})  # above home
TERRAIN_FRAMES = frozenset({10, 11})  # above the terrain below
FRAMES = AMSL_FRAMES | RELATIVE_FRAMES | TERRAIN_FRAMES | {FRAME_MISSION}
FLOAT32_MAX = float(np.finfo(np.float32).max)
INT32 = 2**31
# NAV commands that fly to a position at an altitude (MAV_CMD 16-31, 82-85, 94); RTL and the
# like carry none, whatever frame a ground station gives them (Mission Planner writes RTL in 3)
POSITIONAL_NAV = frozenset({16, 17, 18, 19, 21, 22, 30, 31, 82, 84, 85, 94})
# of those, the ones whose altitude is the ground itself (a landing), not a height to fly at
GROUND_LEVEL_COMMANDS = frozenset({CMD_NAV_LAND, 85, 94})


@lru_cache(maxsize=1)
def known_commands() -> frozenset[int]:
    """MAV_CMD values of the ArduPilot dialect (which includes the common set PX4 uses)."""
    from pymavlink.dialects.v20 import ardupilotmega

    cmds = ardupilotmega.enums["MAV_CMD"]
    return frozenset(k for k, entry in cmds.items() if not entry.name.endswith("_ENUM_END"))


def mission_problems(mission: Mission) -> list[str]:
    """One line per problem, in item order; empty when the mission may be sent."""
    problems: list[str] = []
    flight = mission.flight_items
    if not flight:
        problems.append("it has no mission items")
    if not math.isfinite(mission.home_amsl_m):
        problems.append(f"the planned home altitude {mission.home_amsl_m} is not a finite number")
    if not (math.isfinite(mission.cruise_speed_m_s) and mission.cruise_speed_m_s >= 0):
        problems.append(f"the cruise speed {mission.cruise_speed_m_s} is not a finite number >= 0")
    home_slot = mission.items[0] if mission.dialect == "ardupilot" and mission.items else None
    for item in mission.items:
        if item is home_slot:
            continue
        problems.extend(_item_problems(item, mission.home_amsl_m))
    problems.extend(_fence_problems(mission))
    return problems


def check_mission(mission: Mission, name: str) -> Mission:
    """The mission unchanged, or MissionFileError naming the file and its first problem."""
    problems = mission_problems(mission)
    if problems:
        more = f" (+{len(problems) - 1} more)" if len(problems) > 1 else ""
        raise MissionFileError(f"{name}: {problems[0]}{more}; nothing was uploaded")
    return mission


def _item_problems(item: MissionItem, home_amsl_m: float) -> list[str]:
    where = f"item {item.seq}"
    if not 0 <= item.command <= 65535:
        return [f"{where}: command {_num(item.command)} is outside MAVLink's 0..65535"]
    if item.command not in known_commands():
        return [f"{where}: command {item.command} is not a MAVLink command"]
    if item.frame not in FRAMES:
        return [
            f"{where}: frame {_num(item.frame)} is not one of {sorted(FRAMES)} "
            "(global, relative to home, above terrain, no position)"
        ]
    out = []
    for k, p in enumerate(item.params, start=1):
        if math.isinf(p):
            out.append(f"{where}: param {k} is infinite")
    if item.frame == FRAME_MISSION:
        for axis, v in (("x", item.x), ("y", item.y)):
            if not -INT32 <= v < INT32:
                out.append(f"{where}: {axis} {v:g} does not fit MISSION_ITEM_INT's int32")
        return out
    z = item.z
    if not math.isfinite(z):
        out.append(f"{where}: altitude {z} is not a finite number")
        return out
    if item.command not in POSITIONAL_NAV:
        return out
    height = z - home_amsl_m if item.frame in AMSL_FRAMES else z
    what = "above home" if item.frame not in TERRAIN_FRAMES else "above the terrain"
    ground_ok = item.command in GROUND_LEVEL_COMMANDS
    if height < 0 or (height == 0 and not ground_ok):
        out.append(f"{where}: altitude {height:g} m {what}: at or below the ground")
    elif height > ALTITUDE_CEILING_M:
        out.append(f"{where}: altitude {height:g} m {what} is above the {ALTITUDE_CEILING_M:g} m ceiling")
    return out


def _fence_problems(mission: Mission) -> list[str]:
    if not mission.fence:
        return []
    frame = Frame(mission.home_lat, mission.home_lon, 0.0)
    out = []
    polygons = [z for z in mission.fence if isinstance(z, FencePolygon)]  # circles: radius checked at load
    for k, fence in enumerate(polygons, start=1):
        kind = "inclusion fence" if fence.inclusion else "exclusion zone"
        ll = np.asarray(fence.vertices, dtype=float)
        poly = Polygon(frame.xy(ll[:, 0], ll[:, 1]))
        if poly.area < 1e-6:
            out.append(f"geoFence polygon {k} ({kind}) has zero area")
        elif not poly.is_valid:
            out.append(
                f"geoFence polygon {k} ({kind}) crosses itself ({_where(explain_validity(poly), frame)})"
            )
    return out


def _where(reason: str, frame: Frame) -> str:
    if "[" in reason and reason.endswith("]"):
        kind, _, xy = reason[:-1].partition("[")
        try:
            lat, lon = frame.latlon(np.array([[float(v) for v in xy.split()]]))[0]
        except ValueError:
            return reason.lower()
        return f"{kind.strip().lower()} at lat {lat:.7f}, lon {lon:.7f}"
    return reason.lower()


def _num(v: float) -> str:
    text = f"{v}"
    return text if len(text) <= 20 else f"a {len(text)}-digit number"
