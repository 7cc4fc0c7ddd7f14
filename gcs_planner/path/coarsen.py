"""A path an autopilot flies through smoothly: no legs of a metre or two around round obstacles.

A shortest path hugs an inflated round obstacle along its polygon, a waypoint every metre or two.
ArduCopter plans each leg as its own S-curve that must be able to stop at the next waypoint, so it
crawls through such a run (1.4-3.4 s a leg, measured on ArduCopter 4.7 SITL: scenario1 lost ~33 s
to 16 of them); PX4 passes points inside its acceptance radius at once. Here two neighbouring
corners of a short leg are replaced by the one point where their outer legs meet: on a convex run
that point lies outside the polygon, the path grows by a few centimetres, and both new legs are
checked exactly against the inflated obstacles and the boundary before the change is kept.
Visits (checkpoints) are never moved.
"""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.path.clearance import Clearance

MIN_LEG_M = 3.0  # legs shorter than this between two fly-through corners are merged away
MAX_GROWTH_M = 0.5  # a merge may lengthen the path by at most this


def _meet(p0: np.ndarray, p1: np.ndarray, q1: np.ndarray, q0: np.ndarray) -> np.ndarray | None:
    """Where the line p0->p1 (extended past p1) meets the line q0->q1 (extended past q1)."""
    d1, d2 = p1 - p0, q1 - q0
    cross = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(cross) < 1e-12:
        return None
    t = ((q0[0] - p0[0]) * d2[1] - (q0[1] - p0[1]) * d2[0]) / cross
    s = ((q0[0] - p0[0]) * d1[1] - (q0[1] - p0[1]) * d1[0]) / cross
    if t < 1.0 or s < 1.0:  # behind either corner: not a widening of this run
        return None
    return p0 + t * d1


def coarsen(
    path: np.ndarray, keep: np.ndarray, clear: Clearance, min_leg_m: float = MIN_LEG_M
) -> tuple[np.ndarray, np.ndarray]:
    """(path, kept) with short fly-through legs merged away; `keep[i]` marks vertices that must stay
    (start, finish, visits); the returned mask marks where they ended up."""
    pts = [np.asarray(p, dtype=float) for p in path]
    fixed = [bool(k) for k in keep]
    changed = True
    while changed:
        changed = False
        i = 1
        while i + 2 < len(pts):
            a, b = pts[i], pts[i + 1]
            if fixed[i] or fixed[i + 1] or math.dist(a, b) >= min_leg_m:
                i += 1
                continue
            x = _meet(pts[i - 1], a, b, pts[i + 2])
            if x is not None:
                grow = math.dist(pts[i - 1], x) + math.dist(x, pts[i + 2])
                grow -= math.dist(pts[i - 1], a) + math.dist(a, b) + math.dist(b, pts[i + 2])
                seg_a = np.array([pts[i - 1], x])
                seg_b = np.array([x, pts[i + 2]])
                if grow <= MAX_GROWTH_M and bool(
                    clear.segments_clear(np.stack([seg_a[0], seg_b[0]]), np.stack([seg_a[1], seg_b[1]])).all()
                ):
                    pts[i : i + 2] = [x]
                    fixed[i : i + 2] = [False]
                    changed = True
                    continue
            i += 1
    return np.array(pts), np.array(fixed, dtype=bool)
