"""The Coverage Planner's two metrics: where P_adj may go and what a + b costs (Eq. 3.3-3.4).

The rule is the same for both (minimise a + b + w * d, ties to the smaller offset); the metric is
the Path Planner's, so that the point the Coverage Planner picks is priced by the legs the route
will fly:
- `ExactMetric` (visibility planner): free lattice points (free_points.py), a and b the exact
  shortest paths of the same ExactLegs that builds the matrix. Candidates are tried in order of a
  lower bound (straight lines instead of a and b) and the search stops once no untried one can win,
  so a relocation costs a few exact legs, not one per free point.
- `GridMetric` (grid planner, the paper's): free grid cells, a and b from grid distance fields.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from gcs_planner.coverage.candidates import (
    Candidates,
    FieldCache,
    candidates,
    choose,
    grid_distances,
    reachable_mask,
)
from gcs_planner.coverage.free_points import FreePoints
from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene
from gcs_planner.path.exact_legs import ExactLegs

FIRST_CHUNK = 16  # candidates priced exactly per step at first; doubles while the search goes on


class Metric(Protocol):
    def candidates(self, i: int, radius_m: float, limit_m: float) -> Candidates: ...

    def pick(
        self, i: int, cands: Candidates, prev_xy: np.ndarray, next_xy: np.ndarray, d_weight: float
    ) -> int: ...


class ExactMetric:
    """Free lattice points and exact shortest paths (the visibility planner's metric)."""

    def __init__(self, scene: Scene, legs: ExactLegs):
        self.legs = legs
        self.points = FreePoints(scene, legs.free)

    def candidates(self, i: int, radius_m: float, limit_m: float) -> Candidates:
        return self.points.candidates(i, radius_m, limit_m)

    def pick(
        self, i: int, cands: Candidates, prev_xy: np.ndarray, next_xy: np.ndarray, d_weight: float
    ) -> int:
        """argmin of a + b + w * d (then d) over the candidates, pricing exactly only those whose
        straight-line bound can still beat the best found."""
        xy, d = cands.xy, cands.d
        a0 = np.hypot(*(prev_xy - xy).T)
        b0 = np.hypot(*(xy - next_xy).T)
        bound = a0 + b0 + d_weight * d
        order = np.lexsort((d, bound))
        best, best_d, best_k = np.inf, np.inf, -1
        slack = 1e-9 * (1.0 + float(bound.max(initial=0.0)))
        pos, step = 0, FIRST_CHUNK
        while pos < len(order) and bound[order[pos]] <= best + slack:
            chunk = order[pos : pos + step]
            pos += len(chunk)
            step *= 2
            n = len(chunk)
            a = self.legs.lengths(np.repeat(prev_xy[None], n, 0), xy[chunk])[0]
            b = self.legs.lengths(xy[chunk], np.repeat(next_xy[None], n, 0))[0]
            cost = a + b + d_weight * d[chunk]
            for k, c in zip(chunk.tolist(), cost.tolist(), strict=True):
                if c < best or (c == best and d[k] < best_d):
                    best, best_d, best_k = c, float(d[k]), k
        return best_k if best_k >= 0 else int(np.argmin(d))


class GridMetric:
    """Free grid cells and grid distance fields (the grid planner's metric, the paper's)."""

    def __init__(self, scene: Scene, grid: Grid, fields: FieldCache | None = None):
        self.scene = scene
        self.grid = grid
        self.fields = fields or FieldCache()
        self._reachable: np.ndarray | None = None

    def candidates(self, i: int, radius_m: float, limit_m: float) -> Candidates:
        if self._reachable is None:
            self._reachable = reachable_mask(self.grid, self.scene.start)
        return candidates(
            self.grid, self._reachable, self.scene.points[i], radius_m, limit_m, self.scene.names[i]
        )

    def pick(
        self, i: int, cands: Candidates, prev_xy: np.ndarray, next_xy: np.ndarray, d_weight: float
    ) -> int:
        p = self.scene.points[i]
        reach = cands.radius_m + float(np.hypot(*(prev_xy - p))) * 1.5 + 50.0
        a = grid_distances(self.grid, prev_xy, cands.rc, reach, self.fields)
        reach = cands.radius_m + float(np.hypot(*(next_xy - p))) * 1.5 + 50.0
        b = grid_distances(self.grid, next_xy, cands.rc, reach, self.fields)
        return choose(cands, a, b, d_weight)
