"""The small walled field the sortie, resume and fleet tests share: nine checkpoints, a wall
between home and the east half (every leg out there and back must go round it), and the planner
options that keep those tests quick and seeded."""

from __future__ import annotations

import numpy as np
from fieldkit import field_text, rect
from shapely.geometry import LineString

from gcs_planner.field.frame import Frame
from gcs_planner.mission.items import CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_WAYPOINT

FAST = ["--time-limit-s", "2", "--seed", "1"]
WALL = rect(60, -40, 70, 160)
POINTS = [(20, 30), (30, 90), (10, 140), (120, 10), (150, 60), (180, 120), (140, 170), (200, 20), (220, 90)]
FIELD = field_text(
    POINTS, [WALL], boundary=rect(-40, -60, 260, 220), mission={"speed_m_s": 5, "altitude_m": 20}
)


def flown_line(mission, frame: Frame) -> LineString:
    """What the vehicle flies: up at home, every waypoint, RTL straight back home."""
    pts = [(mission.home_lat, mission.home_lon)]
    for it in mission.flight_items:
        if it.command == CMD_NAV_WAYPOINT:
            pts.append((it.x, it.y))
        elif it.command == CMD_NAV_RETURN_TO_LAUNCH:
            pts.append((mission.home_lat, mission.home_lon))
    ll = np.array(pts)
    return LineString(frame.xy(ll[:, 0], ll[:, 1]))
