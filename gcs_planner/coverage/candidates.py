"""Relocation of unreachable checkpoints (paper Eq. 3.3-3.4), on the grid (the grid Path Planner's
metric; free_points.py and metric.py hold the exact one the visibility planner uses).

A checkpoint under a tree crown or a roof cannot be flown to. Its candidate substitutes P_adj are
the free grid cells within the search radius R that the start can reach; the chosen one minimises
a + b + w * d, where a and b are the obstacle-aware distances from the previous and to the next
point of the current route and d is the offset from the checkpoint (w = 1 is the paper's rule).
With no free cell within R the search widens, and the relocation is reported as widened, up to
the distance at which the photo would miss the target circle entirely (2 x the coverage radius):
beyond that no point serves the checkpoint, and it is an error that names it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gcs_planner.errors import PlanningError
from gcs_planner.field.grid import Grid

if TYPE_CHECKING:  # numba and scipy load only when the grid metric is used (not for `validate`)
    from gcs_planner.path.kernel import PaddedGrid, Workspace

WIDEN_FACTOR = 1.5


@dataclass(frozen=True)
class Candidates:
    """Free cells a checkpoint may move to: centres `xy`, offsets `d` (m), `widened` beyond R."""

    rc: np.ndarray
    xy: np.ndarray
    d: np.ndarray
    radius_m: float
    widened: bool


def reachable_mask(grid: Grid, start_xy: np.ndarray) -> np.ndarray:
    """Free cells connected to the start's cell (4-connectivity equals 8 without corner cutting)."""
    from scipy import ndimage

    labels, _ = ndimage.label(~grid.blocked)
    rc = _nearest_free(grid, start_xy)
    return labels == labels[rc[0], rc[1]]


def _nearest_free(grid: Grid, xy: np.ndarray) -> np.ndarray:
    """The free cell nearest to a point (the point's own cell when free)."""
    rc = grid.cells(np.asarray(xy, dtype=float))[0]
    rows, cols = grid.shape
    for radius in range(0, max(rows, cols)):
        r0, r1 = max(0, rc[0] - radius), min(rows, rc[0] + radius + 1)
        c0, c1 = max(0, rc[1] - radius), min(cols, rc[1] + radius + 1)
        window = ~grid.blocked[r0:r1, c0:c1]
        if window.any():
            rr, cc = np.nonzero(window)
            cells = np.column_stack([rr + r0, cc + c0])
            d = np.hypot(*(grid.centers(cells) - xy).T)
            return cells[int(np.argmin(d))]
    raise PlanningError("the grid has no free cell")


def candidates(
    grid: Grid, reachable: np.ndarray, point: np.ndarray, radius_m: float, limit_m: float, name: str
) -> Candidates:
    """Reachable free cells within `radius_m` of the point, widening up to `limit_m` when there are none."""
    radius = max(radius_m, 0.0)
    widened = False
    while True:
        reach = radius
        rows, cols = grid.shape
        rc = grid.cells(point)[0]
        span = math.ceil(reach / grid.cell_m) + 1
        r0, r1 = max(0, rc[0] - span), min(rows, rc[0] + span + 1)
        c0, c1 = max(0, rc[1] - span), min(cols, rc[1] + span + 1)
        rr, cc = np.nonzero(reachable[r0:r1, c0:c1])
        cells = np.column_stack([rr + r0, cc + c0])
        xy = grid.centers(cells) if len(cells) else np.zeros((0, 2))
        d = np.hypot(*(xy - point).T) if len(cells) else np.zeros(0)
        keep = d <= radius + 1e-9
        if np.any(keep):
            return Candidates(rc=cells[keep], xy=xy[keep], d=d[keep], radius_m=radius, widened=widened)
        if radius >= limit_m:
            raise PlanningError(
                f"checkpoint {name!r}: no reachable free point within {limit_m:g} m, so no photo can cover "
                "any of its target circle; move it, shrink the obstacle or lower --safety-margin-m"
            )
        radius = min(max(radius * WIDEN_FACTOR, 2 * grid.cell_m), limit_m)
        widened = True


class FieldCache:
    """Distance fields by source point, reused across CP rounds and sweep candidates (same grid)."""

    def __init__(self, max_fields: int = 64) -> None:
        self._fields: dict[bytes, tuple[float, np.ndarray]] = {}
        self._max = max_fields  # a field is a full grid of float64: bound the memory
        self._grid: Grid | None = None  # the grid the padded copy and the workspace belong to
        self._pg: PaddedGrid | None = None
        self._ws: Workspace | None = None

    def get(self, grid: Grid, source_xy: np.ndarray, max_m: float) -> np.ndarray:
        """Metres from the point to every cell (grid cost; inf beyond `max_m` or unreachable)."""
        key = np.asarray(source_xy, dtype=float).tobytes()
        got = self._fields.get(key)
        if got is not None and got[0] >= max_m:
            return got[1]
        from gcs_planner.path.dijkstra import distance_field
        from gcs_planner.path.kernel import PaddedGrid, Workspace

        max_m = max(2.0 * max_m, 150.0)  # explore generously once: later asks from this source hit
        src = _nearest_free(grid, source_xy)
        offset = float(np.hypot(*(grid.centers(src[None])[0] - source_xy)))
        if self._grid is not grid:
            self._fields.clear()
            self._grid, self._pg = grid, PaddedGrid(grid.blocked, 8)
            self._ws = Workspace(len(self._pg.flat))
        cost = distance_field(grid.blocked, src, max_cost=max_m / grid.cell_m, ws=self._ws, pg=self._pg)
        field = offset + cost * grid.cell_m
        if len(self._fields) >= self._max:
            self._fields.pop(next(iter(self._fields)))
        self._fields[key] = (max_m, field)
        return field


def grid_distances(
    grid: Grid, source_xy: np.ndarray, targets_rc: np.ndarray, max_m: float, cache: FieldCache | None = None
) -> np.ndarray:
    """Obstacle-aware metres from a point to target cells (grid cost; inf beyond `max_m`)."""
    field = (cache or FieldCache()).get(grid, source_xy, max_m)
    return field[targets_rc[:, 0], targets_rc[:, 1]]


def choose(cands: Candidates, a: np.ndarray, b: np.ndarray, d_weight: float) -> int:
    """Index of the candidate minimising a + b + w * d (ties: the smaller offset)."""
    cost = a + b + d_weight * cands.d
    if not np.any(np.isfinite(cost)):
        return int(np.argmin(cands.d))
    return int(np.lexsort((cands.d, cost))[0])
