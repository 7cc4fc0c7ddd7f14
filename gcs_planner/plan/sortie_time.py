"""The flight-time model (flight_time.py) as a cost between the nodes of a sortie.

Every checkpoint is a full stop when the hold is positive, so the model's time of a mission is a
sum over its stop-to-stop legs plus the ends: a sortie home -> c1 -> ... -> ck -> home flies

    T = out(c1) + leg(c1, c2) + ... + leg(ck-1, ck) + back(ck)

where `out` holds the takeoff, the leg out and the stop at c1, `back` the way home (or to the
finish) and the end action, and `leg` a stop-to-stop leg with its corners and the stop at its end.
Each term is the model's own `estimate` of a small profile, minus the profile it extends, so the
sum is the model's figure for the whole sortie (tests/plan/test_sortie_time.py checks it). The
legs follow the obstacle-aware polylines of `Legs` (node layout of field/nodes.py), in ENU metres.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from gcs_planner.path.legs import Legs
from gcs_planner.plan.flight_time import FlightProfile, VehicleLimits, Waypoint, estimate, stop_leg_s

SortieEnd = Literal["rtl", "land"]


@dataclass(frozen=True)
class StopRule:
    """How the mission builder flies a sortie: what the model needs of the mission options."""

    limits: VehicleLimits
    altitude_m: float
    speed_m_s: float
    hold_s: float  # the hold each checkpoint gets as written (ArduCopter: whole seconds)
    accept_m: float  # the acceptance radius written on every waypoint (0: the vehicle's)
    end: SortieEnd = "rtl"  # how a sortie that returns home ends; a separate finish lands


class SortieTimes:
    """t(a, b) in vehicle seconds between matrix nodes: the start is node 0, the finish node
    `finish` (0 on a closed tour), checkpoint k node `first + k`. t(0, c) is `out(c)`, t(c, 0) and
    t(c, finish) are `back(c)`, anything else a leg. Computed on first use and kept."""

    def __init__(self, legs: Legs, finish: int, first: int, rule: StopRule):
        self.legs, self.finish, self.first, self.rule = legs, finish, first, rule
        self._memo: dict[tuple[int, int], float] = {}
        self._base: dict[int, float] = {}
        self._stops: dict[int, float] = {}
        lim = rule.limits
        if lim.dialect == "ardupilot":
            speeds = [lim.get("WPNAV_SPEED") / 100.0, lim.get("RTL_SPEED") / 100.0]
        else:
            speeds = [lim.get("MPC_XY_CRUISE"), lim.get("MPC_XY_VEL_MAX")]
        self._v_top = max(rule.speed_m_s, *speeds)
        self._cut_m = 2.0 * max(rule.accept_m, lim.acceptance_radius_m)
        # every sortie flies out and back, the last one to the finish: one search from each end
        for end in dict.fromkeys((0, finish)):
            legs.prefetch(end, list(range(first, len(legs.points))))

    def __call__(self, a: int, b: int) -> float:
        key = (a, b)
        got = self._memo.get(key)
        if got is None:
            got = self._memo[key] = self._compute(a, b)
        return got

    def floor(self, a: int, b: int) -> float:
        """A lower bound of t(a, b) that prices nothing: the straight distance, less what a
        hold-0 stop's merged corners may cut (two acceptance radii), at the highest speed the model
        flies any part of a sortie (the mission's, the cruise and RTL speeds, the top speed);
        every other term of a leg (stops, dwell, climbs, the end) takes time, never gives it."""
        pa, pb = self.legs.points[a], self.legs.points[b]
        return max(0.0, math.hypot(pa[0] - pb[0], pa[1] - pb[1]) - self._cut_m) / self._v_top

    def sortie(self, nodes: list[int] | np.ndarray) -> float:
        """Time of a sortie given as nodes start, checkpoints..., end (start or finish)."""
        return float(sum(self(int(a), int(b)) for a, b in itertools.pairwise(nodes)))

    def matrix(self, nodes: list[int]) -> np.ndarray:
        """t between every pair of `nodes` (asymmetric: out and back differ; 0 between home nodes)."""
        m = len(nodes)
        out = np.zeros((m, m))
        for i in range(m):
            for j in range(m):
                if i != j and max(nodes[i], nodes[j]) >= self.first:
                    out[i, j] = self(nodes[i], nodes[j])
        return out

    def _wp(self, xy: np.ndarray, stop: bool) -> Waypoint:
        r = self.rule
        return Waypoint((float(xy[0]), float(xy[1])), r.hold_s if stop else 0.0, r.speed_m_s, r.accept_m)

    def _time(self, wps: list[Waypoint], end: SortieEnd, end_xy: np.ndarray) -> float:
        r = self.rule
        profile = FlightProfile(
            r.altitude_m, r.altitude_m, tuple(wps), end, (float(end_xy[0]), float(end_xy[1]))
        )
        return estimate(profile, r.limits).total_s

    def _alone(self, c: int) -> float:
        """Takeoff, out to c along its leg, stop there, land at c: t(0, c)."""
        got = self._base.get(c)
        if got is None:
            got = self._base[c] = self._time(self._out_wps(c), "land", self.legs.points[c])
        return got

    def _stop_at(self, c: int) -> float:
        """Takeoff, straight to c, stop, land at c: what a leg from c extends. After a full stop the
        model flies the next leg alike whatever came before, so the way out need not be the real
        one (its polyline is not needed for every leg from c)."""
        got = self._stops.get(c)
        if got is None:
            got = self._stops[c] = self._time(
                [self._wp(self.legs.points[c], True)], "land", self.legs.points[c]
            )
        return got

    def _out_wps(self, c: int) -> list[Waypoint]:
        path = self.legs.path(0, c)
        return [self._wp(p, False) for p in path[1:-1]] + [self._wp(path[-1], True)]

    def _compute(self, a: int, b: int) -> float:
        if a == b:
            raise ValueError(f"no leg from node {a} to itself")
        if a == 0 and b >= self.first:
            return self._alone(b)
        if a < self.first and b < self.first:
            raise ValueError(f"no sortie leg between home nodes {a} and {b}")
        head = [self._wp(self.legs.points[a], True)]
        path = self.legs.path(a, b)
        if b >= self.first and len(path) == 2:  # most legs: priced as the piece they are
            piece = stop_leg_s(head[0].xy, self._wp(path[-1], True), self.rule.limits)
            if piece is not None:
                return piece
        if b >= self.first:
            wps = head + [self._wp(p, False) for p in path[1:-1]] + [self._wp(path[-1], True)]
            return self._time(wps, "land", path[-1]) - self._stop_at(a)
        end: SortieEnd = "land" if (b != 0 or self.rule.end == "land") else "rtl"
        corners = [self._wp(p, False) for p in path[1:-1]]
        if end == "land":  # the mission flies to the finish and lands there
            corners.append(self._wp(path[-1], False))
        total = self._time(head + corners, end, path[-1])
        if not math.isfinite(total):
            raise ValueError("a sortie must end with RTL or a landing")
        return total - self._stop_at(a)
