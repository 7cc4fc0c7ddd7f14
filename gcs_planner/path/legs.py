"""The distance matrix and leg polylines the route pipeline flies.

Straight legs (all pairs checked at once, exactly) cost their Euclidean length. Every obstructed
pair gets an A* search on the grid from the cells its first point connects to, to the cells its
second point connects to (an octile heuristic, exact on open ground, so a search expands little
more than its corridor: ~1 ms for a 2 km leg, where a multi-target Dijkstra per source settles most
of a 4 M-cell grid, ~1.7 s), then every obstructed leg is smoothed and verified exactly clear.
`dist` holds the smoothed lengths, closed under concatenation (a leg through another point is
used when shorter, e.g. to leave a pocket the grid cannot enter).
"""

from __future__ import annotations

import itertools
import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.ndimage import label
from scipy.sparse.csgraph import shortest_path

from gcs_planner.errors import PlanningError
from gcs_planner.grid import Grid
from gcs_planner.path import kernel
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.kernel import H_NONE, H_OCTILE, Workspace
from gcs_planner.path.smoothing import polyline_length, smooth_legs
from gcs_planner.path.visibility import build_graph, shortest_paths
from gcs_planner.scene import Scene

CONNECT_CELLS = 8  # how far (in cells) a point looks for free cells it can see
CONNECT_SLACK = 1.5  # keep every visible free cell within nearest + this many cells


@dataclass(frozen=True)
class Legs:
    """Obstacle-aware legs between `points` (as given).

    `dist[i, j]`: length of `path(i, j)` in metres (Euclidean where `straight`); symmetric, zero on
    the diagonal. `path` polylines are exactly clear of the inflated obstacles and inside the boundary.
    """

    points: np.ndarray
    dist: np.ndarray
    straight: np.ndarray
    grid_dist: np.ndarray  # length of the unsmoothed leg (grid path; Euclidean where straight), metres
    _paths: dict[tuple[int, int], np.ndarray] = field(repr=False)
    _via: np.ndarray = field(repr=False)  # predecessor matrix of the concatenation closure

    def path(self, i: int, j: int) -> np.ndarray:
        """(k, 2) ENU polyline from points[i] to points[j]; path(j, i) is its reverse."""
        if i == j:
            return self.points[[i, i]].copy()
        if i > j:
            return self.path(j, i)[::-1].copy()
        got = self._paths.get((i, j))
        if got is None:
            chain = [j]
            while chain[-1] != i:
                chain.append(int(self._via[i, chain[-1]]))
            chain = chain[::-1]
            got = np.vstack(
                [
                    self.path(a, b)[: None if k == len(chain) - 2 else -1]
                    for k, (a, b) in enumerate(itertools.pairwise(chain))
                ]
            )
            self._paths[(i, j)] = got
        return got.copy()


