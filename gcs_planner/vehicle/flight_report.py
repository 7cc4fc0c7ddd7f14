"""Post-flight report computed from the logged track, not from what the autopilot claims.

"Reached" means the track's closest approach to a checkpoint (or its relocation) is within the
acceptance radius: the track is the polyline through the GLOBAL_POSITION_INT samples, so a
sample-rate gap does not hide a pass. Geometry is done in the field's local ENU frame
(`gcs_planner.field.frame.Frame` at home) with shapely; only airborne samples (> 1 m above home) count
for checkpoints and cross-track, every sample counts for obstacles and the boundary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.errors import GEOSException
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from gcs_planner.field.frame import Frame
from gcs_planner.mission.fence import zone_ring
from gcs_planner.mission.flight_profile import flight_profile
from gcs_planner.mission.items import (
    _GLOBAL_FRAMES,
    CMD_NAV_LAND,
    CMD_NAV_LOITER_UNLIM,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    Mission,
    deg_to_e7,
)
from gcs_planner.plan.flight_time import FlightTime, VehicleLimits, estimate
from gcs_planner.plan.georoute import GeoRoute

LatLon = tuple[float, float]
AIRBORNE_M = 1.0  # above home: below this the vehicle is taking off or landing at home
_POSITIONAL = frozenset({CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LAND, CMD_NAV_TAKEOFF})


@dataclass(frozen=True)
class TrackPoint:
    t_s: float  # vehicle time (time_boot_ms / 1000): simulated seconds under a speed-up
    wall_s: float  # monotonic wall seconds since the flight started
    lat: float
    lon: float
    rel_alt_m: float
    amsl_m: float
    ground_speed_m_s: float = 0.0


@dataclass(frozen=True)
class Checkpoint:
    name: str
    lat: float
    lon: float
    seq: int  # mission item that flies it (-1: not found)
    radius_m: float
    relocated: bool = False
    original: LatLon | None = None


@dataclass(frozen=True)
class NavPoint:
    seq: int
    lat: float
    lon: float
    hold_s: float = 0.0


@dataclass(frozen=True)
class FlightRef:
    """What the flight was meant to be: checkpoints, planned path, boundary and raw obstacles."""

    home: tuple[float, float, float]
    checkpoints: tuple[Checkpoint, ...]
    path: tuple[LatLon, ...]  # planned horizontal path, home first, home last when it returns
    nav: tuple[NavPoint, ...]  # positional mission items in order (for remaining distance)
    speed_m_s: float
    altitude_m: float
    boundary: tuple[LatLon, ...] | None = None
    obstacles: tuple[tuple[LatLon, ...], ...] = ()
    obstacle_names: tuple[str, ...] = ()
    returns_home: bool = True
    planned: FlightTime | None = None  # the flight-time model's estimate for this vehicle
    phase_seqs: tuple[int, int] = (-1, -1)  # (first waypoint, end item): where the phases change
    frame: Frame = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", Frame(self.home[0], self.home[1], 0.0))

    def xy(self, latlon: Sequence[LatLon]) -> np.ndarray:
        if not latlon:
            return np.zeros((0, 2))
        arr = np.asarray(latlon, dtype=float)
        return self.frame.xy(arr[:, 0], arr[:, 1])

    @property
    def planned_length_m(self) -> float:
        xy = self.xy(self.path)
        return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0

    @property
    def planned_time_s(self) -> float:
        """Airborne time by the flight-time model (takeoff to landed), vehicle seconds."""
        return self.planned.airborne_s if self.planned is not None else math.nan


def _nav_points(mission: Mission) -> tuple[list[NavPoint], bool]:
    nav, rtl = [], False
    items = mission.flight_items
    for it in items:
        if it.command in _POSITIONAL and it.frame in _GLOBAL_FRAMES and (it.x_int or it.y_int):
            hold = it.param1 if it.command == CMD_NAV_WAYPOINT and math.isfinite(it.param1) else 0.0
            nav.append(NavPoint(it.seq, it.x, it.y, hold))
        elif it.command == CMD_NAV_RETURN_TO_LAUNCH:
            rtl = True
            nav.append(NavPoint(it.seq, mission.home_lat, mission.home_lon, 0.0))
    return nav, rtl


def _phase_seqs(mission: Mission) -> tuple[int, int]:
    """Items at which the takeoff and the waypoint phases end (MISSION_CURRENT reaches them)."""
    wps = [it.seq for it in mission.flight_items if it.command == CMD_NAV_WAYPOINT]
    ends = [
        it.seq
        for it in mission.flight_items
        if it.command in (CMD_NAV_RETURN_TO_LAUNCH, CMD_NAV_LAND, CMD_NAV_LOITER_UNLIM)
    ]
    return (wps[0] if wps else -1, ends[-1] if ends else -1)


def phases_flown(
    changes: Sequence[tuple[float, int]],
    seqs: tuple[int, int],
    armed: Sequence[tuple[float, bool]],
    landed: Sequence[tuple[float, str]],
) -> dict[str, float]:
    """Vehicle seconds of takeoff (arm -> first waypoint current), waypoints (-> end item current)
    and end (-> disarmed), the same split as the flight-time model's phases."""
    first_wp, end = seqs
    t_arm = next((t for t, a in armed if a), math.nan)
    t_off = next((t for t, a in reversed(armed) if not a), math.nan)
    t_wp = next((t for t, s in changes if s >= first_wp >= 0), math.nan)
    t_end = next((t for t, s in changes if s >= end >= 0), math.nan)
    t_down = next((t for t, s in reversed(landed) if s == "ON_GROUND"), math.nan)
    return {
        "takeoff": t_wp - t_arm,
        "waypoints": t_end - t_wp,
        "end": t_down - t_end,
        "ground": t_off - t_down,
    }


