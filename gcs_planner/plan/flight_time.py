"""How long a mission flies on ArduCopter and on PX4: takeoff, legs, stops, corners, the end.

The model was measured on the real SITLs (ArduCopter 4.7.0-dev, PX4 main 2025-07 SIH), 31 and 36
flights of synthetic and bundled missions, and reproduces them within 1.7 % (ArduCopter) and
4.9 % (PX4) of the vehicle's own arm-to-disarm time. Its shape:

    total    = takeoff + legs + stops + corners + end (RTL or LAND) + ground (landed -> disarmed)
    airborne = total - (arm -> liftoff) - ground      (the landed state the vehicle reports)

- Legs fly at the mission speed (DO_CHANGE_SPEED), capped by the vehicle (WPNAV_SPEED; PX4 about
  10 m/s). Speed changes are jerk-limited: 0 -> v takes 2 sqrt(v/J) when v < A^2/J, else
  v/A + A/J (A, J: WPNAV_ACCEL, WPNAV_JERK / MPC_ACC_HOR, MPC_JERK_AUTO); a leg between two stops
  too short to reach v flies a triangular profile.
- A checkpoint (hold > 0) is a full stop: decelerate, hold, a dwell (ArduCopter 1.0 s, PX4 0.8 s
  measured), accelerate. ArduCopter keeps whole seconds of hold; PX4 counts the hold from entering
  the acceptance radius, still braking.
- A fly-through corner (hold 0) slows to a corner speed: ArduCopter's S-curves by turn angle (a
  measured table), PX4's own rule sqrt(A * MPC_XY_TRAJ_P * R * tan((180 - turn) / 2)), R the
  acceptance radius; both also slow so that they can stop within the next leg. ArduCopter loses
  (v - u) / A per corner; PX4 brakes early and gently, 5.5 s * (v - u) / v. PX4 passes hold-0
  waypoints inside the previous one's acceptance radius at once.
- Takeoff: ArduCopter 6.5 s + alt / WPNAV_SPEED_UP. PX4 started as this tool starts it (Mission
  mode, then arm) climbs from the ground at MPC_Z_V_AUTO_UP: 4.9 s + alt / MPC_Z_V_AUTO_UP
  (measured at 25, 30 and 50 m).
- RTL: climb to RTL_ALT (RTL_RETURN_ALT) if lower, return at RTL_SPEED or WPNAV_SPEED (PX4
  MPC_XY_CRUISE), not at the mission speed; ArduCopter loiters RTL_LOIT_TIME; descent profiles
  from the LAND_* / MPC_LAND_* parameters.

All positions are ENU metres relative to home; times are vehicle (simulated) seconds.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal

Dialect = Literal["px4", "ardupilot"]
EndAction = Literal["rtl", "land", "loiter"]
XY = tuple[float, float]

# The vehicles' own limits, as PARAM_REQUEST_READ gives them (ArduCopter in its units: cm, cm/s,
# ms). Defaults: the stock values of the SITL builds above (copter.parm; PX4 airframe 10040).
PARAMS: dict[Dialect, dict[str, float]] = {
    "ardupilot": {
        "WPNAV_SPEED": 1000.0, "WPNAV_ACCEL": 250.0, "WPNAV_SPEED_UP": 250.0, "WPNAV_SPEED_DN": 150.0,
        "WPNAV_RADIUS": 200.0, "WPNAV_JERK": 1.0, "LAND_SPEED": 50.0, "LAND_SPEED_HIGH": 0.0,
        "LAND_ALT_LOW": 1000.0, "RTL_ALT": 1500.0, "RTL_SPEED": 0.0, "RTL_LOIT_TIME": 5000.0,
        "RTL_CLIMB_MIN": 0.0,
    },
    "px4": {
        "MPC_XY_CRUISE": 5.0, "MPC_XY_VEL_MAX": 12.0, "MPC_ACC_HOR": 3.0, "MPC_JERK_AUTO": 4.0,
        "MPC_Z_V_AUTO_UP": 3.0, "MPC_Z_V_AUTO_DN": 1.5, "MPC_LAND_SPEED": 0.7, "MPC_LAND_ALT1": 10.0,
        "MPC_LAND_ALT2": 5.0, "MPC_LAND_ALT3": 1.0, "MPC_LAND_CRWL": 0.3,
        "NAV_ACC_RAD": 2.0, "RTL_RETURN_ALT": 30.0, "RTL_LAND_DELAY": 0.0, "COM_DISARM_LAND": 2.0,
        "MPC_XY_TRAJ_P": 0.5,
    },
}  # fmt: skip


@dataclass(frozen=True)
class VehicleLimits:
    """A dialect and its parameters (the vehicle's own where it told us, else the defaults)."""

    dialect: Dialect
    params: Mapping[str, float] = field(default_factory=dict)
    source: str = "defaults"  # "vehicle" when read from the vehicle at upload

    def get(self, name: str) -> float:
        return float(self.params.get(name, PARAMS[self.dialect][name]))

    @property
    def acceptance_radius_m(self) -> float:
        """The radius the vehicle really uses for 'waypoint reached' when an item gives none."""
        return self.get("WPNAV_RADIUS") / 100.0 if self.dialect == "ardupilot" else self.get("NAV_ACC_RAD")


@dataclass(frozen=True)
class Waypoint:
    xy: XY  # ENU m from home
    hold_s: float  # 0: fly through
    speed_m_s: float  # speed of the leg that ends here
    accept_m: float = 0.0  # the item's acceptance radius (0: the vehicle's)


@dataclass(frozen=True)
class FlightProfile:
    """A mission as it flies: climb at home, waypoints in order, the end action."""

    takeoff_alt_m: float
    altitude_m: float
    waypoints: tuple[Waypoint, ...]
    end: EndAction
    end_xy: XY = (0.0, 0.0)  # where a LAND end lands


@dataclass(frozen=True)
class FlightTime:
    total_s: float  # arm -> disarm
    airborne_s: float  # liftoff -> landed
    phases: dict[str, float]


# measured constants (the SITL flights), everything else comes from the parameters
ARDU_ARM_TO_LIFTOFF_S = 3.4
ARDU_TAKEOFF_EXTRA_S = 6.5
ARDU_STOP_DWELL_S = 1.0
ARDU_END_EXTRA_S = 4.55
ARDU_GROUND_S = 0.4
ARDU_SHORT_LEG_KAPPA = 0.65  # a leg too short for its own S-curve takes >= this x stop-to-stop
# turn angle (deg) -> corner speed (m/s) at a hold-0 waypoint (WPNAV_ACCEL 250, WPNAV_JERK 1)
ARDU_CORNERS = ((0.0, 99.0), (15.0, 9.0), (20.0, 8.6), (30.0, 7.5), (40.0, 6.2), (45.0, 5.8), (60.0, 4.4),
                (75.0, 3.7), (80.0, 3.4), (90.0, 2.9), (100.0, 2.55), (105.0, 2.4), (120.0, 1.8),
                (135.0, 1.35), (150.0, 0.86), (165.0, 0.44), (170.0, 0.31), (180.0, 0.0))  # fmt: skip
PX4_ARM_TO_LIFTOFF_S = 1.4
PX4_TAKEOFF_EXTRA_S = 4.9
# Fitted on this tool's own fig5_nine flights (Mission mode, then arm; 8 stops, 2 flights): the
# 1.5 s fitted on synthetic 200 m legs put fig5_nine 5.6 s and scenario1 (50 stops, held out) 35 s
# too long; with 0.8 s scenario1 comes within 0.1 % (802.6 s against 802 s flown).
PX4_STOP_DWELL_S = 0.8
PX4_CREEP_S, PX4_CREEP_TAU_S = 0.5, 10.0  # PX4 converges slowly to its cruise speed
PX4_END_EXTRA_S = 10.6
PX4_LAND_EXTRA_S = 3.6
PX4_GROUND_LAND_S = 0.2  # after a mission LAND PX4 disarms at once
PX4_CORNER_TIME_S = 5.5
PX4_V_CAP = 10.0  # the SIH quad's top ground speed


def t_acc(v: float, a: float, j: float) -> float:
    """Time of a jerk-limited speed change 0 -> v (its distance is v * t_acc / 2)."""
    if v <= 0:
        return 0.0
    return 2.0 * math.sqrt(v / j) if v < a * a / j else v / a + a / j


def stop_to_stop(length: float, v: float, a: float, j: float) -> tuple[float, float]:
    """(time, peak speed) of a leg that starts and ends at rest."""
    if length <= 0:
        return 0.0, 0.0
    if length >= v * t_acc(v, a, j):
        return length / v + t_acc(v, a, j), v
    lo, hi = 0.0, v
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if mid * t_acc(mid, a, j) > length else (mid, hi)
    vp = 0.5 * (lo + hi)
    return 2.0 * t_acc(vp, a, j), vp


def _interp(table: tuple[tuple[float, float], ...], x: float) -> float:
    for (x0, y0), (x1, y1) in itertools.pairwise(table):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 > x0 else y1
    return table[-1][1]


def turn_deg(a: XY, b: XY, c: XY) -> float:
    u = (b[0] - a[0], b[1] - a[1])
    w = (c[0] - b[0], c[1] - b[1])
    nu, nw = math.hypot(*u), math.hypot(*w)
    if nu < 1e-6 or nw < 1e-6:
        return 0.0
    return math.degrees(math.acos(max(-1.0, min(1.0, (u[0] * w[0] + u[1] * w[1]) / (nu * nw)))))


@dataclass(frozen=True)
class _Dyn:
    """What the waypoint part needs from a dialect."""

    a: float
    j: float
    v_cap: float
    corner_speed: Callable[[float, float, float, float], tuple[float, bool]]  # turn, next leg, R, v
    side_loss: Callable[[float, float, float], float]  # (leg peak, corner speed, cruise) -> s
    stop_dwell_s: float
    short_leg_kappa: float | None = None
    creep_s: float = 0.0


def _waypoints_time(start: XY, wps: tuple[Waypoint, ...], rest_after: XY | None, d: _Dyn) -> float:
    """From rest at `start` through every waypoint until the end item begins (after the last hold).
    Stops at holds and at the last waypoint; hold-0 waypoints are corners (module docstring)."""
    a, j = d.a, d.j
    pts = [start] + [w.xy for w in wps]
    n = len(pts)
    legs = [math.dist(pts[i - 1], pts[i]) for i in range(1, n)]
    speed_at = [0.0]
    limited = [False]
    for i in range(1, n):
        w = wps[i - 1]
        if w.hold_s > 0 or i == n - 1:
            speed_at.append(0.0)
            limited.append(False)
            continue
        nxt = pts[i + 1] if i + 1 < n else rest_after
        turn = turn_deg(pts[i - 1], pts[i], nxt) if nxt is not None else 180.0
        v_here = min(w.speed_m_s, d.v_cap)
        u, lim = d.corner_speed(turn, legs[i] if i < len(legs) else math.inf, w.accept_m, v_here)
        if d.short_leg_kappa is not None:
            u = min(u, v_here)
            for length in (legs[i - 1], legs[i] if i < len(legs) else math.inf):
                vp = stop_to_stop(length, v_here, a, j)[1] if math.isfinite(length) else v_here
                if vp < u:
                    u, lim = vp, True
        speed_at.append(u)
        limited.append(lim)
    total = 0.0
    for i in range(1, n):
        length = legs[i - 1]
        v = min(wps[i - 1].speed_m_s, d.v_cap)
        u0, u1 = min(speed_at[i - 1], v), min(speed_at[i], v)
        if u0 == 0 and u1 == 0:
            t, vp = stop_to_stop(length, v, a, j)
        else:

            def need(vv: float, u0: float = u0, u1: float = u1) -> float:
                return sum(
                    (vv * vv - u * u) / (2 * a) if u > 0 else vv * t_acc(vv, a, j) / 2 for u in (u0, u1)
                )

            vp = v
            if need(v) > length:
                lo, hi = max(u0, u1), v
                for _ in range(50):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if need(mid) > length else (mid, hi)
                vp = max(lo, 0.3)
            t = length / vp
            for u, lim in ((u0, limited[i - 1]), (u1, limited[i])):
                stop_loss = t_acc(vp, a, j) / 2
                if u <= 0:
                    t += stop_loss
                elif lim:
                    t += 0.5 * (d.side_loss(vp, u, v) + stop_loss)
                else:
                    t += d.side_loss(vp, u, v)
            if d.short_leg_kappa is not None:
                t = max(t, d.short_leg_kappa * stop_to_stop(length, v, a, j)[0])
        if d.creep_s > 0 and vp >= v - 1e-6:
            t_cruise = length / v - t_acc(v, a, j)
            if t_cruise > 0:
                t += d.creep_s * (1.0 - math.exp(-t_cruise / PX4_CREEP_TAU_S))
        total += t + ((wps[i - 1].hold_s + d.stop_dwell_s) if speed_at[i] == 0.0 else 0.0)
    return total


def _ardupilot_dyn(lim: VehicleLimits) -> _Dyn:
    g = lim.get
    v_wp, a, j = g("WPNAV_SPEED") / 100.0, g("WPNAV_ACCEL") / 100.0, g("WPNAV_JERK")

    def corner(turn: float, _next: float, _r: float, _v: float) -> tuple[float, bool]:
        return _interp(ARDU_CORNERS, turn), False

    return _Dyn(
        a, j, v_wp, corner, lambda vp, u, v: (vp - u) / (2 * a), ARDU_STOP_DWELL_S, ARDU_SHORT_LEG_KAPPA
    )


def _ardupilot_hold(w: Waypoint) -> Waypoint:
    """ArduCopter keeps whole seconds of hold."""
    return Waypoint(w.xy, math.trunc(w.hold_s), w.speed_m_s, w.accept_m)


def _ardupilot(p: FlightProfile, lim: VehicleLimits) -> FlightTime:
    g = lim.get
    a, j = g("WPNAV_ACCEL") / 100.0, g("WPNAV_JERK")
    v_up = g("WPNAV_SPEED_UP") / 100.0
    v_dn = (g("LAND_SPEED_HIGH") or g("WPNAV_SPEED_DN")) / 100.0
    v_land, alt_low = g("LAND_SPEED") / 100.0, g("LAND_ALT_LOW") / 100.0
    wps = tuple(map(_ardupilot_hold, p.waypoints))
    dyn = _ardupilot_dyn(lim)
    v_wp = dyn.v_cap
    rest = (0.0, 0.0) if p.end == "rtl" else p.end_xy
    t_takeoff = ARDU_TAKEOFF_EXTRA_S + p.takeoff_alt_m / v_up
    t_wps = _waypoints_time((0.0, 0.0), wps, rest, dyn)
    last = wps[-1].xy if wps else (0.0, 0.0)

    def descent(h: float) -> float:
        return max(h - alt_low, 0.0) / v_dn + min(h, alt_low) / v_land

    if p.end == "rtl":
        rtl_alt = max(p.altitude_m + g("RTL_CLIMB_MIN") / 100.0, g("RTL_ALT") / 100.0)
        climb = (rtl_alt - p.altitude_m) / v_up if rtl_alt > p.altitude_m else 0.0
        back, _ = stop_to_stop(
            math.dist(last, (0.0, 0.0)), (g("RTL_SPEED") or g("WPNAV_SPEED")) / 100.0, a, j
        )
        t_end = climb + back + g("RTL_LOIT_TIME") / 1000.0 + descent(rtl_alt) + ARDU_END_EXTRA_S
    elif p.end == "land":
        v = min(wps[-1].speed_m_s, v_wp) if wps else v_wp
        t_end = stop_to_stop(math.dist(last, p.end_xy), v, a, j)[0] + descent(p.altitude_m) + ARDU_END_EXTRA_S
    else:
        t_end = math.inf
    total = t_takeoff + t_wps + t_end + ARDU_GROUND_S
    phases = {"takeoff": t_takeoff, "waypoints": t_wps, "end": t_end, "ground": ARDU_GROUND_S}
    return FlightTime(total, total - ARDU_ARM_TO_LIFTOFF_S - ARDU_GROUND_S, phases)


def _px4_dyn(lim: VehicleLimits) -> _Dyn:
    g = lim.get
    a, j = g("MPC_ACC_HOR"), g("MPC_JERK_AUTO")
    v_cap = min(g("MPC_XY_VEL_MAX"), PX4_V_CAP)

    def corner(turn: float, next_leg: float, accept: float, v: float) -> tuple[float, bool]:
        r = accept if accept > 0 else g("NAV_ACC_RAD")
        half = math.radians(180.0 - turn) / 2
        v_turn = (
            math.inf if half >= math.pi / 2 - 1e-9 else math.sqrt(a * g("MPC_XY_TRAJ_P") * r * math.tan(half))
        )
        b = 4 * a * a / j
        v_stop = 0.5 * (-b + math.sqrt(b * b + 8 * a * next_leg)) if math.isfinite(next_leg) else math.inf
        return min(v, v_turn, v_stop), v_stop < min(v, v_turn)

    def side(vp: float, u: float, v: float) -> float:
        return PX4_CORNER_TIME_S / 2 * max(0.0, vp - u) / v if v > 0 else 0.0

    return _Dyn(a, j, v_cap, corner, side, PX4_STOP_DWELL_S, None, PX4_CREEP_S)


def _px4(p: FlightProfile, lim: VehicleLimits) -> FlightTime:
    g = lim.get
    dyn = _px4_dyn(lim)
    a, j, v_cap = dyn.a, dyn.j, dyn.v_cap
    merged: list[Waypoint] = []  # hold-0 waypoints inside the previous one's acceptance radius
    prev: XY = (0.0, 0.0)
    for w in p.waypoints:
        r = w.accept_m if w.accept_m > 0 else g("NAV_ACC_RAD")
        if merged and w.hold_s <= 0 and merged[-1].hold_s <= 0 and math.dist(prev, w.xy) < r:
            merged[-1] = Waypoint(w.xy, 0.0, w.speed_m_s, w.accept_m)
        else:
            merged.append(w)
        prev = w.xy
    wps = tuple(merged)
    t_takeoff = PX4_TAKEOFF_EXTRA_S + p.takeoff_alt_m / g("MPC_Z_V_AUTO_UP")
    rest = (0.0, 0.0) if p.end == "rtl" else p.end_xy
    t_wps = _waypoints_time((0.0, 0.0), wps, rest, dyn)
    last = wps[-1].xy if wps else (0.0, 0.0)

    def land(h: float) -> float:
        """MPC_Z_V_AUTO_DN above MPC_LAND_ALT1, linear to MPC_LAND_SPEED at MPC_LAND_ALT2, then
        MPC_LAND_SPEED, and MPC_LAND_CRWL below MPC_LAND_ALT3."""
        vd, vl = g("MPC_Z_V_AUTO_DN"), g("MPC_LAND_SPEED")
        a1, a2, a3 = g("MPC_LAND_ALT1"), g("MPC_LAND_ALT2"), g("MPC_LAND_ALT3")
        t = max(h - a1, 0.0) / vd
        hi, lo = min(h, a1), min(h, a2)
        if hi > lo:
            k = (vd - vl) / (a1 - a2)
            t += math.log((vl + k * (hi - a2)) / (vl + k * (lo - a2))) / k if k > 0 else (hi - lo) / vl
        return t + max(min(h, a2) - min(h, a3), 0.0) / vl + min(h, a3) / g("MPC_LAND_CRWL")

    if p.end == "rtl":
        rtl_alt = max(p.altitude_m, g("RTL_RETURN_ALT"))
        climb = (rtl_alt - p.altitude_m) / g("MPC_Z_V_AUTO_UP") if rtl_alt > p.altitude_m else 0.0
        back, _ = stop_to_stop(math.dist(last, (0.0, 0.0)), g("MPC_XY_CRUISE"), a, j)
        t_end = climb + back + g("RTL_LAND_DELAY") + land(rtl_alt) + PX4_END_EXTRA_S
        ground = g("COM_DISARM_LAND") + 0.4
    elif p.end == "land":
        v = min(wps[-1].speed_m_s if wps else g("MPC_XY_CRUISE"), v_cap)
        t_end = stop_to_stop(math.dist(last, p.end_xy), v, a, j)[0] + land(p.altitude_m) + PX4_LAND_EXTRA_S
        ground = PX4_GROUND_LAND_S
    else:
        t_end, ground = math.inf, 0.0
    total = t_takeoff + t_wps + t_end + ground
    phases = {"takeoff": t_takeoff, "waypoints": t_wps, "end": t_end, "ground": ground}
    return FlightTime(total, total - PX4_ARM_TO_LIFTOFF_S - ground, phases)


def stop_leg_s(start: XY, end: Waypoint, limits: VehicleLimits) -> float | None:
    """From a full stop at `start` straight to `end` and its hold, as the model flies that piece of
    any mission where both are full stops: what a sortie's leg between two checkpoints with nothing
    in between costs, without pricing a mission around it. None where `end`'s hold is no full stop
    (0, or under a second on ArduCopter): then the waypoints either side are one another's corners."""
    if limits.dialect == "ardupilot":
        end, dyn = _ardupilot_hold(end), _ardupilot_dyn(limits)
    else:
        dyn = _px4_dyn(limits)
    return _waypoints_time(start, (end,), None, dyn) if end.hold_s > 0 else None


def estimate(profile: FlightProfile, limits: VehicleLimits) -> FlightTime:
    """Arm-to-disarm and airborne time of `profile` flown in AUTO / Mission mode (inf with a loiter
    end: the vehicle waits there until told otherwise)."""
    return _ardupilot(profile, limits) if limits.dialect == "ardupilot" else _px4(profile, limits)
