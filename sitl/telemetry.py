"""Telemetry: the personality's streams at their rates in SIM time, rate requests, one-shots.

Rates are per simulated second, as on both real SITLs (at speed-up N the wall rate is N times
the rate). PX4 streams ~30 messages unasked, some at 50-100 Hz; the streams the tool does not
use (`Stream.used` False) are capped at `unused_cap_hz` by default so a Python vehicle at
speed-up 20 does not flood itself and its ground station; the message set is unchanged and an
explicit rate request is honoured uncapped. Messages whose content the simulator has no model
for (IMU, servo, ODID, ...) are sent with zero fields: they are there for the message set.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as M

from .autopilot import Autopilot, Command, _int
from .personality import Mode


def _id(name: str) -> int:
    return int(getattr(M, f"MAVLINK_MSG_ID_{name}"))


HEARTBEAT = _id("HEARTBEAT")
AUTOPILOT_VERSION = _id("AUTOPILOT_VERSION")
HOME_POSITION = _id("HOME_POSITION")
STATUSTEXT = _id("STATUSTEXT")
TERRAIN_REQUEST = _id("TERRAIN_REQUEST")


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def zero_message(name: str, t: float = 0.0) -> M.MAVLink_message:
    """A message of this type with every field zero (arrays of zeros, empty strings) but its
    timestamp (time_boot_ms / time_usec at sim time t), which ground stations use as a clock."""
    cls = getattr(M, f"MAVLink_{name.lower()}_message")
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    types = dict(zip(cls.fieldnames, cls.fieldtypes, strict=True))
    args: list[Any] = []
    t_s = t
    for f in cls.fieldnames:
        n, t = lengths.get(f, 0), types[f]
        if f == "time_boot_ms":
            args.append(int(t_s * 1000) & 0xFFFFFFFF)
        elif f == "time_usec":
            args.append(int(t_s * 1e6) & (0xFFFFFFFF if types[f] == "uint32_t" else 0xFFFFFFFFFFFFFFFF))
        elif t == "char":
            args.append(b"")
        elif n:
            args.append([0.0 if t in ("float", "double") else 0] * n)
        else:
            args.append(0.0 if t in ("float", "double") else 0)
    return cls(*args)


class GpsNoise:
    """First-order Gauss-Markov horizontal error (metres), so positions wander instead of jitter."""

    def __init__(self, std_m: float, seed: int, tau_s: float = 2.0) -> None:
        self.std, self.tau = std_m, tau_s
        self.rng = random.Random(seed + 7919)
        self.e = self.n = 0.0
        self.t: float | None = None

    def sample(self, now: float) -> tuple[float, float]:
        if self.std <= 0:
            return 0.0, 0.0
        if self.t is None:
            self.e, self.n = self.rng.gauss(0, self.std), self.rng.gauss(0, self.std)
        elif now > self.t:
            a = math.exp(-(now - self.t) / self.tau)
            k = self.std * math.sqrt(1 - a * a)
            self.e = a * self.e + k * self.rng.gauss(0, 1)
            self.n = a * self.n + k * self.rng.gauss(0, 1)
        self.t = now
        return self.e, self.n


class Telemetry:
    def __init__(
        self,
        ap: Autopilot,
        send: Callable[[M.MAVLink_message], None],
        gps_noise: GpsNoise,
        log: Callable[[str], None],
        unused_cap_hz: float | None = 2.0,
    ) -> None:
        self.ap = ap
        self.send = send
        self.noise = gps_noise
        self.log = log
        p = ap.p
        self.builders: dict[int, Callable[[], M.MAVLink_message]] = {
            _id(name): getattr(self, name.lower()) for name in (
                "HEARTBEAT", "SYS_STATUS", "SYSTEM_TIME", "GPS_RAW_INT", "ATTITUDE", "ATTITUDE_QUATERNION",
                "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "MISSION_CURRENT", "GPS_GLOBAL_ORIGIN",
                "VFR_HUD", "ALTITUDE", "BATTERY_STATUS", "AUTOPILOT_VERSION", "HOME_POSITION",
                "EXTENDED_SYS_STATE", "EKF_STATUS_REPORT", "ESTIMATOR_STATUS", "TIMESYNC", "PING",
            )
        }  # fmt: skip
        for name in (
            "HIGHRES_IMU", "ODOMETRY", "DISTANCE_SENSOR", "ATTITUDE_TARGET", "POSITION_TARGET_LOCAL_NED",
            "SERVO_OUTPUT_RAW", "SCALED_PRESSURE", "OPEN_DRONE_ID_LOCATION", "OPEN_DRONE_ID_SYSTEM",
            "VIBRATION", "AHRS", "AHRS2", "POWER_STATUS", "MEMINFO", "NAV_CONTROLLER_OUTPUT",
            "RC_CHANNELS", "RAW_IMU", "SCALED_IMU2", "SCALED_IMU3", "SCALED_PRESSURE2", "SIMSTATE", "WIND",
            "TERRAIN_REPORT", "ESC_TELEMETRY_1_TO_4", "TERRAIN_REQUEST",
        ):  # fmt: skip
            self.builders[_id(name)] = lambda name=name: zero_message(name, self.ap.t)  # type: ignore[misc]
        self.intervals: dict[int, float] = {}
        for mid, s in p.streams.items():
            if s.hz > 0:
                hz = s.hz if s.used or unused_cap_hz is None else min(s.hz, unused_cap_hz)
                self.intervals[mid] = 1.0 / hz
        self.defaults = dict(self.intervals)
        self.nominal: dict[int, float] = {}  # intervals accepted for messages that are not streams
        self.due: dict[int, float] = {}
        self.interval_requests: list[tuple[int, float]] = []  # what the GCS asked for (diagnostics)

    # -- scheduling (sim time) -------------------------------------------------------------------

    def tick(self, t: float) -> None:
        on_change = self.ap.p.publish_on_change
        for name in sorted(self.ap.dirty):
            mid = _id(name)
            # HOME_POSITION is announced when home changes (both); PX4 also publishes a changed
            # MISSION_CURRENT / EXTENDED_SYS_STATE at once when it streams them.
            if name not in on_change:
                continue
            if (mid == HOME_POSITION and self.ap.home_set) or mid in self.intervals:
                self.send(self.builders[mid]())
        self.ap.dirty.clear()
        for mid, iv in self.intervals.items():
            due = self.due.get(mid)
            if due is None:
                due = t
            burst = 0
            while t >= due and burst < 32:  # catch up within a coarse loop step, then resync
                burst += 1
                due += iv
                if mid != HOME_POSITION or self.ap.home_set:
                    self.send(self.builders[mid]())
            self.due[mid] = max(due, t - iv) if burst < 32 else t + iv

    def next_due(self) -> float:
        """Sim time of the next periodic message (for the vehicle loop's wait)."""
        return min(self.due.values(), default=math.inf)

    def set_interval(self, mid: int, interval_us: float) -> int:
        p = self.ap.p
        self.interval_requests.append((mid, interval_us))
        if mid in getattr(p, "interval_denied", ()):
            return M.MAV_RESULT_DENIED
        if mid in getattr(p, "interval_failed", ()):
            return M.MAV_RESULT_FAILED
        if mid == STATUSTEXT:  # an event, not a stream: PX4 keeps the number, nothing changes
            self.nominal[mid] = interval_us
            return M.MAV_RESULT_ACCEPTED
        if mid not in self.builders:
            return int(p.interval_unknown_result)
        if mid == HEARTBEAT and p.heartbeat_interval_fixed:
            return M.MAV_RESULT_ACCEPTED
        if interval_us < 0 or (interval_us == 0 and mid not in self.defaults):
            self.intervals.pop(mid, None)
        elif interval_us == 0:
            self.intervals[mid] = self.defaults[mid]
        else:
            self.intervals[mid] = max(interval_us / 1e6, 0.002)
        self.due.pop(mid, None)
        return M.MAV_RESULT_ACCEPTED

    def request_data_stream(self, msg: M.MAVLink_message) -> None:
        """ArduPilot's legacy stream groups (PX4 ignores REQUEST_DATA_STREAM)."""
        groups = self.ap.p.data_streams
        if not groups:
            return
        every = msg.req_stream_id == M.MAV_DATA_STREAM_ALL
        names = [n for g, ns in groups.items() if every or g == msg.req_stream_id for n in ns]
        on = msg.start_stop and msg.req_message_rate > 0
        for name in names:
            mid = _id(name)
            if on:
                self.intervals[mid] = 1.0 / msg.req_message_rate
            else:
                self.intervals.pop(mid, None)
            self.due.pop(mid, None)
        if every:  # the terrain library asks for data at its own pace
            if on:
                self.intervals[TERRAIN_REQUEST] = 2.0
            else:
                self.intervals.pop(TERRAIN_REQUEST, None)

    def command(self, c: Command) -> tuple[int, Callable[[], None] | None] | None:
        """Handle message-related commands; None means 'not mine'."""
        p, k = c.params, c.command
        if k == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            return self.set_interval(_int(p[0]), p[1] if math.isfinite(p[1]) else 0.0), None
        if k == M.MAV_CMD_GET_MESSAGE_INTERVAL:
            mid = _int(p[0])
            if mid in getattr(self.ap.p, "interval_denied", ()):  # ArduCopter: FAILED, and says 0
                return M.MAV_RESULT_FAILED, lambda: self.send(M.MAVLink_message_interval_message(mid, 0))
            if mid in getattr(self.ap.p, "interval_failed", ()):
                us = 0
            elif mid in self.nominal:
                us = round(self.nominal[mid])
            else:
                iv = self.intervals.get(mid)
                us = -1 if iv is None else round(iv * 1e6)
            return M.MAV_RESULT_ACCEPTED, lambda: self.send(M.MAVLink_message_interval_message(mid, us))
        if k == M.MAV_CMD_REQUEST_MESSAGE:
            return self._one_shot(_int(p[0]))
        if k == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            return self._one_shot(AUTOPILOT_VERSION)
        if k == M.MAV_CMD_GET_HOME_POSITION:
            return self._one_shot(HOME_POSITION)
        return None

    def _one_shot(self, mid: int) -> tuple[int, Callable[[], None] | None]:
        b = self.builders.get(mid)
        if b is None:
            return M.MAV_RESULT_UNSUPPORTED, None
        if mid == HOME_POSITION and not self.ap.home_set:
            return M.MAV_RESULT_FAILED, None
        return M.MAV_RESULT_ACCEPTED, lambda: self.send(b())

    # -- message builders ------------------------------------------------------------------------

    def _boot_ms(self) -> int:
        return int(self.ap.t * 1000) & 0xFFFFFFFF

    def _usec(self) -> int:
        return int(self.ap.t * 1e6)

    def heartbeat(self) -> M.MAVLink_heartbeat_message:
        ap = self.ap
        return M.MAVLink_heartbeat_message(
            M.MAV_TYPE_QUADROTOR, ap.p.mav_autopilot, ap.p.base_mode(ap.mode, ap.armed),
            ap.p.custom_mode(ap.mode), ap.p.system_status(ap), 3,
        )  # fmt: skip

    def sys_status(self) -> M.MAVLink_sys_status_message:
        ap = self.ap
        present, enabled, health = ap.sensors()
        volts, amps = self._battery()
        return M.MAVLink_sys_status_message(
            present, enabled, health, 250 if ap.armed else 100,
            round(volts * 1000), round(amps * 100), round(ap.battery_pct),
            0, 0, 0, 0, 0, 0,
        )  # fmt: skip

    def _battery(self) -> tuple[float, float]:
        pct = self.ap.battery_pct
        return 14.0 + 2.8 * pct / 100.0, (15.0 if self.ap.armed else 0.5)

    def system_time(self) -> M.MAVLink_system_time_message:
        return M.MAVLink_system_time_message(int(time.time() * 1e6), self._boot_ms())

    def _noisy_position(self) -> tuple[int, int, int]:
        s = self.ap.model.state
        ne, nn = self.noise.sample(self.ap.t)
        g = self.ap.frame.to_geo(s.e + ne, s.n + nn, s.u)
        return round(g.lat * 1e7), round(g.lon * 1e7), round(g.alt * 1000)

    def gps_raw_int(self) -> M.MAVLink_gps_raw_int_message:
        s = self.ap.model.state
        fix, sats = self.ap.gps()
        lat, lon, alt = self._noisy_position() if fix >= 2 else (0, 0, 0)
        cog = round(math.degrees(math.atan2(s.ve, s.vn)) % 360 * 100) if s.ground_speed > 0.2 else 65535
        return M.MAVLink_gps_raw_int_message(
            self._usec(), fix, lat, lon, alt, 70, 100, round(s.ground_speed * 100), cog, sats,
            alt, 500, 800, 200, 1000, 0,
        )  # fmt: skip

    def global_position_int(self) -> M.MAVLink_global_position_int_message:
        s, ap = self.ap.model.state, self.ap
        lat, lon, alt = self._noisy_position()
        rel = round((alt / 1000.0 - ap.home.alt) * 1000)
        hdg = round(math.degrees(s.yaw) % 360 * 100)
        vn, ve, vd = round(s.vn * 100), round(s.ve * 100), round(-s.vu * 100)
        return M.MAVLink_global_position_int_message(self._boot_ms(), lat, lon, alt, rel, vn, ve, vd, hdg)

    def attitude(self) -> M.MAVLink_attitude_message:
        s = self.ap.model.state
        return M.MAVLink_attitude_message(self._boot_ms(), s.roll, s.pitch, _wrap_pi(s.yaw), 0.0, 0.0, 0.0)

    def attitude_quaternion(self) -> M.MAVLink_attitude_quaternion_message:
        s = self.ap.model.state
        cr, sr = math.cos(s.roll / 2), math.sin(s.roll / 2)
        cp, sp = math.cos(s.pitch / 2), math.sin(s.pitch / 2)
        cy, sy = math.cos(s.yaw / 2), math.sin(s.yaw / 2)
        q = (
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        )
        return M.MAVLink_attitude_quaternion_message(self._boot_ms(), *q, 0.0, 0.0, 0.0, [0.0] * 4)

    def local_position_ned(self) -> M.MAVLink_local_position_ned_message:
        s = self.ap.model.state
        return M.MAVLink_local_position_ned_message(self._boot_ms(), s.n, s.e, -s.u, s.vn, s.ve, -s.vu)

    def mission_current(self) -> M.MAVLink_mission_current_message:
        seq, total, state, mode = self.ap.mission_current()
        return M.MAVLink_mission_current_message(seq, total, state, mode)

    def gps_global_origin(self) -> M.MAVLink_gps_global_origin_message:
        o = self.ap.frame.origin
        return M.MAVLink_gps_global_origin_message(
            round(o.lat * 1e7), round(o.lon * 1e7), round(o.alt * 1000), self._usec()
        )

    def vfr_hud(self) -> M.MAVLink_vfr_hud_message:
        s, ap = self.ap.model.state, self.ap
        thr = 0 if not ap.armed else (30 if s.on_ground else 50)
        return M.MAVLink_vfr_hud_message(
            ap.model.airspeed(),
            s.ground_speed,
            round(math.degrees(s.yaw)) % 360,
            thr,
            ap.position().alt,
            s.vu,
        )

    def altitude(self) -> M.MAVLink_altitude_message:
        ap = self.ap
        g = ap.position()
        u = ap.model.state.u
        return M.MAVLink_altitude_message(
            self._usec(), g.alt, g.alt, u, g.alt - ap.home.alt, ap.frame.origin.alt, u
        )

    def battery_status(self) -> M.MAVLink_battery_status_message:
        volts, amps = self._battery()
        cell = round(volts / 4 * 1000)
        used_mah = round((100.0 - self.ap.battery_pct) / 100.0 * 5000)
        return M.MAVLink_battery_status_message(
            0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767,
            [cell] * 4 + [65535] * 6, round(amps * 100), used_mah, -1, round(self.ap.battery_pct),
        )  # fmt: skip

    def autopilot_version(self) -> M.MAVLink_autopilot_version_message:
        p = self.ap.p
        return M.MAVLink_autopilot_version_message(
            p.capabilities, p.flight_sw_version, 0, 0, 0,
            [0] * 8, [0] * 8, [0] * 8, 0x26AC, 0x0011, 0x5349_4D00_0000_0001,
        )  # fmt: skip

    def home_position(self) -> M.MAVLink_home_position_message:
        ap = self.ap
        h = ap.home
        e, n, u = ap.frame.to_enu(h.lat, h.lon, h.alt)
        return M.MAVLink_home_position_message(
            round(h.lat * 1e7), round(h.lon * 1e7), round(h.alt * 1000), n, e, -u,
            [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, self._usec(),
        )  # fmt: skip

    def extended_sys_state(self) -> M.MAVLink_extended_sys_state_message:
        return M.MAVLink_extended_sys_state_message(M.MAV_VTOL_STATE_UNDEFINED, self.ap.landed_state())

    def ekf_status_report(self) -> M.MAVLink_ekf_status_report_message:
        flags = int(self.ap.status.get("ekf_flags", 0))
        return M.MAVLink_ekf_status_report_message(flags, 0.01, 0.01, 0.01, 0.01, 0.0, 0.0)

    def estimator_status(self) -> M.MAVLink_estimator_status_message:
        flags = int(self.ap.status.get("estimator_flags", 0))
        return M.MAVLink_estimator_status_message(self._usec(), flags, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1)

    def timesync(self) -> M.MAVLink_timesync_message:
        """The autopilot's own time-sync request (tc1 = 0)."""
        return M.MAVLink_timesync_message(0, int(self.ap.t * 1e9))

    def ping(self) -> M.MAVLink_ping_message:
        return M.MAVLink_ping_message(self._usec(), int(self.ap.t), 0, 0)


AUTO_MODES = (Mode.MISSION, Mode.RTL, Mode.LAND, Mode.TAKEOFF, Mode.HOLD, Mode.READY, Mode.SMART_RTL)
