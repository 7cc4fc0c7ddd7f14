"""QGroundControl `.plan` (JSON) writer and reader.

Format facts (QGC MissionController/SimpleMissionItem/MissionItem/GeoFenceController/
QGCFencePolygon/RallyPointController; MAVSDK mission_raw/mission_import.cpp):
- top level `fileType "Plan"`, `version 1`; MAVSDK needs `mission` (version 2), `geoFence`
  (version 2) and `rallyPoints` (version 2) all present, or the import fails.
- `items` never hold the home: QGC keeps it in `plannedHomePosition [lat, lon, AMSL]` and, for
  ArduPilot, inserts it as seq 0 on upload; MAVSDK's importer does the same (NAV_WAYPOINT, frame
  GLOBAL_INT 5, AMSL alt) when the vehicle is ArduPilot. So both dialects list the same items
  here and the ArduPilot home slot is re-created from `plannedHomePosition` on reading.
- SimpleItem: `command`, `frame`, `params` (exactly 7: p1-4, lat, lon, alt), `autoContinue`
  (bool), `doJumpId` (QGC writes the item's sequence number, home being 0, so 1..N; only DO_JUMP
  uses it). NaN params are JSON null (Qt writes non-finite doubles as null; QGC and MAVSDK read
  null as NaN). `Altitude`/`AltitudeMode` (1 = relative)/`AMSLAltAboveTerrain` are editor-only.
- geoFence polygons `{"version": 1, "inclusion": bool, "polygon": [[lat, lon], ...]}`;
  rally points `[lat, lon, alt]`. A vertex or circle centre is exactly two numbers: QGC's
  JsonHelper::loadGeoCoordinate (altitude not required) refuses any other count.
"""

from __future__ import annotations

import json
import math
from typing import Any

from gcs_planner.errors import MissionFileError, brief
from gcs_planner.mission.items import (
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    Dialect,
    FenceCircle,
    FencePolygon,
    FenceZone,
    Mission,
    MissionItem,
    RallyPoint,
    f32_text,
)

FIRMWARE_PX4 = 12  # MAV_AUTOPILOT_PX4
FIRMWARE_ARDUPILOT = 3  # MAV_AUTOPILOT_ARDUPILOTMEGA
VEHICLE_QUADROTOR = 2  # MAV_TYPE_QUADROTOR
ALTITUDE_MODE_RELATIVE = 1  # QGroundControlQmlGlobal::AltitudeModeRelative
_FIRMWARE = {"px4": FIRMWARE_PX4, "ardupilot": FIRMWARE_ARDUPILOT}
_DIALECT = {v: k for k, v in _FIRMWARE.items()}


def write_plan(mission: Mission) -> str:
    """The .plan text for `mission` (home slot dropped for ArduPilot, see module doc)."""
    flight = mission.flight_items
    if mission.dialect == "ardupilot" and (not mission.items or mission.items[0].command != CMD_NAV_WAYPOINT):
        raise ValueError("an ArduPilot mission must start with the home item")
    doc = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "gcs-planner",
        "mission": {
            "version": 2,
            "firmwareType": _FIRMWARE[mission.dialect],
            "vehicleType": VEHICLE_QUADROTOR,
            "cruiseSpeed": _num(mission.cruise_speed_m_s),
            "hoverSpeed": _num(mission.cruise_speed_m_s),
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "plannedHomePosition": [mission.home_lat, mission.home_lon, _num(mission.home_amsl_m)],
            "items": [_item_json(item, jump_id) for jump_id, item in enumerate(flight, start=1)],
        },
        "geoFence": {
            "version": 2,
            "polygons": [
                {"version": 1, "inclusion": p.inclusion, "polygon": [[lat, lon] for lat, lon in p.vertices]}
                for p in mission.fence
                if isinstance(p, FencePolygon)
            ],
            "circles": [
                {
                    "version": 1,
                    "inclusion": c.inclusion,
                    "circle": {"center": [c.lat, c.lon], "radius": _num(c.radius_m)},
                }
                for c in mission.fence
                if isinstance(c, FenceCircle)
            ],
        },
        "rallyPoints": {"version": 2, "points": [[p.lat, p.lon, _num(p.alt_m)] for p in mission.rally]},
    }
    return json.dumps(doc, indent=4, allow_nan=False) + "\n"


def _num(value: float) -> float | int | None:
    """A float32 value as the shortest JSON number that reads back to it; NaN -> null."""
    if math.isnan(value):
        return None
    number = float(f32_text(value))
    return int(number) if number.is_integer() and abs(number) < 2**53 else number


