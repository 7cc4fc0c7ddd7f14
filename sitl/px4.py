"""PX4 (main of 2025-07, the v1.17 line, SIH quadrotor 10040) as it answers over MAVLink.

Every rule here was observed on the real PX4 SITL in ../shared/sitl (probe runs of 2026-12-16);
where the simulator does less, the README's "Known differences" says so.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace
from typing import ClassVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .autopilot import Autopilot, Call, Command, Fly, Forever, HoldFrom, Land, Task, Wait, _int
from .flight_model import Path
from .mission_protocol import GLOBAL_FRAMES, MissionItem
from .params import INT32, REAL32
from .personality import (
    FENCE,
    FENCE_CIRCLES,
    FENCE_VERTICES,
    MISSION,
    NAV_LAND,
    NAV_LOITER_UNLIM,
    NAV_RTL,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    POSITIONAL,
    RALLY,
    RALLY_POINT,
    Flight,
    Mode,
    Personality,
    Rejection,
    Step,
    Stream,
)
from .profile import plan, scurve

M = mavlink
MSG = {name: getattr(M, f"MAVLINK_MSG_ID_{name}") for name in (
    "HEARTBEAT", "SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT", "MISSION_CURRENT", "VFR_HUD",
    "BATTERY_STATUS", "HOME_POSITION", "EXTENDED_SYS_STATE", "ESTIMATOR_STATUS", "ATTITUDE",
    "HIGHRES_IMU", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "ODOMETRY", "TIMESYNC", "ALTITUDE",
    "DISTANCE_SENSOR", "ATTITUDE_TARGET", "POSITION_TARGET_LOCAL_NED", "SERVO_OUTPUT_RAW",
    "SCALED_PRESSURE", "SYSTEM_TIME", "PING", "OPEN_DRONE_ID_LOCATION", "OPEN_DRONE_ID_SYSTEM",
    "VIBRATION", "EKF_STATUS_REPORT", "STATUSTEXT",
)}  # fmt: skip

#: A curated subset of PX4's 911 parameters: names, defaults and wire types of the SIH build.
PARAMS: dict[str, tuple[float, int]] = {
    "MIS_TAKEOFF_ALT": (2.5, REAL32), "MPC_XY_CRUISE": (5.0, REAL32), "MPC_XY_VEL_MAX": (12.0, REAL32),
    "MPC_ACC_HOR": (3.0, REAL32), "MPC_ACC_HOR_MAX": (5.0, REAL32), "MPC_JERK_AUTO": (4.0, REAL32),
    "MPC_JERK_MAX": (8.0, REAL32), "MPC_Z_V_AUTO_UP": (3.0, REAL32), "MPC_Z_V_AUTO_DN": (1.5, REAL32),
    "MPC_Z_VEL_MAX_UP": (3.0, REAL32), "MPC_Z_VEL_MAX_DN": (1.5, REAL32), "MPC_ACC_UP_MAX": (4.0, REAL32),
    "MPC_ACC_DOWN_MAX": (3.0, REAL32), "MPC_LAND_SPEED": (0.7, REAL32), "MPC_LAND_CRWL": (0.3, REAL32),
    "MPC_LAND_ALT1": (10.0, REAL32), "MPC_LAND_ALT2": (5.0, REAL32), "MPC_LAND_ALT3": (1.0, REAL32),
    "MPC_TKO_SPEED": (1.5, REAL32), "MPC_TKO_RAMP_T": (3.0, REAL32), "NAV_ACC_RAD": (2.0, REAL32),
    "NAV_MC_ALT_RAD": (0.8, REAL32), "RTL_RETURN_ALT": (30.0, REAL32), "RTL_DESCEND_ALT": (10.0, REAL32),
    "RTL_LAND_DELAY": (0.0, REAL32), "RTL_TYPE": (0, INT32), "RTL_CONE_ANG": (45, INT32),
    "RTL_MIN_DIST": (10.0, REAL32), "RTL_LOITER_RAD": (80.0, REAL32), "RTL_TIME_FACTOR": (1.1, REAL32),
    "RTL_TIME_MARGIN": (100, INT32), "COM_DISARM_LAND": (2.0, REAL32), "COM_DISARM_PRFLT": (10.0, REAL32),
    "COM_DISARM_MAN": (1, INT32), "MPC_YAWRAUTO_MAX": (60.0, REAL32), "MPC_YAWRAUTO_ACC": (20.0, REAL32),
    "MPC_YAW_MODE": (0, INT32), "MIS_YAW_TMT": (-1.0, REAL32), "MIS_YAW_ERR": (12.0, REAL32),
    "MPC_XY_TRAJ_P": (0.5, REAL32), "MPC_XY_ERR_MAX": (2.0, REAL32), "MIS_LND_ABRT_ALT": (30, INT32),
    "MIS_COMMAND_TOUT": (0.0, REAL32), "MIS_MNT_YAW_CTL": (0, INT32), "GF_ACTION": (2, INT32),
    "GF_MAX_HOR_DIST": (0.0, REAL32), "GF_MAX_VER_DIST": (0.0, REAL32), "GF_SOURCE": (0, INT32),
    "GF_PREDICT": (0, INT32), "NAV_DLL_ACT": (0, INT32), "NAV_RCL_ACT": (2, INT32),
    "COM_RC_IN_MODE": (1, INT32), "COM_ARM_WO_GPS": (1, INT32), "COM_DL_LOSS_T": (50, INT32),
    "MAV_SYS_ID": (1, INT32), "MAV_COMP_ID": (1, INT32), "EKF2_HGT_REF": (1, INT32),
    "SYS_AUTOSTART": (10040, INT32), "SYS_HITL": (0, INT32), "CAL_ACC0_ID": (1310988, INT32),
    "CAL_GYRO0_ID": (1310988, INT32), "CAL_MAG0_ID": (197388, INT32), "BAT1_N_CELLS": (4, INT32),
    "BAT1_CAPACITY": (-1.0, REAL32), "BAT1_V_CHARGED": (4.05, REAL32), "BAT1_V_EMPTY": (3.6, REAL32),
    "SDLOG_MODE": (1, INT32),
}  # fmt: skip

_MODES: dict[Mode, tuple[int, int]] = {
    Mode.MANUAL: (1, 0), Mode.ALTCTL: (2, 0), Mode.POSCTL: (3, 0), Mode.ACRO: (5, 0),
    Mode.OFFBOARD: (6, 0), Mode.STABILIZE: (7, 0), Mode.READY: (4, 1), Mode.TAKEOFF: (4, 2),
    Mode.HOLD: (4, 3), Mode.MISSION: (4, 4), Mode.RTL: (4, 5), Mode.LAND: (4, 6),
}  # fmt: skip
_AUTO = frozenset(m for m, (main, _) in _MODES.items() if main == 4)

#: Commands PX4's mission accepts (others: MAV_MISSION_UNSUPPORTED), and which are "do" items
#: (frame MAV_FRAME_MISSION only).
_NAV = frozenset({16, 17, 18, 19, 20, 21, 22, 31, 84, 85, 93, 95})
_DO = frozenset({
    112, 113, 114, 115, 177, 178, 179, 189, 194, 195, 197, 200, 201, 202, 203, 204, 205, 206, 208,
    211, 213, 214, 215, 216, 220, 300, 530, 531, 1000, 1001, 2000, 2001, 2003, 2004, 2500, 2501, 3000, 4501,
})  # fmt: skip
_IGN = ("IGN MISSION_ITEM: Invalid item",)
_DEFAULT_HZ = {
    "HEARTBEAT": 1.0, "SYS_STATUS": 5.0, "GPS_RAW_INT": 8.0, "GLOBAL_POSITION_INT": 50.0,
    "MISSION_CURRENT": 1.0, "VFR_HUD": 10.0, "BATTERY_STATUS": 0.5, "HOME_POSITION": 0.5,
    "EXTENDED_SYS_STATE": 5.0, "ESTIMATOR_STATUS": 1.0, "SYSTEM_TIME": 1.0,
}  # fmt: skip
_UNUSED_HZ = {
    "ATTITUDE": 100.0, "HIGHRES_IMU": 50.0, "ATTITUDE_QUATERNION": 50.0, "LOCAL_POSITION_NED": 30.0,
    "ODOMETRY": 30.0, "TIMESYNC": 10.0, "ALTITUDE": 10.0, "DISTANCE_SENSOR": 10.0, "ATTITUDE_TARGET": 10.0,
    "POSITION_TARGET_LOCAL_NED": 10.0, "SERVO_OUTPUT_RAW": 10.0, "SCALED_PRESSURE": 1.0, "PING": 1.0,
    "OPEN_DRONE_ID_LOCATION": 1.0, "OPEN_DRONE_ID_SYSTEM": 1.0, "VIBRATION": 0.5,
}  # fmt: skip


class Px4(Personality):
    name = "px4"
    mav_autopilot = M.MAV_AUTOPILOT_PX4
    boot_mode = Mode.HOLD
    home_in_mission = False
    params = PARAMS
    param_bytewise = True
    flight_sw_version = 0xFF  # the build reports 0.0.0 (no git tags), release type
    capabilities = 0xE8FF
    streams: ClassVar[dict[int, Stream]] = {
        **{MSG[k]: Stream(hz) for k, hz in _DEFAULT_HZ.items()},
        **{MSG[k]: Stream(hz, used=False) for k, hz in _UNUSED_HZ.items()},
    }
    ready_s = 4.2  # first accepted arm after boot
    #: Rate requests PX4 answers with MAV_RESULT_FAILED (and keeps its own rate).
    interval_failed = frozenset({MSG["MISSION_CURRENT"], MSG["EKF_STATUS_REPORT"]})
    interval_unknown_result = M.MAV_RESULT_FAILED
    heartbeat_interval_fixed = True
    ack_set_mode_message = False
    publish_on_change = frozenset({"HOME_POSITION", "MISSION_CURRENT", "EXTENDED_SYS_STATE"})

    # -- modes and heartbeat ---------------------------------------------------------------------

    def custom_mode(self, mode: Mode) -> int:
        main, sub = _MODES[mode]
        return (main << 16) | (sub << 24)

    def mode_from_custom(self, custom_mode: int) -> Mode | None:
        return self.mode_from_params((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)

    def mode_from_params(self, p2: float, p3: float) -> Mode | None:
        if not math.isfinite(p2):
            return None
        main = int(p2)
        key = (main, int(p3) if main == 4 and math.isfinite(p3) else 0)
        return next((m for m, mm in _MODES.items() if mm == key), None)

    def supports(self, mode: Mode) -> bool:
        return mode in _MODES

    def mode_name(self, mode: Mode) -> str:
        return {Mode.HOLD: "AUTO.LOITER", Mode.MISSION: "AUTO.MISSION", Mode.RTL: "AUTO.RTL",
                Mode.LAND: "AUTO.LAND", Mode.TAKEOFF: "AUTO.TAKEOFF"}.get(mode, mode.value)  # fmt: skip

    def base_mode(self, mode: Mode, armed: bool) -> int:
        """29 (CUSTOM | AUTO | GUIDED | STABILIZE) disarmed, 157 armed, in every AUTO mode."""
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
        if mode in _AUTO:
            base |= M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED
        else:
            base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        return base | (M.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)

    def system_status(self, ap: Autopilot) -> int:
        """ACTIVE armed; STANDBY while arming would pass; UNINIT while it would not (at boot, and
        in RTL or LAND on the ground)."""
        if ap.armed:
            return M.MAV_STATE_ACTIVE
        return M.MAV_STATE_STANDBY if ap.arm_refusal() is None else M.MAV_STATE_UNINIT

    @staticmethod
    def statustext_chunks(msg: str) -> Iterable[tuple[int, int, bytes]]:
        """PX4 ends each text with a tab and sends texts over 50 bytes in numbered chunks."""
        data = (msg + "\t").encode()
        if len(data) <= 50:
            return [(0, 0, data)]
        Px4._chunk_id = (Px4._chunk_id + 1) & 0xFFFF or 1
        return [(Px4._chunk_id, i, data[k : k + 50]) for i, k in enumerate(range(0, len(data), 50))]

    _chunk_id = 0

    # -- mission storage -------------------------------------------------------------------------

    def max_items(self, mission_type: int) -> int:
        return {MISSION: 9173, FENCE: 64, RALLY: 32}[mission_type]

    def check_count(self, status: Mapping[str, object], mission_type: int, count: int) -> Rejection | None:
        if count > self.max_items(mission_type):
            # The mission store ends at its dataman file size (MAV_MISSION_ERROR); fence and
            # rally answer NO_SPACE.
            return Rejection(M.MAV_MISSION_ERROR if mission_type == MISSION else M.MAV_MISSION_NO_SPACE)
        return None

    def request_int(self, int_mode: bool) -> bool:
        """PX4 asks in the form of the last item it received: MISSION_REQUEST until a
        MISSION_ITEM_INT has arrived on the link (so the very first request is MISSION_REQUEST)."""
        return int_mode

    def nack_switches_int(self) -> bool:
        """PX4's mavlink_mission.cpp (handle_mission_ack, GETLIST state): "INT or float mode is
        not supported" flips the mode and re-sends the request. MAVSDK relies on it: it answers
        PX4's first MISSION_REQUEST with MISSION_ACK UNSUPPORTED to get MISSION_REQUEST_INT."""
        return True

    def check_item(self, item: MissionItem) -> Rejection | None:
        frame, cmd = item.frame, item.command
        if item.mission_type == MISSION:
            if frame not in (0, 2, 3, 5, 6, 10, 11):
                return Rejection(M.MAV_MISSION_UNSUPPORTED_FRAME, _IGN)
            if cmd in _DO or cmd == NAV_RTL:
                return None if frame == 2 else Rejection(M.MAV_MISSION_UNSUPPORTED, _IGN)
            if cmd in _NAV:
                return None if frame in (0, 3, 5, 6) else Rejection(M.MAV_MISSION_UNSUPPORTED_FRAME, _IGN)
            return Rejection(M.MAV_MISSION_UNSUPPORTED, _IGN)
        if frame == 2:
            return Rejection(M.MAV_MISSION_UNSUPPORTED, _IGN)
        if item.mission_type == FENCE and cmd in FENCE_VERTICES and math.isnan(item.param1):
            return Rejection(M.MAV_MISSION_ERROR)
        return None

    def check_upload(self, mission_type: int, items: list[MissionItem]) -> Rejection | None:
        if mission_type != FENCE:
            return None
        i = 0
        while i < len(items):
            it = items[i]
            if it.command in FENCE_VERTICES:
                n = max(1, _int(it.param1))
                if n < 3:
                    return Rejection(
                        M.MAV_MISSION_ERROR, ("Geofence invalid, doesn't contain Home position",)
                    )
                i += n
            else:
                i += 1
        return None

    def store(self, item: MissionItem) -> MissionItem:
        """What PX4 keeps: its mission item struct has no room for some params (zeroed) and it
        wraps the waypoint yaw into [0, 360)."""
        it = item
        if it.mission_type == MISSION:
            cmd = it.command
            if cmd == NAV_WAYPOINT:
                yaw = it.param4 % 360.0 if math.isfinite(it.param4) else it.param4
                it = replace(it, param3=0.0, param4=_f32(yaw))
            elif cmd == NAV_TAKEOFF:
                it = replace(it, param1=0.0, param2=0.0, param3=0.0)
            elif cmd == NAV_LAND:
                it = replace(it, param1=0.0, param3=0.0, param2=0.0 if math.isnan(it.param2) else it.param2)
            elif cmd == NAV_LOITER_UNLIM:
                it = replace(it, param1=0.0, param2=0.0)
            return it
        if it.mission_type == FENCE:
            return replace(it, param2=0.0, autocontinue=0)
        if it.mission_type == RALLY:
            return replace(it, param1=0.0 if math.isnan(it.param1) else it.param1)
        return it

    def answer(self, item: MissionItem, use_int: bool, current_seq: int) -> MissionItem:
        """Positional items come back in the frame form of the download message (INT: 5 / 6,
        float: 0 / 3); `current` marks the item the vehicle is on."""
        frame = item.frame
        positional = (
            item.mission_type == MISSION and item.command in POSITIONAL
        ) or item.command in FENCE_VERTICES | FENCE_CIRCLES | {RALLY_POINT}
        if positional and frame in GLOBAL_FRAMES:
            to_int = {0: 5, 3: 6}
            to_float = {5: 0, 6: 3}
            if item.mission_type == RALLY:
                frame = to_int.get(frame, frame) if use_int else frame  # rally keeps the raw frame
            else:
                frame = to_int.get(frame, frame) if use_int else to_float.get(frame, frame)
        current = item.current if item.mission_type in (FENCE, RALLY) else int(item.seq == current_seq)
        return replace(item, frame=frame, current=current)

    # -- flight ----------------------------------------------------------------------------------

    def flight(self, p: Mapping[str, float]) -> Flight:
        a, j = p["MPC_ACC_HOR"], p["MPC_JERK_AUTO"]
        return Flight(
            cruise=p["MPC_XY_CRUISE"],
            speed_cap=min(p["MPC_XY_VEL_MAX"], SIH_TOP_SPEED),
            accel=a,
            jerk=j,
            stop=scurve(a, j),
            # PX4 brakes early and gently into a fly-through waypoint: each side of the corner
            # costs ~2.75 s * (peak - corner speed) / cruise, so the ramp takes ~5.5 s.
            corner=lambda v0, v1, pk: CORNER_RAMP_S * pk / max(p["MPC_XY_CRUISE"], pk, 0.1),
            climb=p["MPC_Z_V_AUTO_UP"],
            descent=p["MPC_Z_V_AUTO_DN"],
            accel_z=p["MPC_ACC_UP_MAX"],
            jerk_z=j,
            acceptance_m=p["NAV_ACC_RAD"],
            stop_dwell_s=STOP_DWELL_S,
            lag=(LAG_K, LAG_TAU_S, LAG_BLEND, LAG_V_REF),
        )

    def corner_speed(
        self, f: Flight, turn_deg: float, len_in: float, len_out: float, v: float, accept_m: float
    ) -> float:
        """PX4's own rule (FlightTaskAuto): the lesser of the turn speed sqrt(MPC_ACC_HOR *
        MPC_XY_TRAJ_P * R * tan(alpha / 2)), alpha = 180 deg - turn, R = the acceptance radius,
        and the speed from which it can still stop within the next leg."""
        half = math.radians(180.0 - turn_deg) / 2.0
        v_turn = (
            math.inf
            if half >= math.pi / 2 - 1e-9
            else math.sqrt(f.accel * TRAJ_P * accept_m * math.tan(half))
        )
        b = 4.0 * f.accel * f.accel / f.jerk
        v_stop = 0.5 * (-b + math.sqrt(b * b + 8.0 * f.accel * len_out))
        return max(0.0, min(v, v_turn, v_stop))