def compute_legs(
    scene: Scene,
    grid: Grid,
    points: np.ndarray,
    planner: Literal["grid", "visibility"] = "grid",
    search: Literal["astar", "dijkstra"] = "astar",
    workers: int | None = None,
) -> Legs:
    """Distances and polylines between all `points`; raises PlanningError with `.unreachable` indices."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    m = len(pts)
    clear = Clearance.from_scene(scene)
    bad = np.flatnonzero(~clear.points_free(pts)).tolist() if m else []
    if bad:
        _raise(bad, "inside an inflated obstacle or outside the boundary")
    iu, ju = np.triu_indices(m, k=1)
    same = np.all(pts[iu] == pts[ju], axis=1)
    ok = same | clear.segments_clear(pts[iu], pts[ju])
    straight = np.eye(m, dtype=bool)
    straight[iu, ju] = straight[ju, iu] = ok
    eucl = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    dist = np.where(straight, eucl, np.inf)
    paths: dict[tuple[int, int], np.ndarray] = {}
    raw_dist = dist.copy()
    oi, oj = iu[~ok], ju[~ok]
    if len(oi):
        if planner == "visibility":
            found = _visibility_legs(scene, clear, pts, oi, oj)
        else:
            found = _grid_legs(scene, grid, clear, pts, oi, oj, search, workers, raw_dist)
        for (i, j), poly in found.items():
            paths[(i, j)] = poly
            dist[i, j] = dist[j, i] = polyline_length(poly)
            if planner == "visibility":
                raw_dist[i, j] = raw_dist[j, i] = dist[i, j]
    closed, via = shortest_path(
        np.where(np.isfinite(dist), dist, 0.0), directed=False, return_predecessors=True
    )
    # scipy treats 0 as "no edge"; identical points are joined again here
    closed[straight] = np.minimum(closed[straight], eucl[straight])
    if not np.all(np.isfinite(closed)):
        comp = _components(np.isfinite(closed))
        _raise(
            np.flatnonzero(comp != np.bincount(comp).argmax()).tolist(),
            "enclosed: no path to the other points",
        )
    better = closed < dist - 1e-9
    for i, j in zip(*np.nonzero(np.triu(better)), strict=True):
        paths.pop((int(i), int(j)), None)
    for i, j in zip(iu[ok], ju[ok], strict=True):
        paths[(int(i), int(j))] = pts[[i, j]].copy()
    np.fill_diagonal(closed, 0.0)
    closed = np.minimum(closed, closed.T)
    return Legs(points=pts, dist=closed, straight=straight, grid_dist=raw_dist, _paths=paths, _via=via)


def _raise(idx: list[int], why: str) -> None:
    exc = PlanningError(f"unreachable point(s) {', '.join(map(str, idx))}: {why}")
    exc.unreachable = list(idx)  # type: ignore[attr-defined]
    raise exc


def _components(adj: np.ndarray) -> np.ndarray:
    from scipy.sparse.csgraph import connected_components

    return connected_components(adj, directed=False)[1]


def _visibility_legs(
    scene: Scene, clear: Clearance, pts: np.ndarray, oi: np.ndarray, oj: np.ndarray
) -> dict[tuple[int, int], np.ndarray]:
    need = np.unique(np.concatenate([oi, oj]))
    vp = shortest_paths(build_graph(clear, scene.inflated, scene.boundary), pts[need])
    pos = {int(k): n for n, k in enumerate(need)}
    out = {}
    for i, j in zip(oi, oj, strict=True):
        p = vp.path(pos[int(i)], pos[int(j)])
        if p is not None:
            out[(int(i), int(j))] = p
    return out


def connect(grid: Grid, clear: Clearance, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Free cells a point can fly to straight: (flat cells, cost in cells). Empty if none within reach."""
    rows, cols = grid.shape
    r0, c0 = grid.cells(xy)[0]
    for w in (2, CONNECT_CELLS):
        rr, cc = np.mgrid[max(0, r0 - w) : min(rows, r0 + w + 1), max(0, c0 - w) : min(cols, c0 + w + 1)]
        rr, cc = rr.ravel(), cc.ravel()
        free = ~grid.blocked[rr, cc]
        rr, cc = rr[free], cc[free]
        if len(rr) == 0:
            continue
        ctr = grid.centers(np.column_stack([rr, cc]))
        d = np.hypot(*(ctr - xy).T)
        order = np.argsort(d)
        rr, cc, ctr, d = rr[order], cc[order], ctr[order], d[order]
        vis = clear.segments_clear(np.repeat(xy[None], len(ctr), 0), ctr)
        if not vis.any():
            continue
        near = d[vis][0]
        keep = vis & (d <= near + CONNECT_SLACK * grid.cell_m)
        return rr[keep] * cols + cc[keep], d[keep] / grid.cell_m
    return np.zeros(0, dtype=np.int64), np.zeros(0)


