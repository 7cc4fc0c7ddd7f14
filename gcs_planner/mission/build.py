"""GeoRoute -> Mission: the MAVLink items each autopilot expects, in upload order.

PX4 (as MAVSDK's mission_raw and QGC upload it): seq 0 is the first real item, NAV_TAKEOFF.
  Waypoint yaw (param4) is NaN = "autopilot decides heading".
ArduPilot: seq 0 is the home slot (NAV_WAYPOINT, frame GLOBAL 0, params 0, AMSL altitude), which
  ArduPilot overwrites with its real home; QGC (MissionSettingsItem) and Mission Planner send it
  the same way. NAV_TAKEOFF is at seq 1 with params 1-3 = 0 and param4 (yaw) NaN, as QGC writes
  it. No NaN anywhere else: ArduPilot answers MAV_MISSION_INVALID_PARAM1.. for NaN in params 1-3
  of nav items, so waypoint yaw is 0 there.
Then (both): DO_CHANGE_SPEED (type 1 ground speed, speed, throttle -1), an optional gimbal pitch,
fly-through waypoints at corners (hold 0), a stop waypoint (hold_s) and optional photo at every
checkpoint, and the end action. Positional items use frame GLOBAL_RELATIVE_ALT (3) as QGC writes
them; commands without a position use frame MISSION (2).
The boundary is the inclusion fence; each obstacle an exclusion zone, coarsened conservatively
(see `fence`) so the whole fence fits a vehicle's store.
"""

from __future__ import annotations

import math
from typing import Any

from gcs_planner.mission.fence import fit_fence
from gcs_planner.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_DO_DIGICAM_CONTROL,
    CMD_DO_GIMBAL_MANAGER_PITCHYAW,
    CMD_DO_MOUNT_CONTROL,
    CMD_IMAGE_START_CAPTURE,
    CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    CMD_NAV_FENCE_CIRCLE_INCLUSION,
    CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    CMD_NAV_LAND,
    CMD_NAV_LOITER_UNLIM,
    CMD_NAV_RALLY_POINT,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    DEFAULT_ACCEPTANCE_M,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_RALLY,
    Dialect,
    FenceCircle,
    FencePolygon,
    FenceZone,
    Mission,
    MissionItem,
    MissionOptions,
    deg_to_e7,
)
from gcs_planner.plan.georoute import GeoRoute

NAN = math.nan
MAV_MOUNT_MODE_MAVLINK_TARGETING = 2


