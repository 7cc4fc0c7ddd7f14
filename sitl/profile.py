"""One-dimensional speed profiles: how far and how fast the vehicle moves along a straight piece.

Both autopilots plan each straight piece (a mission leg, a climb, the return leg of an RTL) as a
jerk-limited speed profile: a ramp from the entry speed to a peak, a cruise, a ramp to the exit
speed. A ramp here is symmetric in time (jerk phase, constant-acceleration phase, jerk phase), so
its length is always (v0 + v1) / 2 * duration and its time "lost" against cruising at the peak
speed is duration * |v1 - v0| / (2 * peak). How long a ramp takes is the dialect's rule
(`Transition`): from or to rest it is the jerk-limited S-curve with the vehicle's acceleration and
jerk parameters; through a fly-through corner each dialect has its own, measured rule.

Units: metres, seconds, m/s, m/s², m/s³. Pure functions and frozen values only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

#: (v_from, v_to, peak) -> ramp duration in s; the dialect decides (see personality modules).
Transition = Callable[[float, float, float], float]


def t_acc(dv: float, accel: float, jerk: float) -> float:
    """Duration of a jerk-limited speed change of |dv| starting and ending at zero acceleration:
    2 sqrt(dv / jerk) while the acceleration limit is not reached (dv < accel² / jerk), else
    dv / accel + accel / jerk."""
    dv = abs(dv)
    if dv <= 0.0:
        return 0.0
    if dv < accel * accel / jerk:
        return 2.0 * math.sqrt(dv / jerk)
    return dv / accel + accel / jerk


@dataclass(frozen=True)
class Ramp:
    """A speed change v0 -> v1 over `duration` with continuous acceleration (zero at both ends):
    a jerk phase of `tj`, a constant-acceleration phase, a jerk phase of `tj`."""

    v0: float
    v1: float
    duration: float
    tj: float

    @staticmethod
    def make(v0: float, v1: float, duration: float, jerk: float) -> Ramp:
        """The ramp of this duration whose jerk is `jerk` (or higher when the ramp is too short)."""
        dv = abs(v1 - v0)
        if duration <= 0.0 or dv <= 1e-12:
            return Ramp(v0, v1, max(duration, 0.0), 0.0)
        disc = duration * duration - 4.0 * dv / jerk
        tj = duration / 2.0 if disc <= 0.0 else (duration - math.sqrt(disc)) / 2.0
        return Ramp(v0, v1, duration, min(tj, duration / 2.0))

    @property
    def length(self) -> float:
        return 0.5 * (self.v0 + self.v1) * self.duration

    def at(self, t: float) -> tuple[float, float, float]:
        """(distance, speed, acceleration) t seconds into the ramp."""
        T, tj, v0, v1 = self.duration, self.tj, self.v0, self.v1
        t = min(max(t, 0.0), T)
        dv = v1 - v0
        if T <= 0.0 or abs(dv) <= 1e-12 or tj <= 0.0:
            return v0 * t, v0, 0.0
        s = 1.0 if dv > 0 else -1.0
        j = abs(dv) / (tj * (T - tj))  # jerk actually used
        a_peak = j * tj
        if t <= tj:
            return v0 * t + s * j * t**3 / 6.0, v0 + s * j * t * t / 2.0, s * j * t
        if t <= T - tj:
            v_tj = v0 + s * j * tj * tj / 2.0
            d_tj = v0 * tj + s * j * tj**3 / 6.0
            dt = t - tj
            return d_tj + v_tj * dt + s * a_peak * dt * dt / 2.0, v_tj + s * a_peak * dt, s * a_peak
        u = T - t
        return self.length - (v1 * u - s * j * u**3 / 6.0), v1 - s * j * u * u / 2.0, s * j * u


@dataclass(frozen=True)
class Profile:
    """Ramp in, cruise, ramp out over a straight piece of `length` metres."""

    ramp_in: Ramp
    cruise_speed: float
    cruise_time: float
    ramp_out: Ramp

    @property
    def duration(self) -> float:
        return self.ramp_in.duration + self.cruise_time + self.ramp_out.duration

    @property
    def length(self) -> float:
        return self.ramp_in.length + self.cruise_speed * self.cruise_time + self.ramp_out.length

    @property
    def exit_speed(self) -> float:
        return self.ramp_out.v1

    def at(self, t: float) -> tuple[float, float, float]:
        """(distance, speed, acceleration) t seconds after the start of the piece."""
        a, c = self.ramp_in, self.cruise_time
        if t <= a.duration:
            return a.at(t)
        t -= a.duration
        if t <= c:
            return a.length + self.cruise_speed * t, self.cruise_speed, 0.0
        d, v, acc = self.ramp_out.at(t - c)
        return a.length + self.cruise_speed * c + d, v, acc

    def stretched(self, factor: float) -> Profile:
        """The same path `factor` times slower (speeds / factor): ArduCopter crawls short legs."""
        if factor <= 1.0:
            return self

        def slow(r: Ramp) -> Ramp:
            return Ramp(r.v0 / factor, r.v1 / factor, r.duration * factor, r.tj * factor)

        return Profile(
            slow(self.ramp_in), self.cruise_speed / factor, self.cruise_time * factor, slow(self.ramp_out)
        )


def plan(
    length: float,
    v_in: float,
    v_out: float,
    v_max: float,
    transition: Transition,
    jerk: float,
) -> Profile:
    """The fastest profile over `length` from v_in to v_out not faster than v_max, with ramps as
    long as `transition` says. The peak is lowered (bisection) when both ramps do not fit; when
    even the direct ramp from v_in to v_out does not fit, one ramp covers the piece exactly."""
    v_max = max(v_max, 1e-3)
    v_in, v_out = min(v_in, v_max), min(v_out, v_max)
    length = max(length, 0.0)

    def ramps(vp: float) -> tuple[Ramp, Ramp]:
        r_in = Ramp.make(v_in, vp, transition(v_in, vp, vp), jerk)
        r_out = Ramp.make(vp, v_out, transition(vp, v_out, vp), jerk)
        return r_in, r_out

    r_in, r_out = ramps(v_max)
    need = r_in.length + r_out.length
    if need <= length:
        return Profile(r_in, v_max, (length - need) / v_max, r_out)
    lo, hi = max(v_in, v_out), v_max
    r_in, r_out = ramps(lo)
    if r_in.length + r_out.length > length:
        # Not even the direct speed change fits: one ramp that ends exactly at the end.
        mean = max(0.5 * (v_in + v_out), 1e-3)
        return Profile(
            Ramp.make(v_in, v_in, 0.0, jerk), v_in, 0.0, Ramp.make(v_in, v_out, length / mean, jerk)
        )
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        r_in, r_out = ramps(mid)
        if r_in.length + r_out.length > length:
            hi = mid
        else:
            lo = mid
    r_in, r_out = ramps(lo)
    rest = max(0.0, length - r_in.length - r_out.length)
    return Profile(r_in, lo, rest / lo if lo > 0 else 0.0, r_out)


def scurve(accel: float, jerk: float) -> Transition:
    """The plain jerk-limited rule: every speed change takes t_acc(dv) with these limits."""

    def rule(v0: float, v1: float, _peak: float) -> float:
        return t_acc(v1 - v0, accel, jerk)

    return rule


def stop_to_stop_peak(length: float, v_max: float, accel: float, jerk: float) -> float:
    """Peak speed of a jerk-limited profile that starts and ends at rest over `length`."""
    p = plan(length, 0.0, 0.0, v_max, scurve(accel, jerk), jerk)
    return p.cruise_speed


def stop_to_stop_time(length: float, v_max: float, accel: float, jerk: float) -> float:
    return plan(length, 0.0, 0.0, v_max, scurve(accel, jerk), jerk).duration