def _grid_legs(
    scene: Scene,
    grid: Grid,
    clear: Clearance,
    pts: np.ndarray,
    oi: np.ndarray,
    oj: np.ndarray,
    search: str,
    workers: int | None,
    raw_dist: np.ndarray,
) -> dict[tuple[int, int], np.ndarray]:
    rows, cols = grid.shape
    flat = kernel.flat_blocked(grid.blocked)
    need = np.unique(np.concatenate([oi, oj]))
    conn = {int(k): connect(grid, clear, pts[k]) for k in need}
    lab, _ = label(~grid.blocked)  # 4-connectivity: diagonal steps need a free side cell anyway
    labf = lab.ravel()
    labels = {k: set(labf[c].tolist()) for k, (c, _) in conn.items()}
    pairs = [(int(i), int(j)) for i, j in zip(oi, oj, strict=True) if labels[int(i)] & labels[int(j)]]
    inv = 1.0 / grid.cell_m

    def rc_of(k: int) -> tuple[float, float]:
        return (pts[k, 1] - grid.y0) * inv - 0.5, (pts[k, 0] - grid.x0) * inv - 0.5

    def raw(k_from: int, k_to: int, cells: np.ndarray) -> np.ndarray:
        ctr = grid.centers(np.column_stack([cells // cols, cells % cols]))
        return np.vstack([pts[k_from], ctr, pts[k_to]])

    def delta(k: int) -> float:
        cells, cost = conn[k]
        hr, hc = rc_of(k)
        dr, dc = np.abs(cells // cols - hr), np.abs(cells % cols - hc)
        octile = np.maximum(dr, dc) + (math.sqrt(2) - 1) * np.minimum(dr, dc)
        return float(np.max(octile - cost)) + 1e-9

    deltas = {k: delta(k) for k in conn if len(conn[k][0])}
    local = __import__("threading").local()

    def ws() -> Workspace:
        if not hasattr(local, "ws"):
            local.ws = Workspace(rows * cols)
        return local.ws

    def one_pair(pair: tuple[int, int]) -> tuple[tuple[int, int], np.ndarray | None]:
        i, j = pair
        w = ws()
        (si, sc), (gi, gc) = conn[i], conn[j]
        best, cell, _ = kernel.run(
            w,
            flat,
            cols,
            si,
            sc,
            gi,
            np.zeros(len(gi), dtype=np.int64),
            gc,
            1,
            hmode=H_OCTILE,
            hrc=rc_of(j),
            hdelta=deltas[j],
            hweight=1.0 + 1e-9,
        )
        if not np.isfinite(best[0]):
            return pair, None
        return pair, raw(i, j, kernel.trace(w.pred, np.int64(cell[0])))

    def one_source(item: tuple[int, list[int]]) -> list[tuple[tuple[int, int], np.ndarray | None]]:
        i, js = item
        w = ws()
        si, sc = conn[i]
        gi = np.concatenate([conn[j][0] for j in js])
        gt = np.concatenate([np.full(len(conn[j][0]), t) for t, j in enumerate(js)])
        gc = np.concatenate([conn[j][1] for j in js])
        best, cell, _ = kernel.run(w, flat, cols, si, sc, gi, gt, gc, len(js), hmode=H_NONE)
        return [
            ((i, j), raw(i, j, kernel.trace(w.pred, np.int64(cell[t]))) if np.isfinite(best[t]) else None)
            for t, j in enumerate(js)
        ]

    nthreads = workers or min(2, os.cpu_count() or 1)
    if search == "dijkstra":
        by_src: dict[int, list[int]] = {}
        for i, j in pairs:
            by_src.setdefault(i, []).append(j)
        with ThreadPoolExecutor(nthreads) as ex:
            results = [r for chunk in ex.map(one_source, by_src.items()) for r in chunk]
    else:
        with ThreadPoolExecutor(nthreads) as ex:
            results = list(ex.map(one_pair, pairs, chunksize=max(1, len(pairs) // (8 * nthreads))))
    found = [(p, poly) for p, poly in results if poly is not None]
    for (i, j), poly in found:
        raw_dist[i, j] = raw_dist[j, i] = polyline_length(poly)
    smooth = smooth_legs(clear, grid, [poly for _, poly in found])
    return {p: s for (p, _), s in zip(found, smooth, strict=True)}
