"""A* on the 8-connected occupancy grid (paper Sec. IV, Eq. 2.0-2.3).

f = G + H: G sums Euclidean step costs (1 for a side step, sqrt(2) for a diagonal, in cells), H is
the Euclidean distance to the goal, admissible and consistent, so the first time the goal is
settled its cost is optimal. A diagonal step needs both side cells free: no corner cutting.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.path import kernel
from gcs_planner.path.kernel import H_EUCLID, H_OCTILE, PAD, PaddedGrid, Workspace


def astar(
    blocked: np.ndarray,
    start_rc: tuple[int, int] | np.ndarray,
    goal_rc: tuple[int, int] | np.ndarray,
    heuristic: str = "euclid",
    ws: Workspace | None = None,
    pg: PaddedGrid | None = None,
) -> tuple[np.ndarray | None, float]:
    """(cells path (k, 2) row/col from start to goal, cost in cells), or (None, inf) if unreachable.

    `heuristic="octile"` (the exact free-space grid distance, with ties broken towards the goal)
    expands far fewer cells on open ground; both give optimal costs. `pg` (a PaddedGrid of
    `blocked`, 8-connected) and `ws` may be passed to reuse them across calls.
    """
    sr, sc, gr, gc = int(start_rc[0]), int(start_rc[1]), int(goal_rc[0]), int(goal_rc[1])
    if blocked[sr, sc] or blocked[gr, gc]:
        return None, float("inf")
    pg = pg or PaddedGrid(blocked, 8)
    ws = ws or Workspace(len(pg.flat))
    s = int(pg.index(sr, sc))
    t = int(pg.index(gr, gc))
    mode = H_EUCLID if heuristic == "euclid" else H_OCTILE
    weight = 1.0 if heuristic == "euclid" else 1.0 + 1e-9
    best, cell, _ = kernel.run(
        ws,
        pg,
        np.array([s]),
        np.zeros(1),
        np.array([t]),
        np.zeros(1, dtype=np.int64),
        np.zeros(1),
        1,
        hmode=mode,
        hrc=(float(gr + PAD), float(gc + PAD)),
        hweight=weight,
    )
    if not np.isfinite(best[0]):
        return None, float("inf")
    path = kernel.trace(ws.pred, np.int64(cell[0]))
    return pg.rc(path), float(best[0])