#: Measured on the SIH quadrotor: 12 m/s requested, 9.85 m/s flown.
SIH_TOP_SPEED = 10.0
TRAJ_P = 0.5  # MPC_XY_TRAJ_P
CORNER_RAMP_S = 2.5
STOP_DWELL_S = 0.4  # beyond the hold, which PX4 counts from entering the acceptance radius
#: SIH's velocity loop against drag: a speed change costs LAG_K of it at first, recovered with
#: time constant LAG_TAU_S (0 -> 5 m/s: 3.4 m/s after 3 s, 4.5 after 10 s, 4.9 after 20 s).
LAG_K, LAG_TAU_S, LAG_BLEND = 0.6, 5.0, 0.45
#: ... but a setpoint below LAG_V_REF falls short in proportion (the real one follows a leg's
#: first second from a hover closely: 15 m from a hover in 5.7-6.2 s to the 2 m radius, 6 runs).
LAG_V_REF = 5.0
#: Takeoff (a single mission start): on the ground for 1.4 s after arming ("Takeoff detected"),
#: the motors ramp for the rest of MPC_TKO_RAMP_T, climb at MPC_TKO_SPEED to MPC_LAND_ALT1, then
#: at MPC_Z_V_AUTO_UP, level off slowly; the takeoff item is reached TAKEOFF_SETTLE_S later (the
#: real one, to 5 m: arming -> reached 7.6-9.5 s, mean 8.6 s, in 6 flights of 2026-12-16).
TAKEOFF_GROUND_S = 1.4
TAKEOFF_SETTLE_S = 0.85
#: What SIH flies of the vertical speeds asked (2026-12-16, two RTLs from 5 m to RTL_RETURN_ALT
#: 30 m and down): the RTL climb 2.0 and 2.4 m/s for MPC_Z_V_AUTO_UP 3, the descent above
#: MPC_LAND_ALT1 1.23 and 1.32 m/s for MPC_Z_V_AUTO_DN 1.5.
RTL_CLIMB_FLOWN = 0.73
DESCENT_FLOWN = 0.85
LAND_DETECT_S = 3.0  # touchdown -> "Landing detected" (the land detector's maybe-landed stages)
RTL_SETTLE_S = 1.0  # over home before the descent starts
REACHED_REPEAT_S = 10.0  # MISSION_ITEM_REACHED is re-sent at 1 Hz for this long