def _radius(mission: Mission, seq: int, default: float) -> float:
    it = mission.items[seq] if 0 <= seq < len(mission.items) else None
    if it is not None and it.command == CMD_NAV_WAYPOINT and math.isfinite(it.param2) and it.param2 > 0:
        return float(it.param2)
    return default


def ref_from_route(route: GeoRoute, mission: Mission, limits: VehicleLimits) -> FlightRef:
    """The reference of a freshly planned field: its visits, path, boundary and raw obstacles;
    'reached' is judged against the radius the vehicle uses (an item's own, else its parameter)."""
    acceptance_radius_m = limits.acceptance_radius_m
    nav, rtl = _nav_points(mission)
    by_pos: dict[tuple[int, int], list[int]] = {}
    for n in nav:
        by_pos.setdefault((deg_to_e7(n.lat), deg_to_e7(n.lon)), []).append(n.seq)
    cps = []
    for v in route.visits:
        seqs = by_pos.get((deg_to_e7(v.lat), deg_to_e7(v.lon)), [-1])
        seq = seqs.pop(0) if len(seqs) > 1 else seqs[0]
        original = (
            (v.original_lat, v.original_lon)
            if v.relocated and v.original_lat is not None and v.original_lon is not None
            else None
        )
        cps.append(
            Checkpoint(
                v.name, v.lat, v.lon, seq, _radius(mission, seq, acceptance_radius_m), v.relocated, original
            )
        )
    home = (route.home_lat, route.home_lon)
    path = list(route.path)
    if path[0] != home:
        path.insert(0, home)
    if rtl and path[-1] != home:
        path.append(home)
    return FlightRef(
        home=(route.home_lat, route.home_lon, route.home_amsl_m),
        checkpoints=tuple(cps),
        path=tuple(path),
        nav=tuple(nav),
        speed_m_s=route.speed_m_s,
        altitude_m=route.altitude_m,
        boundary=route.boundary,
        obstacles=route.obstacles,
        obstacle_names=route.obstacle_names,
        returns_home=rtl,
        planned=estimate(flight_profile(mission, limits), limits),
        phase_seqs=_phase_seqs(mission),
    )


