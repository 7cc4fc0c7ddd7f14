"""Kinematic point-mass multicopter in a local ENU frame centred on the boot home.

Not a dynamics model: the vehicle follows setpoints perfectly within speed / acceleration / climb
limits. Geodesy is a flat-earth approximation around home (errors < 1 m within a few km), which is
plenty for a simulator; the GCS side must not rely on it for anything but plausibility.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

EARTH_R = 6378137.0
GRAVITY = 9.80665


@dataclass(frozen=True)
class Geo:
    lat: float
    lon: float
    alt: float  # metres AMSL


@dataclass
class LocalFrame:
    """Flat ENU tangent plane at origin; east/north in metres, up relative to origin altitude."""

    origin: Geo

    def to_geo(self, e: float, n: float, u: float) -> Geo:
        lat = self.origin.lat + math.degrees(n / EARTH_R)
        lon = self.origin.lon + math.degrees(e / (EARTH_R * math.cos(math.radians(self.origin.lat))))
        return Geo(lat, lon, self.origin.alt + u)

    def to_enu(self, lat: float, lon: float, alt_amsl: float) -> tuple[float, float, float]:
        n = math.radians(lat - self.origin.lat) * EARTH_R
        e = math.radians(lon - self.origin.lon) * EARTH_R * math.cos(math.radians(self.origin.lat))
        return e, n, alt_amsl - self.origin.alt


@dataclass
class Limits:
    """Defaults follow PX4 multicopter defaults (MPC_*), the ArduPilot personality overrides them."""

    max_speed_h: float = 12.0
    accel_h: float = 3.0
    climb: float = 3.0
    descent: float = 1.5
    accel_v: float = 3.0
    yaw_rate_deg: float = 120.0


@dataclass
class Setpoint:
    """Where to go; vz overrides the altitude controller (used for landing at a fixed rate)."""

    e: float
    n: float
    u: float
    speed_h: float
    vz: float | None = None


@dataclass
class State:
    e: float = 0.0
    n: float = 0.0
    u: float = 0.0  # above home ground level (the ground is flat at home altitude)
    ve: float = 0.0
    vn: float = 0.0
    vu: float = 0.0
    yaw: float = 0.0  # radians, 0 = north, clockwise positive
    roll: float = 0.0
    pitch: float = 0.0
    on_ground: bool = True
    accel: tuple[float, float] = field(default=(0.0, 0.0))

    @property
    def ground_speed(self) -> float:
        return math.hypot(self.ve, self.vn)


def _clamp(v: float, lo: float, hi: float) -> float:
    return max(lo, min(hi, v))


class FlightModel:
    """Integrates State toward a Setpoint; wind is compensated up to the airspeed limit."""

    MAX_STEP = 0.05  # sim seconds per integration step, keeps the braking logic stable

    def __init__(self, limits: Limits, wind_en: tuple[float, float] = (0.0, 0.0)) -> None:
        self.limits = limits
        self.wind = wind_en
        self.state = State()

    def step(self, dt: float, sp: Setpoint | None, motors_on: bool) -> None:
        while dt > 1e-9:
            h = min(dt, self.MAX_STEP)
            self._step(h, sp, motors_on)
            dt -= h

    def _step(self, dt: float, sp: Setpoint | None, motors_on: bool) -> None:
        s, lim = self.state, self.limits
        if not motors_on or (s.on_ground and (sp is None or (sp.vz is None and sp.u <= 0.05))):
            s.ve = s.vn = s.vu = 0.0
            s.roll = s.pitch = 0.0
            s.u = max(s.u, 0.0)
            s.on_ground = s.u <= 0.01
            if not motors_on and s.u > 0.01:  # disarmed in the air: fall (only on a forced disarm)
                s.on_ground = False
                s.u = max(0.0, s.u - 9.0 * dt)
            return
        if sp is None:  # hover in place
            sp = Setpoint(s.e, s.n, s.u, 0.0)
        # Horizontal: approach with a speed that allows braking within the remaining distance.
        de, dn = sp.e - s.e, sp.n - s.n
        dist = math.hypot(de, dn)
        if s.on_ground:
            want_e = want_n = 0.0  # climb out vertically first
        elif dist > 1e-3:
            v = min(sp.speed_h, math.sqrt(2.0 * lim.accel_h * dist), dist / dt)
            want_e, want_n = de / dist * v, dn / dist * v
        else:
            want_e = want_n = 0.0
        air_e, air_n = want_e - self.wind[0], want_n - self.wind[1]
        air = math.hypot(air_e, air_n)
        if air > lim.max_speed_h:
            air_e, air_n = air_e / air * lim.max_speed_h, air_n / air * lim.max_speed_h
        cmd_e, cmd_n = air_e + self.wind[0], air_n + self.wind[1]
        if s.on_ground:
            cmd_e = cmd_n = 0.0
        dve, dvn = cmd_e - s.ve, cmd_n - s.vn
        dv = math.hypot(dve, dvn)
        max_dv = lim.accel_h * dt
        if dv > max_dv:
            dve, dvn = dve / dv * max_dv, dvn / dv * max_dv
        s.ve += dve
        s.vn += dvn
        s.accel = (dve / dt, dvn / dt)
        # Vertical.
        if sp.vz is not None:
            want_vu = sp.vz
        else:
            dz = sp.u - s.u
            want_vu = math.copysign(math.sqrt(2.0 * lim.accel_v * abs(dz)), dz)
            want_vu = _clamp(want_vu, -lim.descent, lim.climb)
            if abs(dz) < 1e-3:
                want_vu = 0.0
            elif abs(want_vu) * dt > abs(dz):
                want_vu = dz / dt
        dvu = _clamp(want_vu - s.vu, -lim.accel_v * dt, lim.accel_v * dt)
        s.vu += dvu
        s.e += s.ve * dt
        s.n += s.vn * dt
        s.u += s.vu * dt
        if s.u <= 0.0:
            s.u = 0.0
            s.vu = max(s.vu, 0.0)
            s.on_ground = True
            s.ve = s.vn = 0.0
        elif s.u > 0.05:
            s.on_ground = False
        # Attitude: face the direction of travel; tilt follows the commanded acceleration.
        if s.ground_speed > 0.5:
            target_yaw = math.atan2(s.ve, s.vn)
            err = (target_yaw - s.yaw + math.pi) % (2 * math.pi) - math.pi
            step = math.radians(lim.yaw_rate_deg) * dt
            s.yaw = (s.yaw + _clamp(err, -step, step)) % (2 * math.pi)
        ae, an = s.accel
        fwd = ae * math.sin(s.yaw) + an * math.cos(s.yaw)
        right = ae * math.cos(s.yaw) - an * math.sin(s.yaw)
        s.pitch = -math.atan2(fwd, GRAVITY)
        s.roll = math.atan2(right, GRAVITY)

    def airspeed(self) -> float:
        s = self.state
        return math.hypot(s.ve - self.wind[0], s.vn - self.wind[1])
