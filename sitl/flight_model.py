"""Kinematic multicopter in a local ENU frame centred on the boot home.

The vehicle is not a dynamics model: it flies the speed profiles its autopilot plans (see
`profile.py` and the personality modules), exactly. What the autopilot gives it is one manoeuvre
at a time:

* `Path`: a straight 3-D piece (a mission leg, a climb, an RTL return) flown with a `Profile`
  along its horizontal length (its vertical length when it is vertical), the altitude following
  the straight line;
* `Descent`: a landing, the descent speed a function of the height (each autopilot has its own
  law), down to the ground;
* `Hover`: hold a point (after braking, which the autopilot plans as a `Path`);
* nothing: on the ground, motors idle or off.

Geodesy is a flat-earth approximation around home (errors < 1 m within a few km). Wind does not
push the vehicle off its path (the position controller compensates it); it caps the ground speed
a leg can reach with the vehicle's airspeed limit and shows in VFR_HUD.airspeed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from .profile import Profile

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


@dataclass
class Path:
    """Fly from `start` to `end` (ENU) along the straight line with `profile`."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    profile: Profile
    t: float = 0.0

    @property
    def done(self) -> bool:
        return self.t >= self.profile.duration - 1e-9

    @property
    def horizontal_length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    def exit_velocity(self) -> tuple[float, float]:
        """Horizontal velocity at the end of the path (east, north)."""
        h = self.horizontal_length
        if h < 1e-6:
            return 0.0, 0.0
        v = self.profile.exit_speed
        return (self.end[0] - self.start[0]) / h * v, (self.end[1] - self.start[1]) / h * v


@dataclass
class Descent:
    """Descend to the ground at `speed(height)` m/s, reaching it with vertical accel <= accel."""

    speed: Callable[[float], float]
    accel: float
    touchdown_speed: float = 0.0
    #: (e, n) the vehicle still closes on at up to `drift_speed` while it descends (PX4 starts
    #: a LAND item's descent as it enters the waypoint's acceptance radius, still braking).
    drift_to: tuple[float, float] | None = None
    drift_speed: float = 0.0


@dataclass
class Hover:
    e: float
    n: float
    u: float


Manoeuvre = Path | Descent | Hover | None