def _f32(v: float) -> float:
    import struct

    return struct.unpack("<f", struct.pack("<f", v))[0] if math.isfinite(v) else v


def _given(path: Path) -> Callable[[Autopilot], Path]:
    """A Fly task's planner for a path planned already."""
    return lambda _ap: path


def _land_speed(p: Mapping[str, float]) -> object:
    vd, vl, crawl = p["MPC_Z_V_AUTO_DN"] * DESCENT_FLOWN, p["MPC_LAND_SPEED"], p["MPC_LAND_CRWL"]
    a1, a2, a3 = p["MPC_LAND_ALT1"], p["MPC_LAND_ALT2"], p["MPC_LAND_ALT3"]

    def speed(h: float) -> float:
        """MPC_Z_V_AUTO_DN (as SIH flies it) above MPC_LAND_ALT1, linear to MPC_LAND_SPEED at
        MPC_LAND_ALT2, then MPC_LAND_SPEED, and MPC_LAND_CRWL below MPC_LAND_ALT3."""
        if h > a1:
            return vd
        if h > a2:
            return vl + (vd - vl) * (h - a2) / max(a1 - a2, 1e-6)
        if h > a3:
            return vl
        return crawl

    return speed


class _UntilInside(Fly):
    """Fly, done as soon as the vehicle is within `radius` of the end (the path keeps braking
    until the next manoeuvre replaces it)."""

    def step(self, ap: Autopilot, dt: float) -> bool:
        return super().step(ap, dt) or self.entered is not None


