"""Line of sight: exact against the inflated obstacles and the boundary (shapely), fast on the grid (numba).

The exact check is what a leg must pass before it is flown. The grid check is a conservative
filter for smoothing: a blocked cell is any cell that may touch an inflated obstacle, so a segment
whose supercover crosses only free cells is clear (the exact check still confirms it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numba import njit
from shapely.geometry import MultiPolygon, Polygon

from gcs_planner.grid import Grid


@dataclass(frozen=True)
class Clearance:
    """Exact segment checks. Obstacles are the inflated polygon parts in an STR tree (0.3 us a query)."""

    parts: np.ndarray  # shapely Polygons, the parts of the inflated obstacles
    tree: shapely.STRtree
    boundary: Polygon | None

    @classmethod
    def build(cls, inflated: Polygon | MultiPolygon, boundary: Polygon | None) -> Clearance:
        parts = (
            [] if inflated.is_empty else [p for p in getattr(inflated, "geoms", [inflated]) if not p.is_empty]
        )
        arr = np.array(parts, dtype=object)
        if boundary is not None:
            shapely.prepare(boundary)
        return cls(parts=arr, tree=shapely.STRtree(arr), boundary=boundary)

    @classmethod
    def from_scene(cls, scene) -> Clearance:
        return cls.build(scene.inflated, scene.boundary)

    def segments_clear(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(k,) bool: segment a[i]-b[i] does not touch any inflated obstacle and stays in the boundary."""
        a = np.atleast_2d(np.asarray(a, dtype=np.float64))
        b = np.atleast_2d(np.asarray(b, dtype=np.float64))
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        return self.lines_clear(lines)

    def lines_clear(self, lines: np.ndarray) -> np.ndarray:
        ok = np.ones(len(lines), dtype=bool)
        if len(self.parts):
            hit = self.tree.query(lines, predicate="intersects")
            ok[hit[0]] = False
        if self.boundary is not None:
            idx = np.flatnonzero(ok)
            ok[idx] = shapely.covers(self.boundary, lines[idx])
        return ok

    def polyline_clear(self, poly: np.ndarray) -> bool:
        """Every segment of an (k, 2) polyline is clear."""
        if len(poly) < 2:
            return bool(self.points_free(poly).all())
        return bool(self.segments_clear(poly[:-1], poly[1:]).all())

    def points_free(self, xy: np.ndarray) -> np.ndarray:
        """(k,) bool: the point is outside every inflated obstacle (not even touching) and in the boundary."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        pts = shapely.points(xy)
        ok = np.ones(len(xy), dtype=bool)
        if len(self.parts):
            ok[self.tree.query(pts, predicate="intersects")[0]] = False
        if self.boundary is not None:
            ok &= shapely.covers(self.boundary, pts)
        return ok


@njit(cache=True, nogil=True)
def grid_los(blocked, x0, y0, x1, y1):
    """Supercover traversal of the segment in cell units (x = col, y = row): True if all cells are free.

    Where the segment passes exactly through a cell corner both side cells are tested, so the
    result is conservative.
    """
    rows, cols = blocked.shape
    c = math.floor(x0)
    r = math.floor(y0)
    c1 = math.floor(x1)
    r1 = math.floor(y1)
    if r < 0 or r >= rows or c < 0 or c >= cols or blocked[r, c]:
        return False
    dx = x1 - x0
    dy = y1 - y0
    sx = 1 if dx > 0 else -1
    sy = 1 if dy > 0 else -1
    tdx = abs(1.0 / dx) if dx != 0 else np.inf
    tdy = abs(1.0 / dy) if dy != 0 else np.inf
    tx = ((c + 1 - x0) if dx > 0 else (x0 - c)) * tdx if dx != 0 else np.inf
    ty = ((r + 1 - y0) if dy > 0 else (y0 - r)) * tdy if dy != 0 else np.inf
    n = abs(c1 - c) + abs(r1 - r)
    while n > 0:
        if abs(tx - ty) < 1e-12:
            # through a corner: both side cells must be free, then step diagonally
            if 0 <= r + sy < rows and blocked[r + sy, c]:
                return False
            if 0 <= c + sx < cols and blocked[r, c + sx]:
                return False
            c += sx
            r += sy
            tx += tdx
            ty += tdy
            n -= 2
        elif tx < ty:
            c += sx
            tx += tdx
            n -= 1
        else:
            r += sy
            ty += tdy
            n -= 1
        if r < 0 or r >= rows or c < 0 or c >= cols or blocked[r, c]:
            return False
    return True


def grid_segment_clear(grid: Grid, a: np.ndarray, b: np.ndarray) -> bool:
    """Grid line of sight between two ENU points."""
    inv = 1.0 / grid.cell_m
    return bool(
        grid_los(
            grid.blocked,
            (a[0] - grid.x0) * inv,
            (a[1] - grid.y0) * inv,
            (b[0] - grid.x0) * inv,
            (b[1] - grid.y0) * inv,
        )
    )