class FlightModel:
    """Integrates the vehicle along the current manoeuvre; `touchdown` is set on landing."""

    MAX_STEP = 0.05  # sim seconds per integration step

    def __init__(self, wind_en: tuple[float, float] = (0.0, 0.0), yaw_rate_deg: float = 60.0) -> None:
        self.wind = wind_en
        self.yaw_rate_deg = yaw_rate_deg
        self.state = State()
        self.manoeuvre: Manoeuvre = None
        self.touchdown: float | None = None  # vertical speed at the last touchdown, m/s
        # Velocity-loop lag (PX4 SIH): the vehicle falls short of its speed setpoint by
        # lag_k * setpoint - integ, where the integrator `integ` (east, north m/s) follows
        # lag_k * setpoint with time constant lag_tau; the setpoint waits for the vehicle (its
        # trajectory is leashed to it), so the profile is flown in slowed time. lag_k 0: no lag.
        # Below lag_v_ref the shortfall shrinks with the setpoint (drag grows with speed: the
        # real SIH follows a leg's first jerk-limited second closely); lag_v_ref 0: it does not.
        self.lag_k = 0.0
        self.lag_tau = 1.0
        self.lag_blend = 0.0
        self.lag_v_ref = 0.0
        self.integ = (0.0, 0.0)

    def fly(self, m: Manoeuvre) -> None:
        self.manoeuvre = m

    @property
    def idle(self) -> bool:
        """True when there is nothing left to fly (a path or descent has ended)."""
        m = self.manoeuvre
        return m is None or isinstance(m, Hover) or (isinstance(m, Path) and m.done)

    def ground_speed_cap(self, de: float, dn: float, airspeed_max: float) -> float:
        """Highest ground speed along (de, dn) with the airspeed at most airspeed_max in this wind."""
        d = math.hypot(de, dn)
        we, wn = self.wind
        if d < 1e-9 or (we == 0.0 and wn == 0.0):
            return airspeed_max
        along = (we * de + wn * dn) / d
        disc = airspeed_max**2 - (we * we + wn * wn) + along * along
        return max(0.3, along + math.sqrt(disc)) if disc > 0 else 0.3

    def step(self, dt: float, motors_on: bool) -> None:
        while dt > 1e-9:
            h = min(dt, self.MAX_STEP)
            self._step(h, motors_on)
            dt -= h

    def _step(self, dt: float, motors_on: bool) -> None:
        s, m = self.state, self.manoeuvre
        old_ve, old_vn = s.ve, s.vn
        if not motors_on:
            s.ve = s.vn = 0.0
            if s.u > 0.01:  # disarmed in the air (a forced disarm): fall
                s.vu = max(s.vu - GRAVITY * dt, -20.0)
                s.u = max(0.0, s.u + s.vu * dt)
                s.on_ground = s.u <= 0.0
            else:
                s.vu, s.u, s.on_ground = 0.0, 0.0, True
        elif isinstance(m, Path):
            self._path(m, dt)
        elif isinstance(m, Descent):
            self._descend(m, dt)
        else:
            target = m if isinstance(m, Hover) else None
            self._lag(dt, 0.0)
            s.ve = s.vn = s.vu = 0.0
            if target is not None and not s.on_ground:
                s.e, s.n, s.u = target.e, target.n, target.u
        s.accel = ((s.ve - old_ve) / dt, (s.vn - old_vn) / dt)
        self._attitude(dt)

    def _lag(self, dt: float, v_sp: float, de: float = 0.0, dn: float = 0.0) -> float:
        """Advance the velocity-loop integrator; return the fraction of v_sp actually flown."""
        k = self.lag_k
        if k <= 0.0:
            return 1.0
        if self.lag_v_ref > 0.0:
            k *= min(1.0, v_sp / self.lag_v_ref)
        ie, in_ = self.integ
        a = min(1.0, dt / self.lag_tau)
        self.integ = (ie + (k * v_sp * de - ie) * a, in_ + (k * v_sp * dn - in_) * a)
        if v_sp <= 1e-6:
            return 1.0
        # What the integrator already holds counts fully along the new direction and partly
        # (lag_blend of it as a vector) across it: a turn after a stop costs more than a
        # straight restart.
        b = self.lag_blend
        held = (1.0 - b) * math.hypot(ie, in_) + b * (ie * de + in_ * dn)
        return max(0.05, min(1.0, 1.0 - (k * v_sp - held) / v_sp))

    def _path(self, p: Path, dt: float) -> None:
        s = self.state
        (e0, n0, u0), (e1, n1, u1) = p.start, p.end
        h = math.hypot(e1 - e0, n1 - n0)
        rate = 1.0
        if h > 1e-6 and self.lag_k > 0:
            rate = self._lag(dt, p.profile.at(p.t)[1], (e1 - e0) / h, (n1 - n0) / h)
        p.t = min(p.t + dt * rate, p.profile.duration)
        dist, speed, _ = p.profile.at(p.t)
        speed *= rate
        total = h if h > 1e-6 else abs(u1 - u0)
        f = 1.0 if total < 1e-9 else min(1.0, dist / total)
        old_u = s.u
        s.e, s.n, s.u = e0 + (e1 - e0) * f, n0 + (n1 - n0) * f, u0 + (u1 - u0) * f
        if h > 1e-6:
            s.ve, s.vn = (e1 - e0) / h * speed, (n1 - n0) / h * speed
        else:
            s.ve = s.vn = 0.0
        s.vu = (s.u - old_u) / dt
        if s.u > 0.05:
            s.on_ground = False

    def _descend(self, d: Descent, dt: float) -> None:
        s = self.state
        self._lag(dt, 0.0)
        s.ve = s.vn = 0.0
        if d.drift_to is not None:
            de, dn = d.drift_to[0] - s.e, d.drift_to[1] - s.n
            dist = math.hypot(de, dn)
            if dist > 1e-3:
                v = min(d.drift_speed, dist / dt, math.sqrt(2.0 * dist))  # eases in over the last metres
                s.ve, s.vn = de / dist * v, dn / dist * v
                s.e, s.n = s.e + s.ve * dt, s.n + s.vn * dt
        want = -abs(d.speed(s.u))
        dv = max(-d.accel * dt, min(d.accel * dt, want - s.vu))
        s.vu += dv
        s.u += s.vu * dt
        if s.u <= 0.0:
            if not s.on_ground:
                self.touchdown = -s.vu
            s.u, s.vu, s.on_ground = 0.0, 0.0, True

    def _attitude(self, dt: float) -> None:
        """Face the direction of travel (rate limited); tilt follows the horizontal acceleration."""
        s = self.state
        if s.ground_speed > 0.5:
            err = (math.atan2(s.ve, s.vn) - s.yaw + math.pi) % (2 * math.pi) - math.pi
            step = math.radians(self.yaw_rate_deg) * dt
            s.yaw = (s.yaw + max(-step, min(step, err))) % (2 * math.pi)
        ae, an = s.accel
        fwd = ae * math.sin(s.yaw) + an * math.cos(s.yaw)
        right = ae * math.cos(s.yaw) - an * math.sin(s.yaw)
        s.pitch = -math.atan2(fwd, GRAVITY)
        s.roll = math.atan2(right, GRAVITY)

    def airspeed(self) -> float:
        s = self.state
        return math.hypot(s.ve - self.wind[0], s.vn - self.wind[1])