def _item_json(item: MissionItem, jump_id: int) -> dict[str, Any]:
    if item.frame == FRAME_MISSION:
        x: float | int = item.x_int
        y: float | int = item.y_int
    else:
        x, y = item.x, item.y
    out: dict[str, Any] = {
        "type": "SimpleItem",
        "command": item.command,
        "frame": item.frame,
        "params": [*(_num(p) for p in item.params), x, y, _num(item.z)],
        "autoContinue": bool(item.autocontinue),
        "doJumpId": jump_id,
    }
    if item.frame == FRAME_GLOBAL_RELATIVE_ALT:
        out["AltitudeMode"] = ALTITUDE_MODE_RELATIVE
        out["Altitude"] = _num(item.z)
        out["AMSLAltAboveTerrain"] = None
    return out


def read_plan(text: str) -> Mission:
    """Parse a .plan; every problem becomes a one-line MissionFileError."""
    try:
        # a 400-digit number reads as the float it overflows to (then refused), not a Python int
        doc = json.loads(text, parse_int=lambda d: int(d) if len(d) <= 18 else float(d))
    except json.JSONDecodeError as exc:
        raise MissionFileError(f"not a .plan file: invalid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise MissionFileError("not a .plan file: the JSON is nested too deeply") from None
    except ValueError as exc:
        raise MissionFileError(f"not a .plan file: {exc}") from None
    if not isinstance(doc, dict):
        raise MissionFileError("not a .plan file: the top level must be a JSON object")
    if doc.get("fileType") != "Plan":
        raise MissionFileError(f'not a .plan file: fileType is {brief(doc.get("fileType"))}, expected "Plan"')
    _version(doc, "version", 1, ".plan")
    for section in ("mission", "geoFence", "rallyPoints"):
        if not isinstance(doc.get(section), dict):
            raise MissionFileError(f".plan has no {section!r} section")
    mission = doc["mission"]
    _version(mission, "version", 2, "mission")
    firmware = mission.get("firmwareType")
    if not isinstance(firmware, int) or firmware not in _DIALECT:
        raise MissionFileError(
            f"mission firmwareType {brief(firmware)} is not supported (12 PX4, 3 ArduPilot)"
        )
    dialect: Dialect = _DIALECT[firmware]  # type: ignore[assignment]
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3 and all(_is_number(v) for v in home)):
        raise MissionFileError("mission plannedHomePosition must be [lat, lon, alt]")
    _check_lat_lon(home[0], home[1], "plannedHomePosition")
    speed = mission.get("hoverSpeed", mission.get("cruiseSpeed", 0.0))
    if not _is_number(speed):
        raise MissionFileError("mission hoverSpeed/cruiseSpeed must be a number")
    raw_items = mission.get("items")
    if not isinstance(raw_items, list):
        raise MissionFileError("mission items must be a list")

    items: list[MissionItem] = []
    if dialect == "ardupilot":
        items.append(
            MissionItem(seq=0, frame=FRAME_GLOBAL, command=CMD_NAV_WAYPOINT, x=home[0], y=home[1], z=home[2])
        )
    for n, raw in enumerate(raw_items, start=1):
        items.append(_read_item(raw, n, len(items)))
    if items:
        items[0] = _with(items[0], current=1)
    return Mission(
        items=tuple(items),
        dialect=dialect,
        home_lat=home[0],
        home_lon=home[1],
        home_amsl_m=home[2],
        cruise_speed_m_s=speed,
        fence=_read_fence(doc["geoFence"]),
        rally=_read_rally(doc["rallyPoints"]),
    )


def _read_item(raw: Any, n: int, seq: int) -> MissionItem:
    where = f"mission item {n}"
    if not isinstance(raw, dict):
        raise MissionFileError(f"{where} must be a JSON object")
    kind = raw.get("type")
    if kind == "ComplexItem":
        sub = brief(raw.get("complexItemType", "?"))
        raise MissionFileError(
            f"{where} is a ComplexItem ({sub}); survey/complex items are not supported, "
            "only SimpleItem waypoints"
        )
    if kind != "SimpleItem":
        raise MissionFileError(f"{where} has type {brief(kind)}; only SimpleItem is supported")
    for key in ("command", "frame"):
        if not isinstance(raw.get(key), int) or isinstance(raw.get(key), bool) or raw[key] < 0:
            raise MissionFileError(f"{where} {key} must be a non-negative integer")
    if not isinstance(raw.get("autoContinue"), bool):
        raise MissionFileError(f"{where} autoContinue must be true or false")
    params = raw.get("params")
    if not isinstance(params, list) or len(params) != 7:
        count = len(params) if isinstance(params, list) else "no"
        raise MissionFileError(f"{where} params must be a list of 7 values, found {count}")
    if any(p is not None and not _is_number(p) for p in params):
        raise MissionFileError(f"{where} params must be numbers or null")
    values = [math.nan if p is None else float(p) for p in params]
    frame = raw["frame"]
    x, y = values[4], values[5]
    if frame != FRAME_MISSION:
        _check_lat_lon(x, y, where)
    elif not (math.isfinite(x) and math.isfinite(y)):
        x, y = 0.0, 0.0  # MISSION_ITEM_INT has no NaN for x/y; MAVSDK sends 0
    return MissionItem(
        seq=seq,
        frame=frame,
        command=raw["command"],
        autocontinue=1 if raw["autoContinue"] else 0,
        param1=values[0],
        param2=values[1],
        param3=values[2],
        param4=values[3],
        x=x,
        y=y,
        z=values[6],
    )


