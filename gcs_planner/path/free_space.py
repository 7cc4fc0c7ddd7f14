"""The free space the UAV may fly in, exactly: the boundary (or an open box) minus the inflated obstacles.

Shapely only, no numba or scipy, so that `validate` stays quick. Its connected parts are what
"reachable from the start" means for the visibility planner and for the Coverage Planner's free
points. (The visibility graph pushes its corners 3 cm into free space, so a gap between two
inflated obstacles narrower than about 6 cm is open here but not flown: `plan` then names the
points it cannot reach.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from gcs_planner.field.scene import Scene

OPEN_PAD_M = 100.0  # without a boundary: room round everything, so the outside is one connected part


@dataclass(frozen=True)
class FreeSpace:
    """`parts` are the connected parts of the free space; `home` the one holding the start."""

    parts: tuple[Polygon, ...]
    home: int
    _tree: shapely.STRtree
    _obstacles: shapely.STRtree
    _boundary: Polygon | None

    @classmethod
    def from_scene(cls, scene: Scene, pad_m: float = 0.0) -> FreeSpace:
        """`pad_m`: how far outside everything an open field (no boundary) must still be free."""
        if scene.boundary is not None:
            room: Polygon = scene.boundary
        else:
            xmin, ymin, xmax, ymax = scene.bounds()
            pad = OPEN_PAD_M + pad_m
            room = box(xmin - pad, ymin - pad, xmax + pad, ymax + pad)
        free = room if scene.inflated.is_empty else room.difference(scene.inflated)
        parts = tuple(p for p in shapely.get_parts(free) if isinstance(p, Polygon) and not p.is_empty)
        obstacles = [] if scene.inflated.is_empty else list(shapely.get_parts(scene.inflated))
        for p in parts:
            shapely.prepare(p)
        tree = shapely.STRtree(np.array(parts, dtype=object))
        fs = cls(parts, -1, tree, shapely.STRtree(np.array(obstacles, dtype=object)), scene.boundary)
        home = int(fs.part_of(scene.start[None])[0])
        return cls(parts, home, tree, fs._obstacles, scene.boundary)

    def points_free(self, xy: np.ndarray) -> np.ndarray:
        """(k,) bool: outside every inflated obstacle (not even touching) and inside the boundary."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        pts = shapely.points(xy)
        ok = np.ones(len(xy), dtype=bool)
        if len(xy):
            ok[self._obstacles.query(pts, predicate="intersects")[0]] = False
            if self._boundary is not None:
                ok &= shapely.covers(self._boundary, pts)
        return ok

    def part_of(self, xy: np.ndarray) -> np.ndarray:
        """(k,) index of the part each free point lies in (-1: not free)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        out = np.full(len(xy), -1, dtype=np.int64)
        if len(xy) == 0:
            return out
        free = self.points_free(xy)
        idx = np.flatnonzero(free)
        pt, part = self._tree.query(shapely.points(xy[idx]), predicate="intersects")
        out[idx[pt[::-1]]] = part[::-1]  # a point on two parts' shared vertex: the first part
        return out

    def reachable(self, xy: np.ndarray) -> np.ndarray:
        """(k,) bool: free and in the start's part."""
        return self.part_of(xy) == self.home

    def distance_to_home(self, xy: np.ndarray) -> np.ndarray:
        """(k,) metres from each point to the start's part (0 inside it)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        if self.home < 0:
            return np.full(len(xy), np.inf)
        return shapely.distance(self.parts[self.home], shapely.points(xy))
