"""The Coverage Planner's rounds: candidates for every checkpoint under an obstacle, the first
guess, and one pass of Eq. 3.4 along a visiting order, on the Path Planner's metric (metric.py).

The planner alternates these passes with the Route Planner until the route is stable; `screen`
runs them on one fixed order to price (R, w) candidates quickly.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.coverage.candidates import Candidates
from gcs_planner.coverage.metric import Metric
from gcs_planner.field.nodes import node_points
from gcs_planner.field.scene import Scene


def relocation_candidates(scene: Scene, metric: Metric, radius: float) -> dict[int, Candidates]:
    """Candidate substitutes for every unreachable checkpoint (widened where none lies within R)."""
    out: dict[int, Candidates] = {}
    for i in np.flatnonzero(scene.unreachable).tolist():
        limit = max(radius, 2.0 * float(scene.radii[i]))
        out[i] = metric.candidates(i, radius, limit)
    return out


def nearest_visits(scene: Scene, cands: dict[int, Candidates]) -> np.ndarray:
    """The first CP guess: each relocated checkpoint at its nearest candidate."""
    visit = scene.points.copy()
    for i, c in cands.items():
        visit[i] = c.xy[int(np.argmin(c.d))]
    return visit


def relocate_pass(
    scene: Scene,
    metric: Metric,
    nodes: np.ndarray,
    first: int,
    visit: np.ndarray,
    cands: dict[int, Candidates],
    d_weight: float,
) -> bool:
    """One CP pass along the node order: re-choose each relocated point for its neighbours (Eq. 3.4)."""
    points, _f, _ = node_points(scene, visit)
    moved = False
    for pos in range(1, len(nodes) - 1):
        i = int(nodes[pos]) - first
        if i not in cands:
            continue
        c = cands[i]
        best = c.xy[metric.pick(i, c, points[nodes[pos - 1]], points[nodes[pos + 1]], d_weight)]
        if not np.array_equal(best, visit[i]):
            visit[i] = best
            points[int(nodes[pos])] = best
            moved = True
    return moved
