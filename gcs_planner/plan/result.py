"""The planners' result: a plain record of arrays, so it pickles for the picture helper
(`report/painter.py`) without importing the planners, numba or scipy."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned route in ENU. Checkpoint arrays are indexed like `scene.points`."""

    scene: Scene
    grid: Grid | None  # None: the visibility planner needs no grid
    order: np.ndarray  # checkpoint indices in visiting order
    visit_xy: np.ndarray  # (n, 2) the point flown to for each checkpoint
    relocated: np.ndarray  # (n,) bool
    widened: np.ndarray  # (n,) bool: no free point within R, the search went wider
    offset_m: np.ndarray  # (n,) distance from the checkpoint to the point flown to
    coverage_loss_pct: np.ndarray  # (n,)
    path: np.ndarray  # (k, 2) start -> finish polyline
    visit_vertex: np.ndarray  # (n,) index into `path` where each checkpoint is visited
    length_m: float
    straight_line_tour_m: float
    straight_line_order: np.ndarray  # checkpoint indices of the straight-line TSP (obstacles ignored)
    paper_mode_length_m: float | None
    search_radius_m: float
    d_weight: float
    cp_rounds_used: int
    planning_time_s: float
    seed: int

    @property
    def mean_coverage_loss_pct(self) -> float:
        return float(self.coverage_loss_pct.mean()) if len(self.coverage_loss_pct) else 0.0

    @property
    def worst_coverage_loss_pct(self) -> float:
        return float(self.coverage_loss_pct.max()) if len(self.coverage_loss_pct) else 0.0