def ref_from_mission(mission: Mission, limits: VehicleLimits | None = None) -> FlightRef:
    """Reference of an uploaded .plan / .waypoints: checkpoints are the waypoints with a hold
    (the tool's stop points), or every waypoint when none holds; fence polygons give the
    boundary (inclusion) and obstacles (exclusion)."""
    limits = limits or VehicleLimits(mission.dialect)
    acceptance_radius_m = limits.acceptance_radius_m
    nav, rtl = _nav_points(mission)
    wps = [n for n in nav if mission.items[n.seq].command == CMD_NAV_WAYPOINT]
    stops = [n for n in wps if n.hold_s > 0] or wps
    cps = tuple(
        Checkpoint(f"item {n.seq}", n.lat, n.lon, n.seq, _radius(mission, n.seq, acceptance_radius_m))
        for n in stops
    )
    home = (mission.home_lat, mission.home_lon)
    path = [home, *((n.lat, n.lon) for n in nav)]
    inc = [zone_ring(p) for p in mission.fence if p.inclusion]
    exc = [zone_ring(p) for p in mission.fence if not p.inclusion]
    alts = [it.z for it in mission.flight_items if it.command == CMD_NAV_WAYPOINT]
    return FlightRef(
        home=(mission.home_lat, mission.home_lon, mission.home_amsl_m),
        checkpoints=cps,
        path=tuple(path),
        nav=tuple(nav),
        speed_m_s=float(mission.cruise_speed_m_s) or 5.0,
        altitude_m=max(alts) if alts else 0.0,
        boundary=inc[0] if inc else None,
        obstacles=tuple(exc),
        obstacle_names=tuple(f"fence exclusion {i + 1}" for i in range(len(exc))),
        returns_home=rtl,
        planned=estimate(flight_profile(mission, limits), limits),
        phase_seqs=_phase_seqs(mission),
    )


@dataclass
class FlightOutcome:
    """How the flight ended, as fly.py saw it."""

    completed: bool = False  # mission done, landed and disarmed
    landed: bool = False
    disarmed: bool = False
    aborted: str | None = None  # rtl / hold / land when Ctrl-C or a timeout interrupted the mission
    abort_confirmed: bool = False
    abort_detail: str = ""
    reason: str = ""
    link_losses: list[tuple[float, float]] = field(default_factory=list)  # (start, duration) wall s
    statustext: list[str] = field(default_factory=list)
    max_progress: tuple[int, int] = (0, 0)
    reached_reported: int = 0  # MISSION_ITEM_REACHED-based progress, for comparison only
    landed_changes: list[tuple[float, str]] = field(default_factory=list)  # (vehicle s, landed state)
    armed_changes: list[tuple[float, bool]] = field(default_factory=list)  # (vehicle s, armed)
    progress_changes: list[tuple[float, int]] = field(default_factory=list)  # (vehicle s, current item)


def _r(x: float, nd: int = 2) -> float | None:
    return round(float(x), nd) if math.isfinite(x) else None