def build_mission(route: GeoRoute, options: MissionOptions, autopilot: Dialect) -> Mission:
    """The mission for `autopilot`; items are numbered and the first is marked current."""
    if autopilot not in ("px4", "ardupilot"):
        raise ValueError(f"autopilot must be px4 or ardupilot, got {autopilot!r}")
    _check_route(route)
    ardu = autopilot == "ardupilot"
    yaw = 0.0 if ardu else NAN
    alt = route.altitude_m
    hold = waypoint_hold_s(options, autopilot)
    # ArduCopter stores no acceptance radius (it uses WPNAV_RADIUS): write what it keeps, 0
    accept = 0.0 if ardu else (options.acceptance_radius_m or DEFAULT_ACCEPTANCE_M)
    home = (route.home_lat, route.home_lon)
    raw: list[dict[str, float | int]] = []

    def nav(command: int, lat: float, lon: float, z: float, p1=0.0, p2=0.0, p3=0.0, p4=0.0) -> None:
        raw.append(dict(frame=FRAME_GLOBAL_RELATIVE_ALT, command=command, x=lat, y=lon, z=z,
                        param1=p1, param2=p2, param3=p3, param4=p4))  # fmt: skip

    def do(command: int, p1=0.0, p2=0.0, p3=0.0, p4=0.0, x=0.0, y=0.0, z=0.0) -> None:
        raw.append(dict(frame=FRAME_MISSION, command=command, x=x, y=y, z=z,
                        param1=p1, param2=p2, param3=p3, param4=p4))  # fmt: skip

    if ardu:
        raw.append(dict(frame=FRAME_GLOBAL, command=CMD_NAV_WAYPOINT, x=home[0], y=home[1],
                        z=route.home_amsl_m))  # fmt: skip
    # Takeoff straight up at home: lat/lon must be real (int32 cannot hold "NaN = here").
    nav(CMD_NAV_TAKEOFF, home[0], home[1], alt, 0.0, 0.0, 0.0, NAN)
    do(CMD_DO_CHANGE_SPEED, 1.0, route.speed_m_s, -1.0, 0.0)
    if options.gimbal_pitch_deg is not None:
        if ardu:
            do(CMD_DO_MOUNT_CONTROL, options.gimbal_pitch_deg, z=MAV_MOUNT_MODE_MAVLINK_TARGETING)
        else:
            do(CMD_DO_GIMBAL_MANAGER_PITCHYAW, options.gimbal_pitch_deg, 0.0, NAN, NAN)

    last = len(route.path) - 1
    finish_at_home = _same_point(route.path[last], home)
    # auto: an open path lands at its finish; RTL from there would fly straight home, off the checked route
    end = options.end if options.end != "auto" else ("rtl" if finish_at_home else "land")
    for i, (lat, lon) in enumerate(route.path):
        visit = route.visit_at[i] >= 0
        if i == 0 and not visit and _same_point((lat, lon), home):
            continue  # the takeoff already stands here
        # RTL flies straight home, so the finish needs no waypoint of its own when it is home.
        end_skips = end == "loiter" or (end == "rtl" and finish_at_home)
        if i == last and not visit and end_skips:
            continue
        if visit:
            v = route.visits[route.visit_at[i]]  # the photo point itself, not a rounded copy
            nav(CMD_NAV_WAYPOINT, v.lat, v.lon, alt, hold, accept, 0.0, yaw)
            if options.camera == "photo":
                if ardu:
                    do(CMD_DO_DIGICAM_CONTROL, x=1.0)  # param5 shoot = 1
                else:
                    do(CMD_IMAGE_START_CAPTURE, 0.0, 0.0, 1.0, 0.0)  # all cameras, 1 image
        else:
            nav(CMD_NAV_WAYPOINT, lat, lon, alt, 0.0, accept, 0.0, yaw)

    finish = route.path[last]
    if end == "rtl":
        do(CMD_NAV_RETURN_TO_LAUNCH)
    elif end == "land":
        nav(CMD_NAV_LAND, finish[0], finish[1], 0.0, 0.0, 0.0, 0.0, yaw)
    else:
        nav(CMD_NAV_LOITER_UNLIM, finish[0], finish[1], alt, 0.0, 0.0, 0.0, yaw)

    items = tuple(
        MissionItem(seq=seq, current=1 if seq == 0 else 0, autocontinue=1, **fields)  # type: ignore[arg-type]
        for seq, fields in enumerate(raw)
    )
    fence: tuple[FenceZone, ...] = ()
    omitted: tuple[str, ...] = ()
    if options.fence:
        plan = fit_fence(
            route.boundary, route.obstacles, route.obstacle_names, route.path,
            (route.home_lat, route.home_lon), autopilot,
        )  # fmt: skip
        fence, omitted = plan.zones, plan.omitted
        for zone in fence:
            if isinstance(zone, FencePolygon) and len(zone.vertices) < 3:
                raise ValueError("a fence polygon needs at least 3 distinct vertices")
    return Mission(
        items=items,
        dialect=autopilot,
        home_lat=route.home_lat,
        home_lon=route.home_lon,
        home_amsl_m=route.home_amsl_m,
        cruise_speed_m_s=route.speed_m_s,
        fence=fence,
        fence_omitted=omitted,
    )


def waypoint_hold_s(options: MissionOptions, autopilot: Dialect) -> float:
    """The hold each checkpoint gets: ArduCopter keeps whole seconds, so a fraction is rounded up
    (a photo stop is never shorter than asked for)."""
    return float(math.ceil(options.hold_s)) if autopilot == "ardupilot" else options.hold_s


def dialect_notes(options: MissionOptions, autopilot: Dialect) -> list[str]:
    """What the autopilot will do differently from the options, for a warning line each."""
    notes = []
    if autopilot == "ardupilot":
        hold = waypoint_hold_s(options, autopilot)
        if hold != options.hold_s:
            notes.append(
                f"--hold-s {options.hold_s:g}: ArduCopter holds whole seconds, so each stop is {hold:g} s"
            )
        if options.acceptance_radius_m is not None:
            notes.append(
                f"--acceptance-radius-m {options.acceptance_radius_m:g}: ArduCopter ignores a waypoint's "
                "acceptance radius (its WPNAV_RADIUS parameter decides); 'reached' is judged against that"
            )
    return notes


