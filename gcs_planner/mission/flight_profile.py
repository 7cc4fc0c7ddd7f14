"""A mission's items as the flight-time model reads them: the climb, the waypoints, the end."""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.field.frame import Frame
from gcs_planner.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_NAV_LAND,
    CMD_NAV_LOITER_UNLIM,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    Mission,
)
from gcs_planner.plan.flight_time import EndAction, FlightProfile, VehicleLimits, Waypoint


def flight_profile(mission: Mission, limits: VehicleLimits) -> FlightProfile:
    """The profile of `mission` (ENU at its home); legs before any DO_CHANGE_SPEED fly at the
    vehicle's own default speed (WPNAV_SPEED / MPC_XY_CRUISE)."""
    frame = Frame(mission.home_lat, mission.home_lon, 0.0)
    default = (
        limits.get("WPNAV_SPEED") / 100.0 if limits.dialect == "ardupilot" else limits.get("MPC_XY_CRUISE")
    )
    speed, takeoff_alt, alt = default, 0.0, 0.0
    wps: list[Waypoint] = []
    end: EndAction = "loiter"
    end_xy = (0.0, 0.0)

    items = mission.flight_items
    # every position in one projection: a mission of a few hundred items made a few hundred
    # PROJ calls, the most of this function's time
    placed = [k for k, it in enumerate(items) if it.command in (CMD_NAV_WAYPOINT, CMD_NAV_LAND)]
    at = dict(zip(placed, range(len(placed)), strict=True))
    enu = frame.xy(np.array([items[k].x for k in placed]), np.array([items[k].y for k in placed]))

    def xy(k: int) -> tuple[float, float]:
        e, n = enu[at[k]]
        return float(e), float(n)

    for k, it in enumerate(items):
        if it.command == CMD_NAV_TAKEOFF:
            takeoff_alt = alt = float(it.z)
        elif it.command == CMD_DO_CHANGE_SPEED and math.isfinite(it.param2) and it.param2 > 0:
            speed = float(it.param2)
        elif it.command == CMD_NAV_WAYPOINT:
            alt = float(it.z)
            hold = float(it.param1) if math.isfinite(it.param1) else 0.0
            accept = float(it.param2) if math.isfinite(it.param2) else 0.0
            wps.append(Waypoint(xy(k), max(hold, 0.0), speed, max(accept, 0.0)))
        elif it.command == CMD_NAV_RETURN_TO_LAUNCH:
            end = "rtl"
            break
        elif it.command == CMD_NAV_LAND:
            end = "land"
            end_xy = xy(k) if (it.x_int or it.y_int) else (wps[-1].xy if wps else (0.0, 0.0))
            break
        elif it.command == CMD_NAV_LOITER_UNLIM:
            break
    return FlightProfile(takeoff_alt, alt, tuple(wps), end, end_xy)