def build_report(ref: FlightRef, track: Sequence[TrackPoint], outcome: FlightOutcome) -> dict[str, Any]:
    """flight.json: per-checkpoint reach, cross-track, obstacle/boundary, length/time, link loss."""
    pts = [(p.lat, p.lon) for p in track]
    xy = ref.xy(pts)
    air = np.array([p.rel_alt_m > AIRBORNE_M for p in track], dtype=bool)
    air_xy = xy[air] if len(xy) else xy
    air_t = np.array([p.t_s for p in track])[air] if len(track) else np.zeros(0)
    observed = _observed_lines(air_xy, air_t)
    gaps = len(observed) > 1
    cps = []
    for cp in ref.checkpoints:
        c = Point(ref.xy([(cp.lat, cp.lon)])[0])
        d = min((line.distance(c) for line in observed), default=math.inf)
        reached = bool(d <= cp.radius_m)
        entry: dict[str, Any] = {
            "name": cp.name,
            "lat": cp.lat,
            "lon": cp.lon,
            "mission_seq": cp.seq,
            "relocated": cp.relocated,
            "acceptance_radius_m": cp.radius_m,
            "closest_m": _r(d),
            "reached": reached,
            # not seen within the radius, but the track has holes (link lost): cannot say "missed"
            "status": "reached" if reached else ("unverified" if gaps else "missed"),
        }
        if cp.original is not None:
            entry["original"] = list(cp.original)
        cps.append(entry)
    planned = LineString(ref.xy(ref.path)) if len(ref.path) > 1 else None
    cross = 0.0
    if planned is not None and len(air_xy):
        cross = max(planned.distance(Point(p)) for p in air_xy)
    whole = _line(xy)
    obstacles = []
    for ring, name in zip(ref.obstacles, ref.obstacle_names or [""] * len(ref.obstacles), strict=False):
        try:
            poly = _area(ref.xy(ring))
            inside = whole.intersection(poly).length if whole is not None else 0.0
            points_in = any(poly.contains(Point(p)) for p in xy)
            obstacles.append(
                {"name": name, "entered": bool(inside > 0 or points_in), "inside_length_m": _r(inside)}
            )
        except (GEOSException, ValueError) as exc:  # a report is written whatever the geometry
            obstacles.append({"name": name, "entered": None, "inside_length_m": None, "error": str(exc)})
    boundary: dict[str, Any] | None = None
    if ref.boundary is not None:
        try:
            poly = _area(ref.xy(ref.boundary))
            outside = max(
                (poly.boundary.distance(Point(p)) for p in xy if not poly.covers(Point(p))), default=0.0
            )
            boundary = {"left": bool(outside > 0.1), "max_outside_m": _r(outside)}
        except (GEOSException, ValueError) as exc:
            boundary = {"left": None, "max_outside_m": None, "error": str(exc)}
    flown = float(np.hypot(*np.diff(air_xy, axis=0).T).sum()) if len(air_xy) > 1 else 0.0
    air_t = [p.t_s for p, a in zip(track, air, strict=True) if a]
    flight_time = airborne_s(outcome.landed_changes)
    if not math.isfinite(flight_time):  # no landed state reported: samples above 1 m instead
        flight_time = (air_t[-1] - air_t[0]) if len(air_t) > 1 else 0.0
    armed_for = armed_s(outcome.armed_changes)
    planned_air = ref.planned.airborne_s if ref.planned is not None else math.nan
    error = 100.0 * (planned_air - flight_time) / flight_time if flight_time > 0 else math.nan
    total_t = (track[-1].t_s - track[0].t_s) if len(track) > 1 else 0.0
    n_reached = sum(bool(c["reached"]) for c in cps)
    lost = sum(d for _s, d in outcome.link_losses)
    return {
        "completed": outcome.completed,
        "landed": outcome.landed,
        "disarmed": outcome.disarmed,
        "aborted": outcome.aborted,
        "abort_confirmed": outcome.abort_confirmed,
        "abort_detail": outcome.abort_detail,
        "reason": outcome.reason,
        "checkpoints_total": len(cps),
        "checkpoints_reached": n_reached,
        "all_checkpoints_reached": n_reached == len(cps),
        "checkpoints_missed": sum(c["status"] == "missed" for c in cps),
        "checkpoints_unverified": sum(c["status"] == "unverified" for c in cps),
        "checkpoints": cps,
        "max_cross_track_m": _r(cross),
        "obstacles_entered": [o["name"] for o in obstacles if o["entered"]],
        "obstacles": obstacles,
        "boundary": boundary,
        "left_boundary": bool(boundary and boundary.get("left")),
        "flown_length_m": _r(flown, 1),
        "planned_length_m": _r(ref.planned_length_m, 1),
        "airborne_time_s": _r(flight_time, 1),
        "arm_to_disarm_s": _r(armed_for, 1),
        "track_time_s": _r(total_t, 1),
        "planned_time_s": _r(planned_air, 1),
        "planned_arm_to_disarm_s": _r(ref.planned.total_s if ref.planned is not None else math.nan, 1),
        "time_error_pct": _r(error, 1),
        "phases_flown_s": {
            k: _r(v, 1)
            for k, v in phases_flown(
                outcome.progress_changes, ref.phase_seqs, outcome.armed_changes, outcome.landed_changes
            ).items()
        },
        "phases_planned_s": {k: _r(v, 1) for k, v in (ref.planned.phases.items() if ref.planned else [])},
        "planned_time_note": "flight-time model (plan/flight_time.py): takeoff, legs, stops, corners, "
        "RTL/land, with the vehicle's parameters; airborne = the vehicle's landed state, vehicle seconds",
        "track_samples": len(track),
        "link_lost_total_s": _r(lost, 1),
        "link_losses": [{"at_s": _r(s, 1), "for_s": _r(d, 1)} for s, d in outcome.link_losses],
        "mission_progress_max": list(outcome.max_progress),
        "statustext": outcome.statustext[-50:],
    }


def airborne_s(changes: Sequence[tuple[float, str]]) -> float:
    """Vehicle seconds from leaving the ground (landed state other than ON_GROUND) to the last
    touchdown after it; NaN when the states do not show a whole flight."""
    t_up = next((t for t, s in changes if s != "ON_GROUND" and s != "UNKNOWN" and math.isfinite(t)), math.nan)
    t_down = next((t for t, s in reversed(changes) if s == "ON_GROUND" and math.isfinite(t)), math.nan)
    return t_down - t_up if t_down > t_up else math.nan