class Px4Autopilot(Autopilot):
    """PX4's navigator and commander as seen from the ground station."""

    def __init__(self, *a: object, **kw: object) -> None:
        self.log_open = False
        self.detected_landed = True
        self.landed_at: float | None = None
        self.mission_land = False
        self.mode_before_land = Mode.HOLD
        self.reached_at = -1e9
        self.reached_last_send = -1e9
        super().__init__(*a, **kw)  # type: ignore[arg-type]

    def readiness_timeline(self) -> Iterable[Step]:
        stamp = datetime.datetime.now().strftime("%Y-%m-%d/%H_%M_%S")
        return [
            Step(0.0, set={"gps_fix": 3, "satellites": 10, "estimator_flags": 0x0}),
            Step(1.6, (f"[logger] ./log/{stamp}.ulg",), {"log": True}),
            Step(3.0, set={"initialised": True}),
            Step(self.p.ready_s, set={"armable": True, "estimator_flags": 0xE5}),
            Step(4.7, set={"home": True}),
            Step(10.0, set={"estimator_flags": 0x3FF}),
        ]

    def apply_readiness(self, step: object) -> None:
        super().apply_readiness(step)
        if self.status.get("log"):
            self.log_open = True

    # -- modes -----------------------------------------------------------------------------------

    def set_mode(self, mode: Mode) -> int:
        if not self.p.supports(mode):
            return M.MAV_RESULT_UNSUPPORTED
        if mode == self.mode and mode != Mode.MISSION:
            return M.MAV_RESULT_ACCEPTED
        if mode == Mode.MISSION and self.mode == Mode.MISSION:
            return M.MAV_RESULT_ACCEPTED  # a repeated request does not restart anything
        if mode == Mode.LAND:
            self.mode_before_land = self.mode
        self.set_mode_value(mode)
        s = self.model.state
        if mode == Mode.MISSION:
            if self.armed:
                self.begin_mission()
        elif mode == Mode.RTL:
            if self.armed and not s.on_ground:
                self.do(self.rtl_tasks())
        elif mode == Mode.LAND:
            if self.armed and not s.on_ground:
                self.do([self.brake(), *self.land_tasks()])
        elif mode == Mode.TAKEOFF:
            if self.armed:
                alt = self.params.get("MIS_TAKEOFF_ALT")
                self.do(
                    [*self.takeoff_tasks(None, alt), Call(lambda: self.set_mode_value(Mode.HOLD)), Forever()]
                )
        elif self.armed and not s.on_ground:
            self.do([self.brake(), Forever()])
        return M.MAV_RESULT_ACCEPTED

    def begin_mission(self) -> None:
        """Start (or resume) the mission from the current item; armed and in MISSION mode."""
        items = self.mission_items()
        if not items:
            return
        if self.run.state == M.MISSION_STATE_COMPLETE and not self.model.state.on_ground:
            self.do([self.brake(), Forever()])
            return
        self.run.state = M.MISSION_STATE_ACTIVE
        self.run.leg_from = None
        self.mission_land = False
        self.info("Executing Mission")
        self.dirty.add("MISSION_CURRENT")
        self.start_mission_items()

    # -- arming ----------------------------------------------------------------------------------

    def arm_refusal(self, mode: Mode | None = None) -> tuple[str, ...] | None:
        """None if arming would pass now, else the texts PX4 sends with its refusal."""
        mode = self.mode if mode is None else mode
        if not self.status.get("initialised"):
            return ()
        if not self.status.get("armable") or mode in (Mode.RTL, Mode.LAND):
            return ("Arming denied: Resolve system health failures first",)
        return None

    def arm(self, force: bool, text: str = "Armed by external command") -> int:
        if self.armed:
            return M.MAV_RESULT_ACCEPTED
        refusal = None if force else self.arm_refusal()
        if refusal is not None:
            for msg in refusal:
                self.text(M.MAV_SEVERITY_CRITICAL, msg)
            return M.MAV_RESULT_TEMPORARILY_REJECTED
        self.armed_now()
        self.info(text)
        if not self.log_open:
            self.log_open = True
            self.info(f"[logger] ./log/{datetime.datetime.now().strftime('%Y-%m-%d/%H_%M_%S')}.ulg")
        if self.mode == Mode.MISSION:
            self.begin_mission()
        return M.MAV_RESULT_ACCEPTED

    def disarm_refused(self) -> int:
        return M.MAV_RESULT_DENIED

    def disarm_text(self) -> str:
        return "Disarmed by external command"

    def after_disarm(self) -> None:
        """After a landing PX4 goes back to an earlier mode: Hold after an RTL, the mission after
        a mission LAND item, and after LAND mode the mode before it if that was the mission."""
        self.log_open = False
        if self.mode == Mode.RTL:
            self.set_mode_value(Mode.HOLD)
        elif self.mode == Mode.LAND:
            self.set_mode_value(Mode.MISSION if self.mode_before_land == Mode.MISSION else Mode.HOLD)

    def auto_disarm(self) -> None:
        if self.climbing or not self.model.state.on_ground:
            return
        if not self.took_off:
            if self.t - self.armed_at >= self.params.get("COM_DISARM_PRFLT") > 0:
                self.disarm(True, "Disarmed by auto preflight disarming")
            return
        if self.landed_at is None:
            return
        wait = 0.1 if self.mission_land else self.params.get("COM_DISARM_LAND")
        if self.t - self.landed_at >= wait:
            self.disarm(True, "Disarmed by landing")

    # -- mission items ---------------------------------------------------------------------------

    def item_starting(self, it: MissionItem) -> None:
        if it.command == NAV_TAKEOFF:
            self.info(f"Climb to {it.z:.1f} meters above home")

    def nav_item_done(self, it: MissionItem) -> None:
        if it.command == NAV_TAKEOFF:
            self.climbing = False
            self.dirty.add("EXTENDED_SYS_STATE")
        self.reached(it.seq)

    def reached_sent(self, seq: int | None) -> None:
        """PX4 repeats the last reached item at 1 Hz for a while."""
        self.reached_at = self.reached_last_send = self.t

    def ground_start(self, it: MissionItem) -> None:
        """A mission started on the ground without a takeoff item: PX4 climbs first, to the
        first waypoint's altitude (at least MIS_TAKEOFF_ALT)."""
        alt = max(self.item_target(it)[2] - self.home_enu()[2], self.params.get("MIS_TAKEOFF_ALT"))
        self.info(f"Climb to {alt:.1f} meters above home")
        self.do([*self.takeoff_tasks(None, alt + self.home_enu()[2]), Call(lambda: self.start_nav(it))])

    def mission_rtl(self, it: MissionItem) -> None:
        """An RTL item ends the mission: PX4 reports it reached and switches to RTL mode."""
        self.reached(it.seq)
        self.info("Mission finished, loitering")
        self.run.state = M.MISSION_STATE_COMPLETE
        self.set_mode_value(Mode.RTL)
        self.do(self.rtl_tasks())

    def mission_complete(self) -> None:
        super().mission_complete()
        self.run.seq = max(0, len(self.mission_items()) - 1)
        if self.model.state.on_ground:
            self.info("Mission finished, landed")
        else:
            self.info("Mission finished, loitering")
            self.do([self.brake(), Forever()])

    def waypoint_tasks(self, it: MissionItem) -> list[Task]:
        """A fly-through waypoint inside the acceptance radius of the previous one counts as
        reached at once (PX4 switches waypoints on entering the radius)."""
        target = self.item_target(it)
        start = self.run.leg_from
        if (
            start is not None
            and it.command == NAV_WAYPOINT
            and self.hold_time(it) <= 0
            and math.hypot(target[0] - start[0], target[1] - start[1]) < self.acceptance(it)
        ):
            nxt = self.next_nav(it.seq)
            if nxt is not None and nxt.command == NAV_WAYPOINT:
                return [Call(lambda: self.nav_done(it))]
        return super().waypoint_tasks(it)

    def stop_tasks(self, fly: Fly, hold: float) -> list[Task]:
        return [HoldFrom(fly, hold + self.fl.stop_dwell_s)]

    def _ends_here(self, it: MissionItem) -> bool:
        """A waypoint without a hold whose next nav item is an RTL, or a LAND within its acceptance
        radius (the real one reports it reached on entering the radius before either: 5.7-6.2 s
        for 15 m from a hover in both cases, 6 runs)."""
        nxt = self.next_nav(it.seq)
        if it.command != NAV_WAYPOINT or self.hold_time(it) > 0 or nxt is None:
            return False
        if nxt.command == NAV_RTL:
            return True
        if nxt.command != NAV_LAND:
            return False
        a, b = self.item_target(it), self.item_target(nxt)
        return math.hypot(a[0] - b[0], a[1] - b[1]) <= self.acceptance(it)

    def start_nav(self, it: MissionItem) -> None:
        """The real PX4 (fidelity flights, LAND end) reports such a waypoint reached as it enters
        the acceptance radius and starts the LAND descent at once (landed state LANDING within
        0.2 s, 6 runs), still closing on the land point at ~1 m/s; it does not come to rest and
        settle first."""
        if it.command == NAV_LAND:
            self.mission_land = True
            target = self.item_target(it)
            s = self.model.state
            if math.hypot(target[0] - s.e, target[1] - s.n) <= self.acceptance(it) + 0.5:
                land = self.land_tasks(drift_to=(target[0], target[1]), drift_speed=s.ground_speed)
                self.do([*land, Call(lambda: self.nav_done(it))])
                return
        if it.command == NAV_WAYPOINT and not self.model.state.on_ground and self._ends_here(it):
            target = self.item_target(it)
            fly = _UntilInside(lambda ap: ap.path_to(target, 0.0), self.acceptance(it))
            self.run.leg_from = (target[0], target[1])
            self.do([fly, Call(lambda: self.nav_done(it))])
            return
        super().start_nav(it)

    def acceptance(self, it: MissionItem) -> float:
        if it.command == NAV_WAYPOINT and math.isfinite(it.param2) and it.param2 > 0:
            return it.param2
        return self.fl.acceptance_m

    # -- takeoff, RTL, landing -------------------------------------------------------------------

    def takeoff_tasks(self, it: MissionItem | None, alt_u: float) -> list[Task]:
        p = self.params.values()
        v_tko, v_up, alt1 = p["MPC_TKO_SPEED"], p["MPC_Z_V_AUTO_UP"], p["MPC_LAND_ALT1"]
        ramp_t = p["MPC_TKO_RAMP_T"]
        on_ground = self.model.state.on_ground

        def climb() -> list[Path]:
            """From the ground: MPC_TKO_SPEED up to MPC_LAND_ALT1 (ramped in over MPC_TKO_RAMP_T),
            then MPC_Z_V_AUTO_UP, each speed change gentle (LEVEL_OFF_ACCEL)."""
            s = self.model.state
            low = min(alt_u, max(s.u, alt1))

            def rule(v0: float, v1: float, _pk: float) -> float:
                return ramp_t if v0 <= 0 else max(abs(v1 - v0) / LEVEL_OFF_ACCEL, 0.5)

            legs: list[tuple[float, float, float, float, float]] = []
            if low > s.u + 0.05 and on_ground:
                legs.append((s.u, low, 0.0, v_tko if alt_u > low else 0.0, v_tko))
            rest_from = low if legs else s.u
            if alt_u > rest_from + 0.05:
                legs.append((rest_from, alt_u, v_tko if legs else 0.0, 0.0, v_up))
            return [
                Path((s.e, s.n, u0), (s.e, s.n, u1), plan(u1 - u0, vin, vout, vmax, rule, LEVEL_OFF_JERK))
                for u0, u1, vin, vout, vmax in legs
            ]

        def start_climb() -> None:
            self.climbing = True
            self.dirty.add("EXTENDED_SYS_STATE")
            if on_ground:
                self.info("Takeoff detected")
            # Right after this call (tasks[0]), before whatever the caller queued after the
            # takeoff (a mission started on the ground flies its first waypoint after the climb).
            steps: list[Task] = [*(Fly(_given(pth)) for pth in climb()), Wait(TAKEOFF_SETTLE_S), Call(done)]
            for k, step in enumerate(steps, start=1):
                self.tasks.insert(k, step)

        def done() -> None:
            self.climbing = False
            self.dirty.add("EXTENDED_SYS_STATE")
            if it is None:
                return
            # PX4 then flies to the takeoff item's lat/lon (the tool puts it at home).
            e, n, _ = self.item_target(it)
            s = self.model.state
            if math.hypot(e - s.e, n - s.n) > self.fl.acceptance_m:
                fly = Fly(lambda ap: ap.path_to((e, n, ap.model.state.u)), self.fl.acceptance_m)
                self.do([fly, *self.stop_tasks(fly, 0.0), Call(lambda: self.nav_done(it))])
            else:
                self.nav_done(it)

        tasks: list[Task] = []
        if on_ground:
            tasks.append(Wait(TAKEOFF_GROUND_S, hover=False))
        tasks.append(Call(start_climb))
        return tasks

    def rtl_tasks(self) -> list[Task]:
        p = self.params.values()
        home = self.home_enu()
        s = self.model.state
        rtl_u = max(s.u, p["RTL_RETURN_ALT"] + home[2])
        alt_amsl = round(self.frame.origin.alt + rtl_u)
        self.info("Returning to launch")
        self.info(f"RTL: start return at {alt_amsl} m ({round(rtl_u - home[2])} m above destination)")
        cruise, climb = p["MPC_XY_CRUISE"], self.fl.climb * RTL_CLIMB_FLOWN
        return [
            self.brake(),
            Fly(lambda ap: ap.vertical_to(rtl_u, climb) if rtl_u > ap.model.state.u + 0.05 else None),
            Fly(lambda ap: ap.path_to((home[0], home[1], rtl_u), 0.0, cruise)),
            Wait(RTL_SETTLE_S + p["RTL_LAND_DELAY"]),
            Call(lambda: self.info("RTL: land at destination")),
            *self.land_tasks(),
        ]

    def land_tasks(self, drift_to: tuple[float, float] | None = None, drift_speed: float = 0.0) -> list[Task]:
        p = self.params.values()
        return [Land(_land_speed(p), p["MPC_ACC_DOWN_MAX"], drift_to, drift_speed)]  # type: ignore[arg-type]

    def step(self, dt: float) -> None:
        super().step(dt)
        if (
            self.run.reached is not None
            and self.t - self.reached_at < REACHED_REPEAT_S
            and self.t - self.reached_last_send >= 1.0
        ):
            self.reached_last_send = self.t
            self.send(M.MAVLink_mission_item_reached_message(self.run.reached))

    def landed(self) -> None:
        """Touchdown: the land detector confirms after LAND_DETECT_S."""
        self.detected_landed = False
        t_touch = self.t

        def detect() -> None:
            if not self.armed or not self.model.state.on_ground:
                return
            self.detected_landed = True
            self.landed_at = self.t
            self.dirty.add("EXTENDED_SYS_STATE")
            self.info("Landing detected")
            if self.mode == Mode.MISSION and self.mission_land:
                self.run.state = M.MISSION_STATE_COMPLETE
                self.info("Mission finished, landed")
                self.reached(self.run.seq)
            elif self.mode == Mode.LAND and self.run.state == M.MISSION_STATE_ACTIVE:
                self.run.state = M.MISSION_STATE_COMPLETE
            self.dirty.add("MISSION_CURRENT")

        self.landed_at = None
        self.tasks.clear()
        self.tasks.append(Wait(max(0.0, LAND_DETECT_S - (self.t - t_touch)), hover=False))
        self.tasks.append(Call(detect))
        self.tasks.append(Forever())
        self._start_task()

    def landed_state(self) -> int:
        if self.model.state.on_ground and self.armed and self.took_off and not self.detected_landed:
            return M.MAV_LANDED_STATE_LANDING
        return super().landed_state()

    def lifted_off(self) -> None:
        self.detected_landed = False
        self.landed_at = None

    # -- commands --------------------------------------------------------------------------------

    def dialect_command(self, c: Command) -> int:
        p, k = c.params, c.command
        if k == M.MAV_CMD_MISSION_START:
            if _int(p[0]) > 0:
                self.run.seq = _int(p[0])
            if not self.armed:
                if self.arm_refusal() is not None:
                    return M.MAV_RESULT_TEMPORARILY_REJECTED
                self.set_mode_value(Mode.MISSION)
                return self.arm(False, "Armed by mission start")
            if self.mode != Mode.MISSION:
                return self.set_mode(Mode.MISSION)
            return M.MAV_RESULT_ACCEPTED
        if k == M.MAV_CMD_NAV_TAKEOFF:
            if not self.armed:
                return M.MAV_RESULT_TEMPORARILY_REJECTED
            alt = self.params.get("MIS_TAKEOFF_ALT") + self.home_enu()[2]
            if math.isfinite(p[6]):
                alt = p[6] - self.frame.origin.alt  # PX4: param7 is AMSL
            self.set_mode_value(Mode.TAKEOFF)
            self.do([*self.takeoff_tasks(None, alt), Call(lambda: self.set_mode_value(Mode.HOLD)), Forever()])
            return M.MAV_RESULT_ACCEPTED
        if k == M.MAV_CMD_NAV_LAND:
            return self.set_mode(Mode.LAND)
        if k == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self.set_mode(Mode.RTL)
        if k == M.MAV_CMD_DO_PAUSE_CONTINUE:
            return self.set_mode(Mode.HOLD if _int(p[0]) == 0 else Mode.MISSION)
        if k == M.MAV_CMD_DO_REPOSITION:
            return self._reposition(c)
        return M.MAV_RESULT_UNSUPPORTED

    def _reposition(self, c: Command) -> int:
        p = c.params
        if not self.armed or self.model.state.on_ground:
            return M.MAV_RESULT_TEMPORARILY_REJECTED
        s = self.model.state
        e, n = s.e, s.n
        if math.isfinite(p[4]) and math.isfinite(p[5]) and (p[4] or p[5]):
            e, n, _ = self.enu(p[4], p[5], 0.0)
        u = s.u if not math.isfinite(p[6]) else p[6] - self.frame.origin.alt
        if p[0] > 0:
            self.speed_override = p[0]
        self.set_mode_value(Mode.HOLD)
        self.do([self.brake(), Fly(lambda ap: ap.path_to((e, n, u))), Forever()])
        return M.MAV_RESULT_ACCEPTED

    # -- what telemetry reports ------------------------------------------------------------------

    def mission_current(self) -> tuple[int, int, int, int]:
        n = len(self.mission_items())
        mode = 1 if self.mode in (Mode.MISSION, Mode.LAND) else 2
        if n == 0:
            return 0, 65535, M.MISSION_STATE_NO_MISSION, 1 if self.mode == Mode.MISSION else 2
        state = self.run.state
        if state != M.MISSION_STATE_COMPLETE:
            if self.mode in (Mode.MISSION, Mode.LAND):  # PX4 counts AUTO.LAND as mission-like
                state = M.MISSION_STATE_ACTIVE
            elif state == M.MISSION_STATE_ACTIVE:
                state = M.MISSION_STATE_PAUSED
        return self.run.seq, n, state, mode

    def sensors(self) -> tuple[int, int, int]:
        """SYS_STATUS bits as the SIH build reports them once ready (PX4 never marks the
        PREARM_CHECK bit present, it only sets its health bit); GPS and pre-arm unhealthy before."""
        health = SENSORS_HEALTH
        if not self.status.get("armable"):
            health &= ~M.MAV_SYS_STATUS_SENSOR_GPS
        if self.arm_refusal() is not None:
            health &= ~M.MAV_SYS_STATUS_PREARM_CHECK
        return SENSORS_PRESENT, SENSORS_ENABLED, health


#: SYS_STATUS present / enabled / health of the SIH quadrotor once ready (read from the real one).
SENSORS_PRESENT, SENSORS_ENABLED, SENSORS_HEALTH = 0x0300402F, 0x0301402F, 0x1320C83F
LEVEL_OFF_ACCEL = 0.5  # m/s² of the gentle vertical speed changes after the takeoff ramp
LEVEL_OFF_JERK = 4.0  # m/s³ (MPC_JERK_AUTO)
