"""Multi-target Dijkstra and bounded distance fields on the 8-connected grid.

One search per source settles cells in cost order and stops as soon as every target is final, so
a source far from nothing but its near targets explores only a small disc. Costs are in cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs_planner.path import kernel
from gcs_planner.path.kernel import PaddedGrid, Workspace


@dataclass(frozen=True)
class MultiTarget:
    """Result of one search: `dist[t]` (cells, inf if unreachable) and the tree to extract paths."""

    dist: np.ndarray
    end_cell: np.ndarray  # padded flat goal cell through which each target is reached (-1: unreachable)
    pg: PaddedGrid
    _pred: np.ndarray  # a snapshot of the predecessor array

    @property
    def cols(self) -> int:
        return self.pg.cols

    def path(self, t: int) -> np.ndarray | None:
        """(k, 2) row/col cells from the source to target t."""
        if self.end_cell[t] < 0:
            return None
        return self.pg.rc(kernel.trace(self._pred, np.int64(self.end_cell[t])))


def multi_target(
    blocked: np.ndarray,
    source_rc: np.ndarray,
    targets_rc: np.ndarray,
    ws: Workspace | None = None,
    pg: PaddedGrid | None = None,
) -> MultiTarget:
    """Distances from one source cell to many target cells, stopping when all are settled."""
    pg = pg or PaddedGrid(blocked, 8)
    targets_rc = np.atleast_2d(np.asarray(targets_rc, dtype=np.int64))
    src = np.atleast_1d(pg.index(int(source_rc[0]), int(source_rc[1])))
    goal = pg.index(targets_rc[:, 0], targets_rc[:, 1])
    ws = ws or Workspace(len(pg.flat))
    best, cell, _ = kernel.run(
        ws, pg, src, np.zeros(1), goal, np.arange(len(goal)), np.zeros(len(goal)), len(goal)
    )
    return MultiTarget(dist=best, end_cell=cell, pg=pg, _pred=ws.pred.copy())


def distance_field(
    blocked: np.ndarray,
    source_rc: np.ndarray,
    max_cost: float = np.inf,
    source_cost: np.ndarray | None = None,
    ws: Workspace | None = None,
    pg: PaddedGrid | None = None,
) -> np.ndarray:
    """(rows, cols) obstacle-aware cost in cells from the source cell(s), inf beyond `max_cost`.

    `source_rc` may be (2,) or (k, 2) with `source_cost` (k,) initial costs (a continuous point
    connected to several cells). Only cells within `max_cost` are explored.
    """
    rows, cols = blocked.shape
    pg = pg or PaddedGrid(blocked, 8)
    src_rc = np.atleast_2d(np.asarray(source_rc, dtype=np.int64))
    src = pg.index(src_rc[:, 0], src_rc[:, 1])
    cost = np.zeros(len(src)) if source_cost is None else np.asarray(source_cost, dtype=np.float64)
    ws = ws or Workspace(len(pg.flat))
    empty_i = np.zeros(0, dtype=np.int64)
    kernel.run(ws, pg, src, cost, empty_i, empty_i, np.zeros(0), 0, max_cost=max_cost)
    out = np.empty(rows * cols)
    kernel.collect(ws.state, ws.g, np.int64(ws.gen), np.int64(pg.cols_p), np.int64(rows), np.int64(cols), out)
    return out.reshape(rows, cols)