def armed_s(changes: Sequence[tuple[float, bool]]) -> float:
    """Vehicle seconds from the first arming to the last disarming (NaN without both)."""
    t_arm = next((t for t, a in changes if a and math.isfinite(t)), math.nan)
    t_off = next((t for t, a in reversed(changes) if not a and math.isfinite(t)), math.nan)
    return t_off - t_arm if t_off > t_arm else math.nan


# Vehicle seconds without a sample (10 are due in one, connect.TRACK_HZ): the link was lost there,
# do not interpolate across. The vehicle's clock, not ours: a ground station that stalls (a loaded
# machine) receives a burst of late samples with no hole in them.
GAP_S = 1.0


def _observed_lines(xy: np.ndarray, t_s: np.ndarray) -> list[LineString]:
    """The track split at sample gaps, so a checkpoint passed during a link loss is not 'seen'
    (a clock that went back, a reboot, splits it too)."""
    if len(xy) == 0:
        return []
    step = np.diff(t_s)
    cuts = np.flatnonzero((step > GAP_S) | (step < 0)) + 1
    return [line for part in np.split(xy, cuts) if (line := _line(part)) is not None]


def _area(xy: np.ndarray) -> BaseGeometry:
    """A fence ring as an area, every lobe kept when it crosses itself (make_valid, not buffer(0))."""
    if len(xy) < 3:
        raise ValueError(f"a fence polygon needs 3 vertices, it has {len(xy)}")
    return shapely.make_valid(Polygon(xy))


def _line(xy: np.ndarray) -> LineString | None:
    if len(xy) == 0:
        return None
    if len(xy) == 1:
        return LineString([xy[0], xy[0]])
    return LineString(xy)


def _missed(report: dict[str, Any]) -> list[dict[str, Any]]:
    return [c for c in report["checkpoints"] if c["status"] == "missed"]


def _closest(c: dict[str, Any]) -> str:
    return f"closest {c['closest_m']} m > {c['acceptance_radius_m']} m"


def missed_note(report: dict[str, Any], shown: int = 3) -> str:
    """One line naming the checkpoints the track never came within the radius of ('' if none);
    'unverified' ones (passed in a link loss) are not counted: nothing says they were missed."""
    missed = _missed(report)
    if not missed:
        return ""
    named = ", ".join(f"{c['name']} ({_closest(c)})" for c in missed[:shown])
    more = f" and {len(missed) - shown} more" if len(missed) > shown else ""
    return f"flight completed, but {len(missed)} checkpoint(s) missed by the flown track: {named}{more}"


def report_lines(report: dict[str, Any]) -> list[str]:
    """The human-readable summary printed after a flight."""
    status = (
        "completed"
        if report["completed"]
        else (f"aborted ({report['aborted']})" if report["aborted"] else "incomplete")
    )
    lines = [
        f"flight {status}: landed {'yes' if report['landed'] else 'no'}, "
        f"disarmed {'yes' if report['disarmed'] else 'no'}"
        + (f" — {report['reason']}" if report["reason"] else ""),
        "checkpoints reached (track within acceptance radius): "
        f"{report['checkpoints_reached']}/{report['checkpoints_total']}",
    ]
    if report["checkpoints_unverified"]:
        lines.append(f"  {report['checkpoints_unverified']} unverified: no track while the link was lost")
    for c in _missed(report)[:10]:
        lines.append(f"  missed {c['name']}: {_closest(c)}")
    lines.append(f"max cross-track distance from the planned path: {report['max_cross_track_m']} m")
    ob = report["obstacles_entered"]
    lines.append(
        f"obstacles entered: {', '.join(ob) if ob else 'none'}; "
        f"left the boundary: {'YES' if report['left_boundary'] else 'no'}"
    )
    lines.append(
        f"flown {report['flown_length_m']} m vs planned {report['planned_length_m']} m; "
        f"airborne {report['airborne_time_s']} s vs planned {report['planned_time_s']} s (vehicle time)"
    )
    losses = report["link_losses"]
    lines.append(
        f"link lost: {report['link_lost_total_s']} s in {len(losses)} outage(s)"
        if losses
        else "link lost: never"
    )
    if report["aborted"]:
        lines.append(f"abort: {report['abort_detail']}")
    return lines