def mission_notes(mission: Mission, options: MissionOptions) -> list[str]:
    """Warning lines: what the autopilot does differently from the options, and obstacles a full
    fence store could not hold."""
    notes = dialect_notes(options, mission.dialect)
    omitted = mission.fence_omitted
    if omitted:
        shown = ", ".join(omitted[:8]) + (f" and {len(omitted) - 8} more" if len(omitted) > 8 else "")
        notes.append(
            f"the {mission.dialect} fence store is full: {len(omitted)} obstacle(s) are not in the "
            f"geofence ({shown}); the route avoids them all the same"
        )
    return notes


def mission_items_fence(mission: Mission) -> tuple[MissionItem, ...]:
    """FENCE-type items for upload: one per vertex, param1 = the polygon's vertex count.

    current/autocontinue as MAVSDK's .plan importer sets them (first current, autocontinue 0).
    """
    items: list[dict[str, Any]] = []
    for zone in mission.fence:
        if isinstance(zone, FenceCircle):
            continue
        command = CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
        if not zone.inclusion:
            command = CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
        for lat, lon in zone.vertices:
            items.append(
                dict(frame=FRAME_GLOBAL, command=command, param1=float(len(zone.vertices)), x=lat, y=lon)
            )
    for zone in mission.fence:  # circles after the polygons, as MAVSDK's .plan importer orders them
        if isinstance(zone, FenceCircle):
            command = CMD_NAV_FENCE_CIRCLE_INCLUSION if zone.inclusion else CMD_NAV_FENCE_CIRCLE_EXCLUSION
            items.append(
                dict(frame=FRAME_GLOBAL, command=command, param1=zone.radius_m, x=zone.lat, y=zone.lon)
            )
    return tuple(
        MissionItem(seq=seq, current=int(seq == 0), autocontinue=0, mission_type=MISSION_TYPE_FENCE, **f)
        for seq, f in enumerate(items)
    )


def mission_items_rally(mission: Mission) -> tuple[MissionItem, ...]:
    """RALLY-type items for upload (relative altitude, like MAVSDK's .plan importer)."""
    return tuple(
        MissionItem(
            seq=seq,
            frame=FRAME_GLOBAL_RELATIVE_ALT,
            command=CMD_NAV_RALLY_POINT,
            current=int(seq == 0),
            autocontinue=0,
            x=p.lat,
            y=p.lon,
            z=p.alt_m,
            mission_type=MISSION_TYPE_RALLY,
        )
        for seq, p in enumerate(mission.rally)
    )


def _same_point(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return deg_to_e7(a[0]) == deg_to_e7(b[0]) and deg_to_e7(a[1]) == deg_to_e7(b[1])


def _check_route(route: GeoRoute) -> None:
    """A malformed GeoRoute is a planner bug, not a user error: fail loudly."""
    if not route.path:
        raise ValueError("GeoRoute.path is empty")
    if len(route.visit_at) != len(route.path):
        raise ValueError("GeoRoute.visit_at must have one entry per path vertex")
    if any(not -1 <= v < len(route.visits) for v in route.visit_at):
        raise ValueError("GeoRoute.visit_at refers to a visit that does not exist")
    if not (math.isfinite(route.altitude_m) and route.altitude_m > 0):
        raise ValueError(f"GeoRoute.altitude_m must be > 0, got {route.altitude_m}")
    if not (math.isfinite(route.speed_m_s) and route.speed_m_s > 0):
        raise ValueError(f"GeoRoute.speed_m_s must be > 0, got {route.speed_m_s}")
    for i, v in enumerate(route.visit_at):
        if v >= 0:
            visit = route.visits[v]
            if abs(visit.lat - route.path[i][0]) > 1e-6 or abs(visit.lon - route.path[i][1]) > 1e-6:
                raise ValueError(f"GeoRoute.path[{i}] is not at visit {visit.name!r}")
    points = [*route.path, (route.home_lat, route.home_lon)]
    if any(not (-90 <= lat <= 90 and -180 <= lon <= 180) for lat, lon in points):
        raise ValueError("GeoRoute has a lat/lon outside the valid range")