def _read_fence(fence: dict[str, Any]) -> tuple[FenceZone, ...]:
    _version(fence, "version", 2, "geoFence")
    polygons = fence.get("polygons", [])
    if not isinstance(polygons, list):
        raise MissionFileError("geoFence polygons must be a list")
    out = []
    for n, polygon in enumerate(polygons, start=1):
        where = f"geoFence polygon {n}"
        if not isinstance(polygon, dict) or not isinstance(polygon.get("polygon"), list):
            raise MissionFileError(f"{where} must be an object with a 'polygon' list")
        inclusion = polygon.get("inclusion", True)  # MAVSDK: missing inclusion means inclusion
        if not isinstance(inclusion, bool):
            raise MissionFileError(f"{where} inclusion must be true or false")
        ring = []
        for point in polygon["polygon"]:
            if not (isinstance(point, list) and len(point) == 2 and all(_is_number(v) for v in point)):
                raise MissionFileError(f"{where} vertices must be [lat, lon]")
            _check_lat_lon(point[0], point[1], where)
            ring.append((float(point[0]), float(point[1])))
        result = FencePolygon(inclusion, tuple(ring))
        if len(result.vertices) < 3:
            raise MissionFileError(f"{where} needs at least 3 vertices")
        out.append(result)
    return tuple(out) + _read_circles(fence.get("circles", []))


def _read_circles(circles: Any) -> tuple[FenceZone, ...]:
    """QGroundControl's `{"circle": {"center": [lat, lon], "radius": m}, "inclusion": bool}`."""
    if not isinstance(circles, list):
        raise MissionFileError("geoFence circles must be a list")
    out: list[FenceZone] = []
    for n, c in enumerate(circles, start=1):
        where = f"geoFence circle {n}"
        body = c.get("circle") if isinstance(c, dict) else None
        centre = body.get("center") if isinstance(body, dict) else None
        radius = body.get("radius") if isinstance(body, dict) else None
        if not (isinstance(centre, list) and len(centre) == 2 and all(_is_number(v) for v in centre)):
            raise MissionFileError(f"{where} needs a center [lat, lon]")
        if not (_is_number(radius) and math.isfinite(float(radius)) and float(radius) > 0):  # type: ignore[arg-type]
            raise MissionFileError(f"{where} radius must be a positive number of metres, got {radius!r}")
        inclusion = c.get("inclusion", True)
        if not isinstance(inclusion, bool):
            raise MissionFileError(f"{where} inclusion must be true or false")
        _check_lat_lon(centre[0], centre[1], where)
        out.append(FenceCircle(inclusion, float(centre[0]), float(centre[1]), float(radius)))  # type: ignore[arg-type]
    return tuple(out)


def _read_rally(rally: dict[str, Any]) -> tuple[RallyPoint, ...]:
    _version(rally, "version", 2, "rallyPoints")
    points = rally.get("points", [])
    if not isinstance(points, list):
        raise MissionFileError("rallyPoints points must be a list")
    out = []
    for n, point in enumerate(points, start=1):
        if not (isinstance(point, list) and len(point) == 3 and all(_is_number(v) for v in point)):
            raise MissionFileError(f"rally point {n} must be [lat, lon, alt]")
        _check_lat_lon(point[0], point[1], f"rally point {n}")
        out.append(RallyPoint(point[0], point[1], point[2]))
    return tuple(out)


def _version(obj: dict[str, Any], key: str, expected: int, what: str) -> None:
    found = obj.get(key)
    if found != expected or isinstance(found, bool):
        raise MissionFileError(f"{what} version {brief(found)} is not supported (expected {expected})")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _check_lat_lon(lat: float, lon: float, where: str) -> None:
    if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
        raise MissionFileError(f"{where} has an invalid lat/lon ({lat}, {lon})")


def _with(item: MissionItem, **changes: Any) -> MissionItem:
    from dataclasses import replace

    return replace(item, **changes)
