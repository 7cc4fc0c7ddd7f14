"""The Coverage Planner's free points on the exact metric (the visibility planner's): where P_adj may go.

Candidates are the points of a square lattice centred on the checkpoint (spacing `cell_m`, 1 m by
default) that lie in the free space exactly (outside every inflated obstacle, inside the boundary)
and in the start's part of it (path/free_space.py). Shapely only: `validate` asks the same search.
"""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.coverage.candidates import WIDEN_FACTOR, Candidates
from gcs_planner.errors import PlanningError
from gcs_planner.field.scene import Scene
from gcs_planner.path.free_space import FreeSpace

DEFAULT_SPACING_M = 1.0
MAX_LATTICE = 20_000  # points per checkpoint at its widest search: a coarser lattice beyond that


def spacing_for(scene: Scene, limit_m: float) -> float:
    """Lattice spacing: the mission's cell_m (1 m by default), coarser if the lattice would be huge."""
    base = scene.mission.cell_m if scene.mission.cell_m is not None else DEFAULT_SPACING_M
    return max(base, limit_m * math.sqrt(math.pi / MAX_LATTICE))


class FreePoints:
    """Per checkpoint, the reachable free lattice points within its widest search (cached)."""

    def __init__(self, scene: Scene, free: FreeSpace | None = None):
        self.scene = scene
        self.free = free or FreeSpace.from_scene(scene, pad_m=widest_search_m(scene))
        self._lattice: dict[tuple[int, float], tuple[np.ndarray, np.ndarray, float]] = {}

    def _around(self, i: int, limit_m: float) -> tuple[np.ndarray, np.ndarray, float]:
        got = self._lattice.get((i, limit_m))
        if got is None:
            h = spacing_for(self.scene, limit_m)
            n = math.ceil(limit_m / h)
            k = np.arange(-n, n + 1) * h
            gx, gy = np.meshgrid(k, k)
            off = np.column_stack([gx.ravel(), gy.ravel()])
            d = np.hypot(*off.T)
            keep = d <= limit_m + 1e-9
            xy = self.scene.points[i] + off[keep]
            d = d[keep]
            ok = self.free.reachable(xy)
            order = np.argsort(d[ok], kind="stable")
            got = self._lattice[(i, limit_m)] = (xy[ok][order], d[ok][order], h)
        return got

    def candidates(self, i: int, radius_m: float, limit_m: float) -> Candidates:
        """Reachable free points within `radius_m` of checkpoint i, widening up to `limit_m`."""
        xy, d, h = self._around(i, limit_m)
        radius = max(radius_m, 0.0)
        widened = False
        while True:
            keep = d <= radius + 1e-9
            if keep.any():
                return Candidates(
                    rc=np.zeros((0, 2), dtype=np.int64),
                    xy=xy[keep],
                    d=d[keep],
                    radius_m=radius,
                    widened=widened,
                )
            if radius >= limit_m:
                name = self.scene.names[i]
                raise PlanningError(
                    f"checkpoint {name!r}: no reachable free point within {limit_m:g} m, so no photo can "
                    "cover any of its target circle; move it, shrink the obstacle or lower --safety-margin-m"
                )
            radius = min(max(radius * WIDEN_FACTOR, 2 * h), limit_m)
            widened = True


def widest_search_m(scene: Scene) -> float:
    """How far from a checkpoint the search may go: twice the largest coverage radius or R."""
    r = float(scene.radii.max(initial=0.0))
    return max(2.0 * r, scene.mission.search_radius_m)
