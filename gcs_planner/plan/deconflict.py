"""Keep the vehicles of a fleet apart: an altitude layer each, takeoffs one after the other, and a
check over time that no two come closer than the separation while on the same layer.

The check flies each vehicle on a simple timeline (vertical climb and descent at the vehicle's
rates, legs at the mission speed, the hold at every checkpoint, a battery change between sorties)
and samples all vehicles together. Two vehicles conflict when their horizontal distance is below
`separation_m` while their heights differ by less than `layer_m` (climbing or descending through
another's layer at the start, or both on the ground is not flying). A conflict delays the later
takeoff until the timeline is clear (landings are sequenced by those delays).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs_planner.plan.flight_time import VehicleLimits

LAYER_M = 5.0  # vertical distance between two vehicles' cruise altitudes
SEPARATION_M = 10.0  # horizontal distance two vehicles on one layer must keep
BATTERY_CHANGE_S = 120.0  # on the ground between two sorties of one vehicle
SAMPLE_S = 0.5
DELAY_STEP_S = 5.0
MAX_DELAYS = 400


@dataclass(frozen=True)
class Deconfliction:
    altitudes_m: tuple[float, ...]
    takeoff_at_s: tuple[float, ...]
    min_separation_m: float  # smallest horizontal distance on a shared layer (inf: never shared)
    closest: tuple[int, int, float] | None  # (vehicle a, vehicle b, time s), 1-based vehicles
    ok: bool

    def as_dict(self, separation_m: float = SEPARATION_M) -> dict:
        return {
            "method": "altitude layers, takeoffs sequenced; separation checked on a timeline",
            "layer_m": LAYER_M,
            "separation_m": separation_m,
            "altitudes_m": list(self.altitudes_m),
            "takeoff_at_s": [round(t, 1) for t in self.takeoff_at_s],
            "min_separation_m": None
            if not np.isfinite(self.min_separation_m)
            else round(self.min_separation_m, 2),
            "closest": None
            if self.closest is None
            else {"vehicles": list(self.closest[:2]), "t_s": round(self.closest[2], 1)},
            "ok": self.ok,
            "battery_change_s": BATTERY_CHANGE_S,
        }


def layers(base_m: float, vehicles: int) -> tuple[float, ...]:
    return tuple(base_m + k * LAYER_M for k in range(vehicles))


def timeline(
    sorties: list[tuple[np.ndarray, np.ndarray]], altitude_m: float, speed_m_s: float, hold_s: float,
    limits: VehicleLimits,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(times, (m, 3) positions) of one vehicle from its own takeoff: each sortie (ENU path, the
    indices of its stop vertices) climbed, flown, descended; a battery change between."""
    up, down = _vertical(limits)
    ts: list[float] = []
    ps: list[tuple[float, float, float]] = []
    t = 0.0
    for k, (path, stops) in enumerate(sorties):
        if k:
            t += BATTERY_CHANGE_S
        x0, y0 = path[0]
        ts += [t]
        ps += [(x0, y0, 0.0)]
        t += altitude_m / up
        ts += [t]
        ps += [(x0, y0, altitude_m)]
        stop = set(int(i) for i in stops)
        for i in range(1, len(path)):
            t += float(np.hypot(*(path[i] - path[i - 1]))) / speed_m_s
            ts.append(t)
            ps.append((float(path[i][0]), float(path[i][1]), altitude_m))
            if i in stop and hold_s > 0:
                t += hold_s
                ts.append(t)
                ps.append((float(path[i][0]), float(path[i][1]), altitude_m))
        t += altitude_m / down
        ts.append(t)
        ps.append((float(path[-1][0]), float(path[-1][1]), 0.0))
    return np.array(ts), np.array(ps)


def _vertical(limits: VehicleLimits) -> tuple[float, float]:
    if limits.dialect == "ardupilot":
        return limits.get("WPNAV_SPEED_UP") / 100.0, limits.get("WPNAV_SPEED_DN") / 100.0
    return limits.get("MPC_Z_V_AUTO_UP"), limits.get("MPC_Z_V_AUTO_DN")


def _at(ts: np.ndarray, ps: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Positions at times `t` (on the ground at the ends outside the timeline)."""
    out = np.column_stack([np.interp(t, ts, ps[:, d]) for d in range(3)])
    out[(t < ts[0]) | (t > ts[-1]), 2] = 0.0
    return out


def deconflict(
    timelines: list[tuple[np.ndarray, np.ndarray]], altitudes: tuple[float, ...], gap_s: float,
    separation_m: float = SEPARATION_M,
) -> Deconfliction:  # fmt: skip
    """Takeoffs `gap_s` apart, later ones delayed until no two vehicles conflict."""
    k = len(timelines)
    offsets = [i * gap_s for i in range(k)]
    for _ in range(MAX_DELAYS):
        hit = _first_conflict(timelines, offsets, separation_m)
        if hit is None:
            break
        a, b, _t, _d = hit
        offsets[max(a, b, key=lambda q: offsets[q])] += DELAY_STEP_S
    hit = _first_conflict(timelines, offsets, separation_m)
    closest = _closest(timelines, offsets)
    return Deconfliction(
        altitudes_m=altitudes,
        takeoff_at_s=tuple(offsets),
        min_separation_m=closest[3] if closest else float("inf"),
        closest=None if closest is None else (closest[0] + 1, closest[1] + 1, closest[2]),
        ok=hit is None,
    )


def _pairs(timelines, offsets):
    end = max(o + ts[-1] for (ts, _), o in zip(timelines, offsets, strict=True))
    t = np.arange(0.0, end + SAMPLE_S, SAMPLE_S)
    pos = [_at(ts + o, ps, t) for (ts, ps), o in zip(timelines, offsets, strict=True)]
    for a in range(len(pos)):
        for b in range(a + 1, len(pos)):
            flying = (pos[a][:, 2] > 0.5) & (pos[b][:, 2] > 0.5)
            shared = flying & (np.abs(pos[a][:, 2] - pos[b][:, 2]) < LAYER_M - 1e-6)
            horiz = np.hypot(pos[a][:, 0] - pos[b][:, 0], pos[a][:, 1] - pos[b][:, 1])
            yield a, b, t, shared, horiz


def _first_conflict(timelines, offsets, separation_m):
    first = None
    for a, b, t, shared, horiz in _pairs(timelines, offsets):
        bad = np.flatnonzero(shared & (horiz < separation_m))
        if len(bad) and (first is None or t[bad[0]] < first[2]):
            first = (a, b, float(t[bad[0]]), float(horiz[bad[0]]))
    return first


def _closest(timelines, offsets):
    best = None
    for a, b, t, shared, horiz in _pairs(timelines, offsets):
        if shared.any():
            i = int(np.argmin(np.where(shared, horiz, np.inf)))
            if best is None or horiz[i] < best[3]:
                best = (a, b, float(t[i]), float(horiz[i]))
    return best
