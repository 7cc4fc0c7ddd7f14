"""A mission file's path against its own geofence, before `upload` sends it.

A field planned here passes the full safety check before it leaves the tool. A `.plan` edited in
QGroundControl does not: a waypoint dragged into an exclusion zone (an obstacle this tool exported,
grown by its margin) or out of the boundary would only be noticed in flight, as a fence breach over
the field. `upload` refuses such a file, naming the leg and the zone. A file without a fence
carries nothing to check against, and `upload` says so.
"""

from __future__ import annotations

import shapely
from shapely.geometry import Polygon

from gcs_planner.mission import Mission
from gcs_planner.mission.fence import zone_ring
from gcs_planner.vehicle.flight_report import ref_from_mission


def fence_problems(mission: Mission) -> list[str]:
    """One line per leg (home, positional items, back home on RTL) that enters an exclusion zone
    or leaves an inclusion polygon; the ENU frame is the mission's home."""
    ref = ref_from_mission(mission)
    xy = ref.xy(ref.path)
    names = ["home"] + [f"item {n.seq}" for n in ref.nav]
    if len(xy) < 2:
        return []
    legs = shapely.linestrings([[xy[k], xy[k + 1]] for k in range(len(xy) - 1)])
    problems: list[str] = []
    for k, fence in enumerate(mission.fence):
        ring = zone_ring(fence)
        if len(ring) < 3:
            continue
        # make_valid keeps every lobe of a ring that crosses itself (buffer(0) keeps one); such a
        # file is refused at load (mission/file_checks.py), this keeps the check sound regardless
        poly = shapely.make_valid(Polygon(ref.xy(list(ring))))
        if fence.inclusion:
            bad = ~shapely.covers(poly, legs)
            what = f"leaves inclusion fence {k + 1}"
        else:
            bad = shapely.intersects(poly, legs) & ~shapely.touches(poly, legs)
            what = f"enters exclusion zone {k + 1}"
        for leg in map(int, bad.nonzero()[0]):
            problems.append(f"the leg from {names[leg]} to {names[leg + 1]} {what}")
    return problems
