"""ArduCopter 4.7.0-dev (master of 2025-10-24, SITL "+" frame) as it answers over MAVLink.

Every rule here was observed on the real ArduCopter SITL in ../shared/sitl (probe runs of
2026-12-16); where the simulator does less, the README's "Known differences" says so.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import replace
from typing import ClassVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .autopilot import Autopilot, Call, Command, Fly, Forever, Land, Task, Wait, _int
from .flight_model import Geo
from .mission_protocol import MissionItem
from .params import INT8, INT16, INT32, REAL32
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
    RALLY,
    RALLY_POINT,
    Flight,
    Mode,
    Personality,
    Rejection,
    Step,
    Stream,
    interp,
)
from .profile import scurve, stop_to_stop_peak

M = mavlink

#: A curated subset of ArduCopter's 1354 parameters: names, defaults and wire types of the SITL.
PARAMS: dict[str, tuple[float, int]] = {
    "WPNAV_SPEED": (1000.0, REAL32), "WPNAV_ACCEL": (250.0, REAL32), "WPNAV_ACCEL_Z": (100.0, REAL32),
    "WPNAV_SPEED_UP": (250.0, REAL32), "WPNAV_SPEED_DN": (150.0, REAL32), "WPNAV_RADIUS": (200.0, REAL32),
    "WPNAV_JERK": (1.0, REAL32), "WPNAV_ACCEL_C": (0.0, REAL32), "LAND_SPEED": (50.0, INT16),
    "LAND_SPEED_HIGH": (0.0, INT16), "LAND_ALT_LOW": (1000.0, INT16), "RTL_ALT": (1500.0, INT32),
    "RTL_SPEED": (0.0, INT16), "RTL_ALT_FINAL": (0.0, INT16), "RTL_LOIT_TIME": (5000.0, INT32),
    "RTL_CLIMB_MIN": (0.0, INT16), "RTL_CONE_SLOPE": (3.0, REAL32), "PILOT_SPEED_UP": (250.0, INT16),
    "PILOT_SPEED_DN": (0.0, INT16), "PILOT_TKOFF_ALT": (0.0, REAL32), "WP_YAW_BEHAVIOR": (2.0, INT8),
    "ANGLE_MAX": (3000.0, INT16), "DISARM_DELAY": (10.0, INT8), "AUTO_OPTIONS": (0.0, INT32),
    "PSC_JERK_XY": (5.0, REAL32), "PSC_JERK_Z": (5.0, REAL32), "ATC_SLEW_YAW": (6000.0, REAL32),
    "ATC_ACCEL_Y_MAX": (27000.0, REAL32), "LOIT_SPEED": (1250.0, REAL32), "MIS_TOTAL": (1.0, INT16),
    "MIS_OPTIONS": (0.0, INT16), "MIS_RESTART": (0.0, INT8), "RALLY_TOTAL": (0.0, INT8),
    "RALLY_LIMIT_KM": (0.3, REAL32), "RALLY_INCL_HOME": (1.0, INT8), "MAV_SYSID": (1.0, INT16),
    "MAV_GCS_SYSID": (255.0, INT16), "ARMING_CHECK": (1.0, INT32), "FS_THR_ENABLE": (1.0, INT8),
    "FS_GCS_ENABLE": (0.0, INT8), "SIM_SPEEDUP": (1.0, REAL32), "FENCE_ENABLE": (0.0, INT8),
    "FENCE_TYPE": (7.0, INT8), "FENCE_ACTION": (1.0, INT8), "FENCE_ALT_MAX": (100.0, REAL32),
    "FENCE_ALT_MIN": (-10.0, REAL32), "FENCE_RADIUS": (150.0, REAL32), "FENCE_MARGIN": (2.0, REAL32),
    "FENCE_TOTAL": (0.0, INT8), "FENCE_AUTOENABLE": (0.0, INT8), "FENCE_OPTIONS": (0.0, INT16),
    "FENCE_NTF_FREQ": (1.0, REAL32), "FRAME_CLASS": (1.0, INT8), "FRAME_TYPE": (0.0, INT8),
    "BATT_CAPACITY": (3300.0, INT32), "BATT_MONITOR": (4.0, INT8), "FLTMODE1": (7.0, INT8),
    "FLTMODE_CH": (5.0, INT8), "STAT_RUNTIME": (0.0, INT32), "STAT_FLTTIME": (0.0, INT32),
    "STAT_BOOTCNT": (1.0, INT16), "FORMAT_VERSION": (120.0, INT16),
}  # fmt: skip

_MODES: dict[Mode, int] = {
    Mode.STABILIZE: 0, Mode.ACRO: 1, Mode.ALTCTL: 2, Mode.MISSION: 3, Mode.GUIDED: 4, Mode.HOLD: 5,
    Mode.RTL: 6, Mode.CIRCLE: 7, Mode.LAND: 9, Mode.POSHOLD: 16, Mode.BRAKE: 17, Mode.SMART_RTL: 21,
}  # fmt: skip
_NAMES = {Mode.ALTCTL: "ALT_HOLD", Mode.MISSION: "AUTO", Mode.HOLD: "LOITER"}
#: Modes the pilot flies with the sticks; SITL's RC throttle sits at minimum, so in the air they
#: descend and land ("SIM Hit ground at 2.49 m/s" in LOITER).
_PILOT = frozenset({Mode.STABILIZE, Mode.ACRO, Mode.ALTCTL, Mode.HOLD, Mode.POSHOLD})
_NOT_ARMABLE = frozenset({Mode.MISSION, Mode.RTL, Mode.LAND, Mode.BRAKE, Mode.SMART_RTL, Mode.CIRCLE})
_NEEDS_POSITION = frozenset({Mode.GUIDED, Mode.HOLD, Mode.POSHOLD, Mode.MISSION, Mode.RTL, Mode.CIRCLE,
                             Mode.BRAKE, Mode.SMART_RTL})  # fmt: skip

#: AP_Mission's names, used in "Mission: N <name>".
_TYPE_NAMES = {
    16: "WP", 17: "LoitUnlim", 18: "LoitTurns", 19: "LoitTime", 20: "RTL", 21: "Land", 22: "Takeoff",
    82: "SplineWP", 92: "GuidedEnable", 93: "Delay", 112: "CondDelay", 114: "CondDist", 115: "CondYaw",
    177: "Jump", 178: "ChangeSpeed", 179: "SetHome", 181: "SetRelay", 183: "SetServo", 189: "LandStart",
    201: "SetROI", 202: "DigiCamCfg", 203: "DigiCamCtrl", 205: "MountControl", 206: "SetCamTrigDst",
    207: "FenceEnable", 208: "Parachute", 211: "Gripper", 212: "AutoTuneEnable", 218: "AuxFunction",
    222: "GuidedLimits", 1000: "GimbalPitchYaw", 2000: "ImageStartCapture", 2001: "ImageStopCapture",
    2500: "VideoStartCapture", 2501: "VideoStopCapture", 42600: "Winch",
}  # fmt: skip
#: Commands stored with a location (x, y, z): their frame is kept (6 -> 3, 5 -> 0, 11 -> 10).
_LOCATION = frozenset({16, 17, 18, 19, 21, 22, 30, 31, 82, 84, 85, 189, 195, 201})
_P4_NAN_OK = frozenset({16, 17, 21, 22})

_REQUESTABLE = (
    "SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT", "MISSION_CURRENT", "VFR_HUD", "BATTERY_STATUS",
    "HOME_POSITION", "EXTENDED_SYS_STATE", "EKF_STATUS_REPORT", "ATTITUDE", "LOCAL_POSITION_NED",
    "SYSTEM_TIME", "AHRS", "AHRS2", "POWER_STATUS", "MEMINFO", "NAV_CONTROLLER_OUTPUT",
    "SERVO_OUTPUT_RAW", "RC_CHANNELS", "RAW_IMU", "SCALED_IMU2", "SCALED_IMU3", "SCALED_PRESSURE",
    "SCALED_PRESSURE2", "SIMSTATE", "WIND", "TERRAIN_REPORT", "VIBRATION", "ESC_TELEMETRY_1_TO_4",
    "TERRAIN_REQUEST", "ATTITUDE_QUATERNION", "ALTITUDE", "TIMESYNC",
)  # fmt: skip
_USED = frozenset({"SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT", "MISSION_CURRENT", "VFR_HUD",
                   "BATTERY_STATUS", "HOME_POSITION", "EXTENDED_SYS_STATE", "EKF_STATUS_REPORT",
                   "SYSTEM_TIME", "HEARTBEAT", "TIMESYNC"})  # fmt: skip


def _id(name: str) -> int:
    return int(getattr(M, f"MAVLINK_MSG_ID_{name}"))


#: REQUEST_DATA_STREAM groups (ArduCopter's SRn_ / MAVn_ stream sets).
DATA_STREAMS: dict[int, tuple[str, ...]] = {
    M.MAV_DATA_STREAM_RAW_SENSORS: ("RAW_IMU", "SCALED_IMU2", "SCALED_IMU3", "SCALED_PRESSURE",
                                    "SCALED_PRESSURE2"),
    M.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "POWER_STATUS", "MEMINFO", "MISSION_CURRENT",
                                        "GPS_RAW_INT", "NAV_CONTROLLER_OUTPUT"),
    M.MAV_DATA_STREAM_RC_CHANNELS: ("SERVO_OUTPUT_RAW", "RC_CHANNELS"),
    M.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    M.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE", "SIMSTATE", "AHRS2"),
    M.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    M.MAV_DATA_STREAM_EXTRA3: ("AHRS", "SYSTEM_TIME", "WIND", "TERRAIN_REPORT", "BATTERY_STATUS",
                               "EKF_STATUS_REPORT", "VIBRATION", "ESC_TELEMETRY_1_TO_4"),
}  # fmt: skip

#: Turn angle (deg) -> speed at a fly-through waypoint (m/s), measured with WPNAV_ACCEL 250 and
#: WPNAV_JERK 1; the same at 5, 8 and 10 m/s cruise within 0.2 m/s.
CORNER_TABLE = (
    (0.0, 99.0), (15.0, 9.0), (20.0, 8.6), (30.0, 7.5), (40.0, 6.2), (45.0, 5.8), (60.0, 4.4),
    (75.0, 3.7), (80.0, 3.4), (90.0, 2.9), (100.0, 2.55), (105.0, 2.4), (120.0, 1.8), (135.0, 1.35),
    (150.0, 0.86), (165.0, 0.44), (170.0, 0.31), (180.0, 0.0),
)  # fmt: skip
TAKEOFF_SPOOL_S = 3.4  # arm / MISSION_START -> the climb begins (landed state TAKEOFF)
TAKEOFF_SETTLE_S = 0.4  # at altitude before the takeoff item completes
STOP_DWELL_S = 0.7  # at rest at a stop waypoint before its hold timer starts
SHORT_LEG_FLOOR = 0.65  # a leg takes at least 0.65 x its own stop-to-stop S-curve
RTL_SETTLE_S = 0.5  # over home before the RTL loiter time starts
LAND_START_DELAY_S = 1.3  # LAND (mode or item) holds this long before it descends
LAND_DETECT_S = 1.75  # "SIM Hit ground" -> landed state ON_GROUND
DISARM_AFTER_LAND_S = 0.25  # landed -> "Disarming motors"


class ArduCopter(Personality):
    name = "ardupilot"
    mav_autopilot = M.MAV_AUTOPILOT_ARDUPILOTMEGA
    boot_mode = Mode.STABILIZE
    home_in_mission = True
    params = PARAMS
    param_bytewise = False
    flight_sw_version = 0x04070000
    capabilities = 0xFBEF
    streams: ClassVar[dict[int, Stream]] = {
        _id("HEARTBEAT"): Stream(1.0),
        _id("TIMESYNC"): Stream(0.1),
        **{_id(n): Stream(0.0, used=n in _USED) for n in _REQUESTABLE if n != "TIMESYNC"},
    }
    ready_s = 41.54  # EKF using GPS: position modes armable
    interval_failed: frozenset[int] = frozenset()
    interval_denied = frozenset({_id("STATUSTEXT")})
    interval_unknown_result = M.MAV_RESULT_DENIED
    data_streams = DATA_STREAMS
    heartbeat_interval_fixed = False
    ack_set_mode_message = True
    partial_write = True

    # -- modes and heartbeat ---------------------------------------------------------------------

    def custom_mode(self, mode: Mode) -> int:
        return _MODES[mode]

    def mode_from_custom(self, custom_mode: int) -> Mode | None:
        return next((m for m, n in _MODES.items() if n == custom_mode), None)

    def mode_from_params(self, p2: float, p3: float) -> Mode | None:
        return self.mode_from_custom(int(p2)) if math.isfinite(p2) else None

    def supports(self, mode: Mode) -> bool:
        return mode in _MODES

    def mode_name(self, mode: Mode) -> str:
        return _NAMES.get(mode, mode.value)

    def base_mode(self, mode: Mode, armed: bool) -> int:
        """81 in STABILIZE, 89 in the other modes (GUIDED flag), + 128 armed."""
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
        base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if mode not in (Mode.STABILIZE, Mode.ACRO):
            base |= M.MAV_MODE_FLAG_GUIDED_ENABLED
        return base | (M.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)

    def system_status(self, ap: Autopilot) -> int:
        """BOOT until initialised, then STANDBY on the ground and ACTIVE once it leaves it."""
        if not ap.status.get("initialised"):
            return M.MAV_STATE_BOOT
        return (
            M.MAV_STATE_STANDBY if ap.landed_state() == M.MAV_LANDED_STATE_ON_GROUND else M.MAV_STATE_ACTIVE
        )

    @staticmethod
    def statustext_chunks(msg: str) -> Iterable[tuple[int, int, bytes]]:
        return [(0, 0, msg.encode()[:50])]

    # -- mission storage -------------------------------------------------------------------------

    def max_items(self, mission_type: int) -> int:
        return {MISSION: 650, FENCE: 70, RALLY: 46}[mission_type]

    def check_count(self, status: Mapping[str, object], mission_type: int, count: int) -> Rejection | None:
        if mission_type == MISSION and not status.get("mission_store"):
            return Rejection(M.MAV_MISSION_NO_SPACE, ("Only 0 items are supported",))
        n = self.max_items(mission_type)
        if count > n:
            return Rejection(M.MAV_MISSION_NO_SPACE, (f"Only {n} items are supported",))
        return None

    def request_int(self, int_mode: bool) -> bool:
        return False  # always MISSION_REQUEST, whatever the ground station answers with

    def out_of_sequence_ack(self) -> int | None:
        """MissionItemProtocol::handle_mission_item answers an item it did not ask for with
        INVALID_SEQUENCE and keeps the upload: its next request is the periodic re-send (seen on
        the real SITL; a ground station that takes the ACK as the end leaves it to time out)."""
        return M.MAV_MISSION_INVALID_SEQUENCE

    def item_texts(self, msg_type: str, mission_type: int) -> tuple[str, ...]:
        """Warned once per link (ArduPilot's GCS_MAVLINK keeps a flag)."""
        if msg_type == "MISSION_ITEM" and mission_type == MISSION and not self._warned_item:
            self._warned_item = True
            return ("got MISSION_ITEM; GCS should send MISSION_ITEM_INT",)
        return ()

    def request_texts(self, msg_type: str) -> tuple[str, ...]:
        if msg_type == "MISSION_REQUEST" and not self._warned_request:
            self._warned_request = True
            return ("got MISSION_REQUEST; use MISSION_REQUEST_INT!",)
        return ()

    _warned_item = False
    _warned_request = False

    def committed_texts(self, mission_type: int) -> tuple[str, ...]:
        return {MISSION: ("Flight plan received",), FENCE: ("Fence Indexed OK",)}.get(mission_type, ())

    @staticmethod
    def e7_degrees(deg: float) -> int:
        """AP_Mission: mav_cmd.x = packet.x * 1.0e7f (single precision, truncated to int)."""
        return int(_f32(_f32(deg) * _f32(1e7)))

    @staticmethod
    def float_degrees(e7: int) -> float:
        """AP_Mission: item.x = item_int.x * 1.0e-7f, in single precision throughout."""
        return _f32(_f32(float(e7)) * _f32(1e-7))

    def texts_before_ack(self, mission_type: int) -> bool:
        """ "Flight plan received" comes before the MISSION_ACK, "Fence Indexed OK" after it."""
        return mission_type == MISSION

    def clear_result(self, mission_type: int) -> int:
        return M.MAV_MISSION_UNSUPPORTED if mission_type == M.MAV_MISSION_TYPE_ALL else M.MAV_MISSION_ACCEPTED

    def check_item(self, item: MissionItem) -> Rejection | None:
        """AP_Mission: NaN in params 1-3 always refused, in param 4 except for the nav commands
        that take a yaw; location commands need a valid latitude and a finite altitude."""
        cmd, frame = item.command, item.frame
        if item.mission_type == FENCE:
            if cmd not in FENCE_VERTICES | FENCE_CIRCLES | {M.MAV_CMD_NAV_FENCE_RETURN_POINT}:
                return Rejection(M.MAV_MISSION_UNSUPPORTED)
            if frame not in (0, 3, 5, 6):
                return Rejection(M.MAV_MISSION_UNSUPPORTED_FRAME)
            if math.isnan(item.param1):
                return Rejection(
                    M.MAV_MISSION_ERROR,
                    log="fence item with NaN param1: the real ArduCopter SITL aborts here (FPE)",
                )
            return None
        if item.mission_type == RALLY:
            return None if cmd == RALLY_POINT else Rejection(M.MAV_MISSION_UNSUPPORTED)
        if cmd not in _TYPE_NAMES or cmd in (0, 1):
            return Rejection(M.MAV_MISSION_UNSUPPORTED)
        for i, v in enumerate((item.param1, item.param2, item.param3, item.param4)):
            if math.isinf(v) or (math.isnan(v) and not (i == 3 and cmd in _P4_NAN_OK)):
                return Rejection(M.MAV_MISSION_INVALID_PARAM1 + i)
        if cmd in _LOCATION:
            if abs(item.x) > 900_000_000:
                return Rejection(M.MAV_MISSION_INVALID_PARAM5_X)
            if abs(item.y) > 1_800_000_000:
                return Rejection(M.MAV_MISSION_INVALID_PARAM6_Y)
            if not math.isfinite(item.z) or abs(item.z) >= 83_000:
                return Rejection(M.MAV_MISSION_INVALID_PARAM7)
            if frame not in (0, 2, 3, 5, 6, 10, 11):
                return Rejection(M.MAV_MISSION_UNSUPPORTED_FRAME)
        elif frame not in (0, 2, 3, 5, 6, 10, 11):
            return Rejection(M.MAV_MISSION_UNSUPPORTED_FRAME)
        return None

    def check_upload(self, mission_type: int, items: list[MissionItem]) -> Rejection | None:
        """The fence is validated and indexed as a whole: vertex counts must match the polygon
        runs, every polygon has >= 3 vertices, and it must fit the fence storage:
        4 + sum(2 + 8 n) over polygons + 13 per circle + 1 <= 560 bytes."""
        if mission_type != FENCE:
            return None
        size, i = 4, 0
        while i < len(items):
            it = items[i]
            if it.command in FENCE_VERTICES:
                n = _int(it.param1)
                run = 0
                while i + run < len(items) and items[i + run].command == it.command and run < max(n, 1):
                    run += 1
                if n < 3:
                    return Rejection(
                        M.MAV_MISSION_ERROR, (f"Invalid vertex count ({n})", "Fence validation failed")
                    )
                if run != n:
                    return Rejection(M.MAV_MISSION_ERROR, ("Incorrect item count", "Fence validation failed"))
                size += 2 + 8 * n
                i += n
            else:
                size += 13 if it.command in FENCE_CIRCLES else 9
                i += 1
        size += 1
        if size == FENCE_STORAGE + 1:
            return Rejection(
                M.MAV_MISSION_ERROR,
                ("Fence exceeds storage size",),
                f"fence of exactly {size} bytes: the real ArduCopter SITL hangs here "
                f"(PANIC: Fence corrupt (offset={FENCE_STORAGE})); refused instead",
            )
        if size > FENCE_STORAGE:
            return Rejection(M.MAV_MISSION_ERROR, ("Fence exceeds storage size",))
        return None

    def store(self, item: MissionItem) -> MissionItem:
        """What AP_Mission keeps: a read-back is rebuilt from the stored command (current 0,
        autocontinue 1, params and frame 0 unless the command stores them)."""
        it = item
        if it.mission_type == FENCE:
            frame = 0
            return replace(
                it, frame=frame, param2=0.0, param3=0.0, param4=0.0, z=0.0, current=0, autocontinue=0
            )
        if it.mission_type == RALLY:
            frame = {6: 3, 5: 0}.get(it.frame, it.frame)
            p1 = 0.0
            return replace(
                it, frame=frame, param1=p1, param2=0.0, param3=0.0, param4=0.0, current=0, autocontinue=0
            )
        cmd = it.command
        z = 0.0
        p = [0.0, 0.0, 0.0, 0.0]
        x, y = 0, 0
        if cmd in _LOCATION:
            frame = {6: 3, 5: 0, 11: 10, 2: 0}.get(it.frame, it.frame)
            x, y, z = it.x, it.y, it.z
        else:
            frame = 0
        if cmd == NAV_WAYPOINT:
            p[0] = float(math.trunc(it.param1))  # whole seconds
        elif cmd == NAV_LOITER_UNLIM:
            p[2] = it.param3
        elif cmd == NAV_LAND:
            p[0], p[3] = it.param1, 1.0
        elif cmd == NAV_TAKEOFF:
            p[0] = it.param1
        elif cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            p[:3] = [it.param1, it.param2, it.param3]
        elif cmd == mavlink.MAV_CMD_DO_MOUNT_CONTROL:
            p[:3] = [it.param1, it.param2, it.param3]
            z = 2.0  # stored as "mount mode MAVLink targeting"
        elif cmd == mavlink.MAV_CMD_DO_DIGICAM_CONTROL:
            p = [it.param1, it.param2, it.param3, it.param4]
            x, y = it.x, it.y
        elif cmd in (1000, 2000, 2001, 202):
            p = [it.param1, it.param2, it.param3, it.param4]
            x, y, z = (it.x, it.y, it.z) if cmd in (1000, 202) else (0, 0, 0.0)
        elif cmd in (mavlink.MAV_CMD_DO_JUMP,):
            p[:2] = [it.param1, it.param2]
        elif cmd not in (NAV_RTL,):
            p = [it.param1, it.param2, it.param3, it.param4]
        return replace(
            it, frame=frame, current=0, autocontinue=1, param1=p[0], param2=p[1], param3=p[2], param4=p[3],
            x=x, y=y, z=z,
        )  # fmt: skip

    def home_item(self, home: Geo) -> MissionItem:
        """Seq 0: home as the vehicle has it (frame GLOBAL, AMSL altitude)."""
        alt_cm = round(home.alt * 100)  # Location keeps centimetres
        lat, lon = round(home.lat * 1e7), round(home.lon * 1e7)
        return MissionItem(
            0, 0, NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0, lat, lon, _f32(alt_cm / 100.0), MISSION
        )

    # -- flight ----------------------------------------------------------------------------------

    def flight(self, p: Mapping[str, float]) -> Flight:
        a, j = p["WPNAV_ACCEL"] / 100.0, p["WPNAV_JERK"]
        v = p["WPNAV_SPEED"] / 100.0
        return Flight(
            cruise=v,
            speed_cap=v,
            accel=a,
            jerk=j,
            stop=scurve(a, j),
            # ArduCopter's S-curves through a corner cost (v - v_corner) / WPNAV_ACCEL in all,
            # i.e. a ramp of v / WPNAV_ACCEL on each side.
            corner=lambda v0, v1, pk: pk / a,
            climb=p["WPNAV_SPEED_UP"] / 100.0,
            descent=p["WPNAV_SPEED_DN"] / 100.0,
            accel_z=p["WPNAV_ACCEL_Z"] / 100.0,
            jerk_z=p["PSC_JERK_Z"],
            acceptance_m=p["WPNAV_RADIUS"] / 100.0,
            stop_dwell_s=STOP_DWELL_S,
            short_leg_floor=SHORT_LEG_FLOOR,
        )

    def corner_speed(
        self, f: Flight, turn_deg: float, len_in: float, len_out: float, v: float, accept_m: float
    ) -> float:
        """The measured corner table, and no faster than the S-curve of either neighbouring leg
        can reach from rest (ArduCopter plans each leg as its own S-curve, one leg ahead)."""
        u = min(v, interp(CORNER_TABLE, turn_deg))
        for length in (len_in, len_out):
            u = min(u, stop_to_stop_peak(length, v, f.accel, f.jerk))
        return u


FENCE_STORAGE = 560


def _f32(v: float) -> float:
    import struct

    return float(struct.unpack("<f", struct.pack("<f", v))[0]) if math.isfinite(v) else v


class ArduCopterAutopilot(Autopilot):
    """ArduCopter's modes, arming checks and AUTO as seen from the ground station."""

    def __init__(self, *a: object, **kw: object) -> None:
        self.auto_armed = False
        self._quiet_first = False
        self.landed_at: float | None = None
        self.detected_landed = True
        self.mission_end: str = ""
        self.next_prearm_report = 30.3
        self.yaw_aligned = False
        super().__init__(*a, **kw)  # type: ignore[arg-type]

    def readiness_timeline(self) -> Iterable[Step]:
        h = self.boot_home
        return [
            Step(0.0, ("RCInput: decoding UDP (Pulses)", "Calibrating barometer"),
                 {"initialised": False, "gps_fix": 0, "satellites": 0, "imu": "Accels inconsistent"}),
            Step(0.1, ("Barometer 1 calibration complete", "Barometer 2 calibration complete")),
            Step(0.2, ("ArduPilot Ready", "AHRS: DCM active")),
            Step(2.5, ("RC7: SaveWaypoint LOW",)),
            Step(2.8, set={"initialised": True}),
            Step(3.5, set={"ekf_flags": 0x400}),
            Step(4.3, ("EKF3 IMU0 initialised", "EKF3 IMU1 initialised", "AHRS: EKF3 active")),
            Step(5.5, set={"ekf_flags": 0x0}),
            Step(5.8, ("EKF3 IMU0 tilt alignment complete", "EKF3 IMU1 tilt alignment complete",
                       "EKF3 IMU0 MAG0 initial yaw alignment complete",
                       "EKF3 IMU1 MAG0 initial yaw alignment complete")),
            Step(6.0, set={"ekf_flags": 0xA7, "attitude": True}),
            Step(9.8, ("GPS 1: probing for u-blox at 230400 baud", "GPS 1: detected u-blox")),
            Step(10.0, set={"gps_fix": 6, "satellites": 10}),
            Step(12.0, set={"mission_store": True}),
            Step(13.5, set={"imu": "Gyros inconsistent"}),
            Step(19.8, ("EKF3 IMU0 origin set",), {"home": True}),
            Step(20.0, (f"Field Elevation Set: {round(h.alt)}m", "EKF3 IMU1 origin set")),
            Step(23.5, set={"imu": ""}),
            Step(41.3, ("EKF3 IMU0 is using GPS",)),
            Step(self.p.ready_s, ("EKF3 IMU1 is using GPS",), {"ekf_flags": 0x33F, "position": True}),
        ]  # fmt: skip

    # -- modes -----------------------------------------------------------------------------------

    def set_mode(self, mode: Mode) -> int:
        if not self.p.supports(mode):
            return M.MAV_RESULT_UNSUPPORTED
        if mode == self.mode:
            return M.MAV_RESULT_ACCEPTED
        name = self.p.mode_name(mode)
        if self.armed:  # ArduCopter checks a mode only while armed
            if mode in _NEEDS_POSITION and not self.status.get("position"):
                self.text(M.MAV_SEVERITY_WARNING, f"Mode change to {name} failed: requires position")
                return M.MAV_RESULT_FAILED
            if mode == Mode.MISSION and self.detected_landed and not self._starts_with_takeoff():
                self.text(M.MAV_SEVERITY_CRITICAL, "Auto: Missing Takeoff Cmd")
                self.text(M.MAV_SEVERITY_WARNING, f"Mode change to {name} failed: init failed")
                return M.MAV_RESULT_FAILED
        self.set_mode_value(mode)
        s = self.model.state
        flying = self.armed and not s.on_ground
        if mode == Mode.MISSION:
            self.begin_mission()
        elif mode == Mode.RTL:
            if flying:
                self.do(self.rtl_tasks())
        elif mode == Mode.LAND:
            if flying:
                self.do([self.brake(), *self.land_tasks()])
        elif mode in _PILOT:
            if flying:  # throttle at minimum: it comes down
                self.do([self.brake(), Land(lambda _h: self.params.get("PILOT_SPEED_UP") / 100.0, 2.5)])
        elif flying:
            self.do([self.brake(), Forever()])
        return M.MAV_RESULT_ACCEPTED

    def _starts_with_takeoff(self) -> bool:
        for it in self.mission_items()[1:]:
            if it.command in (NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_RTL, NAV_LAND, NAV_TAKEOFF, 19):
                return it.command == NAV_TAKEOFF
        return False

    def begin_mission(self) -> None:
        """AUTO: the mission starts at item 1 (or resumes at the current one); with no mission
        it is complete at once."""
        items = self.mission_items()
        if len(items) <= 1:
            self.run.state = M.MISSION_STATE_COMPLETE
            return
        if self.run.seq < 1 or self.run.state == M.MISSION_STATE_COMPLETE:
            self.run.seq = 1
        self.run.state = M.MISSION_STATE_ACTIVE
        self.run.leg_from = None
        self.dirty.add("MISSION_CURRENT")
        if self.armed and not self.model.state.on_ground:
            self.start_mission_items()
        else:
            self.item_starting(items[self.run.seq])  # announced; it runs once auto-armed
            if self.armed and self.auto_armed:
                self._run_announced()

    def _run_announced(self) -> None:
        """Run the mission from its current item, which was announced already."""
        self._quiet_first = True
        self.start_mission_items()

    # -- arming ----------------------------------------------------------------------------------

    def arm_refusal(self, mode: Mode | None = None) -> tuple[str, ...] | None:
        """None if arming in `mode` would pass now, else ArduCopter's texts for why not."""
        mode = self.mode if mode is None else mode
        st = self.status
        if not st.get("initialised"):
            return ("System not initialised",)
        if mode == Mode.MISSION and len(self.mission_items()) <= 1:
            return ("Mode requires mission",)
        if mode in _NOT_ARMABLE:
            return (f"{self.p.mode_name(mode)} mode not armable",)
        if not st.get("attitude"):
            if st.get("ekf_flags") == 0x400:
                return ("Accels inconsistent", "EKF attitude is bad", "AHRS: not using configured AHRS type")
            return (
                "Need Alt Estimate",
                "Accels inconsistent",
                "EKF attitude is bad",
                "AHRS: waiting for home",
            )
        reasons = [str(st["imu"])] if st.get("imu") else []
        if not st.get("home"):
            reasons.append("AHRS: waiting for home")
        elif mode in _NEEDS_POSITION and not st.get("position"):
            reasons.append("Need Position Estimate")
        return tuple(reasons) or None

    def arm(self, force: bool) -> int:
        if self.armed:
            return M.MAV_RESULT_ACCEPTED
        refusal = None if force else self.arm_refusal()
        if refusal is not None:
            for msg in refusal:
                self.text(M.MAV_SEVERITY_CRITICAL, f"Arm: {msg}")
            return M.MAV_RESULT_FAILED
        self.armed_now()
        self.auto_armed = False
        self.info("Arming motors")
        return M.MAV_RESULT_ACCEPTED

    def disarm_text(self) -> str:
        return "Disarming motors"

    def after_disarm(self) -> None:
        """In AUTO, a finished mission shows seq 0 COMPLETE; after a LAND item the mission is
        reset and AUTO starts it again (announcing item 1), disarmed."""
        self.auto_armed = False
        end, self.mission_end = self.mission_end, ""
        if self.mode == Mode.MISSION and end == "rtl":
            self.run.seq, self.run.state = 0, M.MISSION_STATE_COMPLETE
        elif self.mode == Mode.MISSION and end == "land":
            self.run = type(self.run)(seq=1, state=M.MISSION_STATE_ACTIVE)
            items = self.mission_items()
            if len(items) > 1:
                self.item_starting(items[1])

    def auto_disarm(self) -> None:
        if self.climbing:
            return
        if not self.took_off:
            if self.t - self.armed_at >= self.params.get("DISARM_DELAY") > 0 and self.model.state.on_ground:
                self.disarm(True)
            return
        if self.landed_at is not None and self.t - self.landed_at >= DISARM_AFTER_LAND_S:
            self.disarm(True)

    # -- mission items ---------------------------------------------------------------------------

    def item_starting(self, it: MissionItem) -> None:
        if self._quiet_first:
            self._quiet_first = False
            return
        self.info(f"Mission: {it.seq} {_TYPE_NAMES.get(it.command, '?')}")

    def nav_item_done(self, it: MissionItem) -> None:
        """Reached for the takeoff and the waypoints ("Reached command #N" for waypoints)."""
        if it.command == NAV_TAKEOFF:
            self.climbing = False
            self.dirty.add("EXTENDED_SYS_STATE")
            self.reached(it.seq)
            return
        if it.command in (NAV_WAYPOINT, 19):
            self.reached(it.seq)
            self.info(f"Reached command #{it.seq}")

    def mission_rtl(self, it: MissionItem) -> None:
        """An RTL item is flown inside AUTO; it completes at touchdown."""
        self.mission_end = "rtl"
        self.do([*self.rtl_tasks(), Call(lambda: None)])

    def start_nav(self, it: MissionItem) -> None:
        if it.command == NAV_LAND:
            self.mission_end = "land"
        if it.command == NAV_TAKEOFF and self.model.state.on_ground and not self.auto_armed:
            self.do([Forever()])  # waits for MISSION_START (SITL's throttle stays at zero)
            return
        super().start_nav(it)

    def ground_start(self, it: MissionItem) -> None:
        self.do([Forever()])

    def mission_complete(self) -> None:
        super().mission_complete()
        if not self.model.state.on_ground:
            self.do([self.brake(), Forever()])

    # -- takeoff, RTL, landing -------------------------------------------------------------------

    def takeoff_tasks(self, it: MissionItem | None, alt_u: float) -> list[Task]:
        def start_climb() -> None:
            self.climbing = True
            self.dirty.update(("EXTENDED_SYS_STATE", "HEARTBEAT"))

        def done() -> None:
            self.climbing = False
            self.dirty.update(("EXTENDED_SYS_STATE", "HEARTBEAT"))
            if it is not None:
                self.nav_done(it)

        tasks: list[Task] = []
        if self.model.state.on_ground:
            tasks.append(Wait(TAKEOFF_SPOOL_S, hover=False))
        tasks += [
            Call(start_climb),
            Fly(lambda ap: ap.vertical_to(alt_u)),
            Wait(TAKEOFF_SETTLE_S),
            Call(done),
        ]
        return tasks

    def rtl_tasks(self) -> list[Task]:
        p = self.params.values()
        home = self.home_enu()
        rtl_u = max(self.model.state.u + p["RTL_CLIMB_MIN"] / 100.0, p["RTL_ALT"] / 100.0 + home[2])
        v = (p["RTL_SPEED"] or p["WPNAV_SPEED"]) / 100.0
        return [
            self.brake(),
            Fly(lambda ap: ap.vertical_to(rtl_u) if rtl_u > ap.model.state.u + 0.05 else None),
            Fly(lambda ap: ap.path_to((home[0], home[1], ap.model.state.u), 0.0, v)),
            Wait(RTL_SETTLE_S + p["RTL_LOIT_TIME"] / 1000.0),
            *self.land_tasks(),
        ]

    def land_tasks(self) -> list[Task]:
        p = self.params.values()
        v_hi = (p["LAND_SPEED_HIGH"] or p["WPNAV_SPEED_DN"]) / 100.0
        v_lo, alt_low = p["LAND_SPEED"] / 100.0, p["LAND_ALT_LOW"] / 100.0
        accel = p["WPNAV_ACCEL_Z"] / 100.0
        slow_from = alt_low + (v_hi * v_hi - v_lo * v_lo) / (2 * accel)  # at LAND_SPEED by LAND_ALT_LOW

        def speed(h: float) -> float:
            """WPNAV_SPEED_DN (LAND_SPEED_HIGH if set) above LAND_ALT_LOW, LAND_SPEED below."""
            return v_hi if h > slow_from else v_lo

        return [Wait(LAND_START_DELAY_S), Land(speed, accel)]

    def landed(self) -> None:
        v = self.model.touchdown or 0.0
        self.info(f"SIM Hit ground at {v:f} m/s")
        self.detected_landed = False
        self.tasks.clear()
        self.tasks.extend([Wait(LAND_DETECT_S, hover=False), Call(self._land_detected), Forever()])
        self._start_task()

    def _land_detected(self) -> None:
        self.detected_landed = True
        self.landed_at = self.t
        self.dirty.update(("EXTENDED_SYS_STATE", "HEARTBEAT"))
        if self.mode == Mode.MISSION and self.mission_end == "rtl":
            self.reached(self.run.seq)

    def lifted_off(self) -> None:
        self.detected_landed = False
        self.landed_at = None

    def step(self, dt: float) -> None:
        super().step(dt)
        if self.t >= self.next_prearm_report:
            self.next_prearm_report += 30.0
            reasons = None if self.armed else self.arm_refusal()
            if reasons:
                self.text(M.MAV_SEVERITY_CRITICAL, f"PreArm: {reasons[0]}")
        if self.took_off and not self.yaw_aligned and self.t - self.armed_at > 5.7:
            self.yaw_aligned = True
            self.info("EKF3 IMU0 MAG0 in-flight yaw alignment complete")
            self.info("EKF3 IMU1 MAG0 in-flight yaw alignment complete")

    def landed_state(self) -> int:
        if self.climbing:
            return M.MAV_LANDED_STATE_TAKEOFF
        if self.model.state.on_ground and not self.detected_landed:
            return M.MAV_LANDED_STATE_LANDING
        if self.detected_landed:
            return M.MAV_LANDED_STATE_ON_GROUND
        return super().landed_state()

    # -- commands --------------------------------------------------------------------------------

    def dialect_command(self, c: Command) -> int:
        p, k = c.params, c.command
        if k == M.MAV_CMD_MISSION_START:
            if self.mode != Mode.MISSION:
                res = self.set_mode(Mode.MISSION)
                if res != M.MAV_RESULT_ACCEPTED:
                    return res
                items = self.mission_items()
                if len(items) > 1:  # the mode change starts the mission, MISSION_START again
                    self.item_starting(items[self.run.seq])
            if self.armed and not self.auto_armed:
                self.auto_armed = True
                if self.model.state.on_ground and self.run.state == M.MISSION_STATE_ACTIVE:
                    self._run_announced()
            return M.MAV_RESULT_ACCEPTED
        if k == M.MAV_CMD_NAV_TAKEOFF:
            if not self.armed or self.mode != Mode.GUIDED or not self.model.state.on_ground:
                return M.MAV_RESULT_FAILED
            alt = (
                p[6]
                if math.isfinite(p[6]) and p[6] > 0
                else max(self.params.get("PILOT_TKOFF_ALT") / 100, 1.0)
            )
            self.auto_armed = True
            self.do([*self.takeoff_tasks(None, alt + self.home_enu()[2]), Forever()])
            return M.MAV_RESULT_ACCEPTED
        if k == M.MAV_CMD_NAV_LAND:
            return self.set_mode(Mode.LAND)
        if k == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self.set_mode(Mode.RTL)
        if k == M.MAV_CMD_DO_PAUSE_CONTINUE:
            return self.set_mode(Mode.BRAKE if _int(p[0]) == 0 else Mode.MISSION)
        if k == M.MAV_CMD_DO_REPOSITION:
            if self.mode != Mode.GUIDED:
                return M.MAV_RESULT_FAILED
            return self._goto(c)
        return M.MAV_RESULT_UNSUPPORTED

    def _goto(self, c: Command) -> int:
        p = c.params
        if not self.armed or self.model.state.on_ground:
            return M.MAV_RESULT_TEMPORARILY_REJECTED
        s = self.model.state
        e, n = s.e, s.n
        if math.isfinite(p[4]) and math.isfinite(p[5]) and (p[4] or p[5]):
            e, n, _ = self.enu(p[4], p[5], 0.0)
        u = s.u
        if math.isfinite(p[6]):
            u = p[6] - self.frame.origin.alt if c.frame in (0, 5) else p[6] + self.home_enu()[2]
        if p[0] > 0:
            self.speed_override = p[0]
        self.do([self.brake(), Fly(lambda ap: ap.path_to((e, n, u))), Forever()])
        return M.MAV_RESULT_ACCEPTED

    # -- what telemetry reports ------------------------------------------------------------------

    def mission_changed(self, mission_type: int) -> None:
        """A new plan does not reset a completed mission's state (AP_Mission keeps it)."""
        complete = self.run.state == M.MISSION_STATE_COMPLETE
        super().mission_changed(mission_type)
        if complete and mission_type == MISSION and len(self.mission_items()) > 1:
            self.run.state = M.MISSION_STATE_COMPLETE

    def mission_current(self) -> tuple[int, int, int, int]:
        n = len(self.mission_items())
        if n <= 1:
            return 0, 0, M.MISSION_STATE_NO_MISSION, 0
        total = n - 1
        if self.mode != Mode.MISSION:
            state = (
                M.MISSION_STATE_COMPLETE
                if self.run.state == M.MISSION_STATE_COMPLETE
                else M.MISSION_STATE_NOT_STARTED
            )
            return self.run.seq, total, state, 0
        state = self.run.state
        if state not in (M.MISSION_STATE_COMPLETE, M.MISSION_STATE_ACTIVE):
            state = M.MISSION_STATE_ACTIVE
        return self.run.seq, total, state, 1

    def sensors(self) -> tuple[int, int, int]:
        """SYS_STATUS bits as the SITL reports them when ready; GPS unhealthy before its fix,
        AHRS before the EKF has an attitude, PREARM_CHECK while arming in this mode would fail."""
        st = self.status
        health = SENSORS_HEALTH
        if int(st.get("gps_fix", 0)) < 3:
            health &= ~M.MAV_SYS_STATUS_SENSOR_GPS
        if not st.get("attitude"):
            health &= ~M.MAV_SYS_STATUS_AHRS
        if self.arm_refusal() is not None:
            health &= ~M.MAV_SYS_STATUS_PREARM_CHECK
        return SENSORS_PRESENT, SENSORS_ENABLED, health


#: SYS_STATUS present / enabled / health of the SITL copter once ready (read from the real one).
SENSORS_PRESENT, SENSORS_ENABLED, SENSORS_HEALTH = 0x5371FC2F, 0x5261FC2F, 0x5771FC2F
