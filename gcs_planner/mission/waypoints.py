"""Mission Planner `.waypoints` (`QGC WPL 110`) writer and reader.

One tab-separated row per item, 12 columns: INDEX, CURRENT WP, COORD FRAME, COMMAND, PARAM1..4,
LAT, LON, ALT, AUTOCONTINUE. Row 0 is always the home (frame 0, AMSL altitude), which is exactly
ArduPilot's seq 0, so an ArduPilot mission is written row for row; a PX4 mission gets the home
row prepended and dropped again on reading. Lat/lon use 8 decimals (items are degE7, so this is
exact); params and altitude the shortest text that reads back to the same float32; NaN is
written "NaN" (.NET, C strtod and Python all parse it). Lines end in "\\n": MAVSDK's importer
(mission_import.cpp, parse_mission_planner_line) rejects a trailing "\\r" in the last column.
The format holds no fence or rally points (Mission Planner keeps them in separate files).

MAVSDK quirk, checked in mission_import.cpp: for an ArduPilot vehicle its importer treats row 0
as an ordinary item and then inserts *another* home copy of it at seq 0, so do not upload a
.waypoints through MAVSDK's importer to ArduPilot; `read_waypoints` gives the right items.
"""

from __future__ import annotations

import math

from gcs_planner.errors import MissionFileError
from gcs_planner.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL,
    FRAME_MISSION,
    Dialect,
    Mission,
    MissionItem,
    f32_text,
)

HEADER = "QGC WPL 110"


def write_waypoints(mission: Mission) -> str:
    """The .waypoints text; row 0 is the home."""
    if mission.dialect == "ardupilot":
        rows = list(mission.items)
    else:
        home = MissionItem(
            seq=0,
            frame=FRAME_GLOBAL,
            command=CMD_NAV_WAYPOINT,
            x=mission.home_lat,
            y=mission.home_lon,
            z=mission.home_amsl_m,
        )
        rows = [home, *mission.items]
    lines = [HEADER]
    for index, item in enumerate(rows):
        if item.frame == FRAME_MISSION:
            lat, lon = f"{item.x_int}", f"{item.y_int}"
        else:
            lat, lon = f"{item.x:.8f}", f"{item.y:.8f}"
        fields = [
            str(index),
            "1" if index == 0 else "0",
            str(item.frame),
            str(item.command),
            *(f32_text(p) for p in item.params),
            lat,
            lon,
            f32_text(item.z),
            str(item.autocontinue),
        ]
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"


def read_waypoints(text: str, dialect: Dialect = "ardupilot") -> Mission:
    """Parse a .waypoints file for `dialect` (the format does not say which autopilot it is for)."""
    if dialect not in ("px4", "ardupilot"):
        raise ValueError(f"dialect must be px4 or ardupilot, got {dialect!r}")
    lines = text.splitlines()
    if not lines or lines[0].strip() != HEADER:
        first = lines[0].strip()[:40] if lines else ""
        raise MissionFileError(f"not a .waypoints file: first line is {first!r}, expected {HEADER!r}")
    rows: list[MissionItem] = []
    for line_no, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        rows.append(_read_row(line, line_no, len(rows)))
    if not rows:
        raise MissionFileError(".waypoints file has no home row (row 0)")
    home = rows[0]
    if home.command not in (0, CMD_NAV_WAYPOINT):  # Mission Planner may write command 0 for home
        raise MissionFileError(f".waypoints row 0 must be the home waypoint, found command {home.command}")
    home = MissionItem(seq=0, frame=FRAME_GLOBAL, command=CMD_NAV_WAYPOINT, x=home.x, y=home.y, z=home.z)
    items = [home, *rows[1:]] if dialect == "ardupilot" else rows[1:]
    items = [
        MissionItem(
            seq=seq,
            frame=it.frame,
            command=it.command,
            current=1 if seq == 0 else 0,
            autocontinue=it.autocontinue,
            param1=it.param1,
            param2=it.param2,
            param3=it.param3,
            param4=it.param4,
            x=it.x,
            y=it.y,
            z=it.z,
        )
        for seq, it in enumerate(items)
    ]
    speed = next((it.param2 for it in items if it.command == CMD_DO_CHANGE_SPEED), 0.0)
    return Mission(
        items=tuple(items),
        dialect=dialect,
        home_lat=home.x,
        home_lon=home.y,
        home_amsl_m=home.z,
        cruise_speed_m_s=speed,
    )


def _read_row(line: str, line_no: int, index: int) -> MissionItem:
    where = f".waypoints line {line_no}"
    fields = line.rstrip("\r\n").split("\t")
    if len(fields) != 12:
        fields = line.split()
    if len(fields) != 12:
        raise MissionFileError(f"{where}: expected 12 tab-separated columns, found {len(fields)}")
    try:
        seq, current, frame, command = (int(f) for f in fields[:4])
        p1, p2, p3, p4, lat, lon, alt = (float(f) for f in fields[4:11])
        autocontinue = int(fields[11])
    except ValueError:
        raise MissionFileError(f"{where}: a column is not a number") from None
    if seq != index:
        raise MissionFileError(f"{where}: INDEX is {seq}, expected {index}")
    if current not in (0, 1) or autocontinue not in (0, 1) or frame < 0 or command < 0:
        raise MissionFileError(f"{where}: CURRENT WP/AUTOCONTINUE must be 0 or 1, frame/command >= 0")
    if frame != FRAME_MISSION and not (
        math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180
    ):
        raise MissionFileError(f"{where}: invalid lat/lon ({fields[8]}, {fields[9]})")
    return MissionItem(
        seq=seq,
        frame=frame,
        command=command,
        current=current,
        autocontinue=autocontinue,
        param1=p1,
        param2=p2,
        param3=p3,
        param4=p4,
        x=lat,
        y=lon,
        z=alt,
    )
