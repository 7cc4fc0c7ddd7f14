"""The distance matrix and leg polylines the route pipeline flies, from either Path Planner.

`planner="visibility"` (the default): exact shortest paths among the inflated obstacles inside
the boundary (exact_legs.py, visibility.py); no grid. Every pair up to a few thousand points, else
each point's nearest pairs with the rest as lower bounds (`Legs.known`, `Legs.resolve`).

`planner="grid"` (the paper's method, and the benchmark baseline): straight legs (all pairs
checked at once, exactly) cost their Euclidean length. Every obstructed pair is searched once on
the 16-connected grid (kernel.py; near obstacles the moves are checked exactly, exact_moves.py, so
gaps narrower than the conservative raster allows stay open), from the point farther from the grid
centre: by default a weighted A* (the exact 16-connected free-space cost as heuristic, weight
ASTAR_WEIGHT: the smoothing only needs the homotopy, and a 3 % weight expands 10-50x fewer cells on
long legs than an exact A*), or with `search="dijkstra"` one exact multi-target Dijkstra per
source. The searches of one source run in one numba call in a worker thread (nogil), followed by
that source's smoothing (smoothing.py: grid string pulling, then tightening round the exact
obstacle corners); all final segments are then verified exactly in one vectorised check. `dist`
holds the smoothed lengths, closed under concatenation (a leg through another point is used when
shorter, e.g. to leave a pocket the grid cannot enter).

A `LegCache` keeps per-pair results (keyed by the two points' exact coordinates) and per-point grid
connections, so a re-plan that moves a few points only searches and smooths the pairs involving
them. A pair's result depends only on its two points (the search direction is fixed by them and a
search's tree does not depend on its other targets), so cached and uncached calls are identical.
For the visibility planner the cache is the scene's `ExactLegs` (per-point sight, earlier matrices).
"""

from __future__ import annotations

import functools
import itertools
import os
import queue
import weakref
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from gcs_planner.errors import PlanningError, SafetyError
from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene
from gcs_planner.path import kernel
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.exact_legs import ExactLegs
from gcs_planner.path.exact_moves import refine
from gcs_planner.path.kernel import H_NONE, PAD, PaddedGrid, Workspace, gauge16
from gcs_planner.path.smoothing import CornerIndex, bad_legs, polyline_length, smooth_cells
from gcs_planner.path.visibility import corners

CONNECT_CELLS = 8  # how far (in cells) a point looks for free cells it can see
CONNECT_SLACK = 1.5  # keep every visible free cell within nearest + this many cells
CONNECTIVITY = 16  # leg searches: 16-connected (grid metric within 2.7 % of Euclidean)
# weighted A* on the leg searches: a grid path at most 3 % over the grid optimum (only the homotopy
# matters, the smoothing does the rest), for 10-50x fewer expansions on long legs than w = 1
ASTAR_WEIGHT = 1.03


@dataclass(frozen=True)
class Legs:
    """Obstacle-aware legs between `points` (as given).

    `dist[i, j]`: length of `path(i, j)` in metres (Euclidean where `straight`); symmetric, zero on
    the diagonal. `path` polylines are exactly clear of the inflated obstacles and inside the boundary.
    Where `known` is False (visibility planner, many points) `dist` is the straight-line length, a
    lower bound; `resolve` replaces such entries by the exact ones in place.
    """

    points: np.ndarray
    dist: np.ndarray
    straight: np.ndarray
    grid_dist: np.ndarray  # length of the unsmoothed leg (grid path; Euclidean where straight), metres
    _paths: dict[tuple[int, int], np.ndarray] = field(repr=False)
    _via: np.ndarray | None = field(repr=False)  # grid: predecessor matrix of the concatenation closure
    known: np.ndarray | None = None  # None: every entry exact
    _exact: ExactLegs | None = field(default=None, repr=False)

    def path(self, i: int, j: int) -> np.ndarray:
        """(k, 2) ENU polyline from points[i] to points[j]; path(j, i) is its reverse."""
        if i == j:
            return self.points[[i, i]].copy()
        if i > j:
            return self.path(j, i)[::-1].copy()
        got = self._paths.get((i, j))
        if got is None:
            if self._via is None:
                if self.known is not None and not self.known[i, j]:
                    self.resolve(np.array([i]), np.array([j]))
                assert self._exact is not None
                got = (
                    self.points[[i, j]].copy()
                    if self.straight[i, j]
                    else self._exact.polyline(self.points[i], self.points[j])
                )
            else:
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

    def prefetch(self, i: int, js: list[int]) -> None:
        """Find the legs i -> js not yet found in one search from i (the visibility planner's legs
        are otherwise searched one pair at a time), so that `path` looks them up."""
        if self._via is not None or self._exact is None:
            return
        todo = [
            j for j in js if j != i and not self.straight[i, j] and (min(i, j), max(i, j)) not in self._paths
        ]
        if not todo:
            return
        self.resolve(np.full(len(todo), i), np.array(todo, dtype=np.int64))
        found = self._exact.polylines_from(self.points[i], self.points[todo])
        for j, leg in zip(todo, found, strict=True):
            self._paths[(i, j) if i < j else (j, i)] = leg if i < j else leg[::-1].copy()

    def unknown(self, ii: np.ndarray, jj: np.ndarray) -> np.ndarray:
        """Mask of the pairs (ii[k], jj[k]) whose `dist` is only a lower bound."""
        if self.known is None:
            return np.zeros(len(ii), dtype=bool)
        return ~self.known[np.asarray(ii, dtype=np.int64), np.asarray(jj, dtype=np.int64)]

    def resolve(self, ii: np.ndarray, jj: np.ndarray) -> int:
        """Make the pairs exact (in place); returns how many were not. Raises PlanningError where a
        pair has no path."""
        ii = np.asarray(ii, dtype=np.int64)
        jj = np.asarray(jj, dtype=np.int64)
        todo = self.unknown(ii, jj)
        if not todo.any():
            return 0
        assert self._exact is not None and self.known is not None
        keys = [p.tobytes() for p in self.points]
        self._exact.resolve(self.points, keys, ii[todo], jj[todo], self.dist, self.straight, self.known)
        if not np.all(np.isfinite(self.dist[ii[todo], jj[todo]])):
            self._exact._raise_cut_off(np.where(self.known, self.dist, 0.0))
        return int(todo.sum())


class _Prep:
    """What every call on one scene and grid shares: exact checks, corners and, built on first use
    (the visibility planner never needs them), the padded grid with its exact moves near obstacles
    (exact_moves.py) and the component labels over those moves."""

    def __init__(self, scene: Scene, grid: Grid):
        self.grid = grid
        self.clear = Clearance.from_scene(scene)
        c = corners(scene.inflated, scene.boundary, self.clear)
        x0, y0 = grid.x0, grid.y0
        rows, cols = grid.shape
        ext = (x0, y0, x0 + cols * grid.cell_m, y0 + rows * grid.cell_m)
        self.corners = CornerIndex.build(c.at, c.xy, ext)
        self.centre = np.array([x0 + cols * grid.cell_m / 2, y0 + rows * grid.cell_m / 2])
        self.pool: queue.SimpleQueue[Workspace] = queue.SimpleQueue()
        self.n_ws = 0

    @functools.cached_property
    def pg(self) -> PaddedGrid:
        pg = PaddedGrid(self.grid.blocked, CONNECTIVITY)
        refine(pg, self.grid, self.clear)
        return pg

    @functools.cached_property
    def usable(self) -> np.ndarray:
        """(rows, cols) bool: free or band cells."""
        rows, cols = self.grid.shape
        padded = self.pg.flat.reshape(rows + 2 * PAD, -1)
        return padded[PAD : PAD + rows, PAD : PAD + cols] == 0

    @functools.cached_property
    def labels(self) -> np.ndarray:
        return kernel.components(self.pg.flat, self.pg.mm, self.pg.off)

    def drop_workspaces(self) -> None:
        self.pool = queue.SimpleQueue()

    def workspace(self) -> Workspace:
        try:
            return self.pool.get_nowait()
        except queue.Empty:
            self.n_ws += 1
            return Workspace(len(self.pg.flat))


_last: list = [None, None, None]  # weakrefs to the last scene and grid, and their _Prep


def prepared(scene: Scene, grid: Grid) -> _Prep:
    s, g, p = _last
    if s is not None and s() is scene and g() is grid:
        return p
    p = _Prep(scene, grid)
    _last[:] = [weakref.ref(scene), weakref.ref(grid), p]
    return p


class LegCache:
    """Per-pair leg results and per-point grid connections, reused across `compute_legs` calls;
    for the visibility planner, the scene's ExactLegs.

    Tied to the first scene, grid and planner it is used with (asserted). Not thread-safe.
    `hits` / `misses` count pairs served from / added to the cache (grid planner).
    """

    def __init__(self) -> None:
        self._scene: Scene | None = None
        self._grid: Grid | None = None
        self._planner: str | None = None
        self.prep: _Prep | None = None
        self.exact: ExactLegs | None = None
        self.pairs: dict[tuple[bytes, bytes], tuple[bool, float, np.ndarray | None]] = {}
        self.conn: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}  # cells, costs, labels
        self.lengths: dict[tuple[bytes, bytes], float] = {}  # smoothed leg lengths, by pair key
        self.hits = 0
        self.misses = 0

    def bind(self, scene: Scene, grid: Grid | None, planner: str) -> None:
        if self._scene is None:
            self._scene, self._grid, self._planner = scene, grid, planner
        assert self._scene is scene and self._grid is grid and self._planner == planner, (
            "a LegCache serves one scene, grid and planner"
        )

    def grid_prep(self, scene: Scene, grid: Grid) -> _Prep:
        self.bind(scene, grid, "grid")
        if self.prep is None:
            self.prep = prepared(scene, grid)
        return self.prep

    def exact_legs(self, scene: Scene, grid: Grid | None) -> ExactLegs:
        self.bind(scene, grid, "visibility")
        if self.exact is None:
            self.exact = exact_for(scene)
        return self.exact

    def __len__(self) -> int:
        return len(self.pairs)


_last_exact: list = [None, None]  # weakref to the last scene and its ExactLegs


def exact_for(scene: Scene) -> ExactLegs:
    """The scene's ExactLegs (the last scene's is kept, like `prepared`)."""
    s, e = _last_exact
    if s is not None and s() is scene:
        return e
    e = ExactLegs(scene)
    _last_exact[:] = [weakref.ref(scene), e]
    return e


def compute_legs(
    scene: Scene,
    grid: Grid | None,
    points: np.ndarray,
    planner: Literal["grid", "visibility"] = "visibility",
    search: Literal["astar", "dijkstra"] = "astar",
    workers: int | None = None,
    cache: LegCache | None = None,
    all_pairs: bool | None = None,
) -> Legs:
    """Distances and polylines between all `points`; raises PlanningError with `.unreachable` indices.

    `planner`: "visibility" (exact, no grid needed; `all_pairs` None: every pair up to
    exact_legs.DENSE_MAX_POINTS points, else each point's nearest, see Legs.known) or "grid" (the
    paper's A*). Grid only: `search`, one weighted A* per pair ("astar", the exact 16-connected
    free-space cost as heuristic, weight ASTAR_WEIGHT) or one exact multi-target Dijkstra per
    source ("dijkstra"); `workers`: search threads (default 2). `cache`: a LegCache to reuse results.
    """
    if planner == "visibility":
        exact = cache.exact_legs(scene, grid) if cache is not None else exact_for(scene)
        pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        dist, straight, known = exact.matrix(pts, all_pairs)
        return Legs(
            points=pts,
            dist=dist,
            straight=straight,
            grid_dist=dist,
            _paths={},
            _via=None,
            known=None if known.all() else known,
            _exact=exact,
        )
    if grid is None:
        raise ValueError("the grid planner needs a grid")
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    m = len(pts)
    prep = cache.grid_prep(scene, grid) if cache is not None else prepared(scene, grid)
    pairs_cache = cache.pairs if cache is not None else {}
    clear = prep.clear
    bad = np.flatnonzero(~clear.points_free(pts)).tolist() if m else []
    if bad:
        _raise(bad, "inside an inflated obstacle or outside the boundary")
    keys = [pts[k].tobytes() for k in range(m)]
    iu, ju = np.triu_indices(m, k=1)
    entries: list[tuple[bool, float, np.ndarray | None] | None] = []
    for i, j in zip(iu.tolist(), ju.tolist(), strict=True):
        ka, kb = keys[i], keys[j]
        entries.append(pairs_cache.get(_pair_key(ka, kb)))
    miss = np.array([e is None for e in entries], dtype=bool)
    if cache is not None:
        cache.hits += int((~miss).sum())
        cache.misses += int(miss.sum())
    straight_u = np.zeros(len(iu), dtype=bool)
    have = np.flatnonzero(~miss)
    straight_u[have] = [entries[k][0] for k in have]  # type: ignore[index]
    mi = np.flatnonzero(miss)
    if len(mi):
        a, b = pts[iu[mi]], pts[ju[mi]]
        same = np.all(a == b, axis=1)
        straight_u[mi] = same | clear.segments_clear(a, b, ends_free=True)  # ends checked above
    straight = np.eye(m, dtype=bool)
    straight[iu, ju] = straight[ju, iu] = straight_u
    eucl = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    dist = np.where(straight, eucl, np.inf)
    raw_dist = dist.copy()
    paths: dict[tuple[int, int], np.ndarray] = {}
    obst = np.flatnonzero(~straight_u)
    if len(obst):
        todo = [int(k) for k in obst if miss[k]]
        fresh = _grid_legs(grid, prep, cache, pts, keys, iu[todo], ju[todo], search, workers)
        for k, res in zip(todo, fresh, strict=True):
            entries[k] = res
        lengths = cache.lengths if cache is not None else {}
        for k in obst.tolist():
            i, j = int(iu[k]), int(ju[k])
            entry = entries[k]
            assert entry is not None  # every obstructed pair was looked up or searched above
            _, raw_len, leg = entry
            if leg is None:
                continue
            ka, kb = keys[i], keys[j]
            key = _pair_key(ka, kb)
            length = lengths.get(key)
            if length is None:
                length = lengths[key] = polyline_length(leg)
            if ka > kb:
                leg = leg[::-1]
            paths[(i, j)] = leg
            dist[i, j] = dist[j, i] = length
            raw_dist[i, j] = raw_dist[j, i] = raw_len
    if cache is not None:
        for k in mi.tolist():
            i, j = int(iu[k]), int(ju[k])
            key = _pair_key(keys[i], keys[j])
            pairs_cache[key] = (True, float(eucl[i, j]), None) if straight_u[k] else entries[k]  # type: ignore[assignment]
    from scipy.sparse.csgraph import shortest_path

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
    for i, j in zip(iu[straight_u], ju[straight_u], strict=True):
        paths[(int(i), int(j))] = pts[[i, j]].copy()
    np.fill_diagonal(closed, 0.0)
    closed = np.minimum(closed, closed.T)
    if cache is None:
        prep.drop_workspaces()  # up to ~130 MB each on a 4 M-cell grid; a LegCache keeps them
    return Legs(points=pts, dist=closed, straight=straight, grid_dist=raw_dist, _paths=paths, _via=via)


def _pair_key(ka: bytes, kb: bytes) -> tuple[bytes, bytes]:
    """A pair's cache key: its two points' coordinates in canonical order."""
    return (ka, kb) if ka <= kb else (kb, ka)


def pair_lengths(
    scene: Scene,
    grid: Grid | None,
    a: np.ndarray,
    b: np.ndarray,
    cache: LegCache,
    planner: str = "visibility",
) -> np.ndarray:
    """Leg lengths a[k] -> b[k] (inf where unreachable) without the all-pairs matrix.

    For the few legs a relocation changes on a fixed visiting order (the `plan` screening). The
    same per-pair results as `compute_legs` (shared through `cache`); for the grid planner not
    closed under concatenation, so never shorter than its `dist` for the pair.
    """
    if planner == "visibility":
        exact = cache.exact_legs(scene, grid)
        a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        ok = exact.free.points_free(a) & exact.free.points_free(b)
        out = np.full(len(a), np.inf)
        if ok.any():
            out[ok] = exact.lengths(a[ok], b[ok])[0]
        return out
    assert grid is not None
    prep = cache.grid_prep(scene, grid)
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    pts, inv = np.unique(np.vstack([a, b]), axis=0, return_inverse=True)
    inv = inv.ravel()
    ia, ib = inv[: len(a)], inv[len(a) :]
    keys = [p.tobytes() for p in pts]
    out = np.full(len(a), np.inf)
    free = prep.clear.points_free(pts) if len(pts) else np.zeros(0, dtype=bool)
    todo: dict[tuple[bytes, bytes], tuple[int, int]] = {}
    for k, (i, j) in enumerate(zip(ia.tolist(), ib.tolist(), strict=True)):
        if i == j:
            out[k] = 0.0
            continue
        key = _pair_key(keys[i], keys[j])
        if key not in cache.pairs and free[i] and free[j]:
            todo[key] = (i, j)
    if todo:
        pi = np.array([p[0] for p in todo.values()])
        pj = np.array([p[1] for p in todo.values()])
        straight = prep.clear.segments_clear(pts[pi], pts[pj], ends_free=True)
        for key, s, i, j in zip(todo, straight, pi, pj, strict=True):
            if s:
                cache.pairs[key] = (True, float(np.hypot(*(pts[i] - pts[j]))), None)
        rest = [(i, j) for (i, j), s in zip(todo.values(), straight, strict=True) if not s]
        if rest:
            ri = np.array([p[0] for p in rest])
            rj = np.array([p[1] for p in rest])
            found = _grid_legs(grid, prep, cache, pts, keys, ri, rj, "astar", None)
            for i, j, res in zip(ri.tolist(), rj.tolist(), found, strict=True):
                key = _pair_key(keys[i], keys[j])
                cache.pairs[key] = res
        cache.misses += len(todo)
    for k, (i, j) in enumerate(zip(ia.tolist(), ib.tolist(), strict=True)):
        if i == j:
            continue
        key = _pair_key(keys[i], keys[j])
        got = cache.pairs.get(key)
        if got is None:
            continue  # an end inside an obstacle
        is_straight, length, leg = got
        if is_straight:
            out[k] = length
        elif leg is not None:
            smoothed = cache.lengths.get(key)
            if smoothed is None:
                smoothed = cache.lengths[key] = polyline_length(leg)
            out[k] = smoothed
    return out


def _raise(idx: list[int], why: str) -> None:
    exc = PlanningError(f"unreachable point(s) {', '.join(map(str, idx))}: {why}")
    exc.unreachable = list(idx)  # type: ignore[attr-defined]
    raise exc


def _components(adj: np.ndarray) -> np.ndarray:
    from scipy.sparse.csgraph import connected_components

    return connected_components(adj, directed=False)[1]


def connect(
    grid: Grid, clear: Clearance, xy: np.ndarray, usable: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Usable cells (default: free) a point can fly to straight: (flat row * cols + col, cost in cells)."""
    usable = ~grid.blocked if usable is None else usable
    rows, cols = grid.shape
    r0, c0 = grid.cells(xy)[0]
    for w in (2, CONNECT_CELLS):
        rr, cc = np.mgrid[max(0, r0 - w) : min(rows, r0 + w + 1), max(0, c0 - w) : min(cols, c0 + w + 1)]
        rr, cc = rr.ravel(), cc.ravel()
        free = usable[rr, cc]
        rr, cc = rr[free], cc[free]
        if len(rr) == 0:
            continue
        ctr = grid.centers(np.column_stack([rr, cc]))
        d = np.hypot(*(ctr - xy).T)
        order = np.argsort(d, kind="stable")
        rr, cc, ctr, d = rr[order], cc[order], ctr[order], d[order]
        vis = clear.segments_clear(np.repeat(xy[None], len(ctr), 0), ctr)
        if not vis.any():
            continue
        near = d[vis][0]
        keep = vis & (d <= near + CONNECT_SLACK * grid.cell_m)
        return rr[keep] * cols + cc[keep], d[keep] / grid.cell_m
    return np.zeros(0, dtype=np.int64), np.zeros(0)


def _grid_legs(
    grid: Grid,
    prep: _Prep,
    cache: LegCache | None,
    pts: np.ndarray,
    keys: list[bytes],
    oi: np.ndarray,
    oj: np.ndarray,
    search: str,
    workers: int | None,
) -> list[tuple[bool, float, np.ndarray | None]]:
    """Per pair (oi[k], oj[k]): (False, raw grid length, smoothed polyline from the smaller key's
    point to the other's, or None if unreachable)."""
    if len(oi) == 0:
        return []
    cols = grid.shape[1]
    pg = prep.pg
    conn_cache = cache.conn if cache is not None else {}
    conn: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for k in np.unique(np.concatenate([oi, oj])).tolist():
        got = conn_cache.get(keys[k])
        if got is None:
            c, cost = connect(grid, prep.clear, pts[k], prep.usable)
            idx = pg.index(c // cols, c % cols)
            lab = np.unique(prep.labels[idx]) if len(c) else np.zeros(0, dtype=np.int64)
            got = (idx, cost, lab)
            conn_cache[keys[k]] = got
        conn[k] = got
    far = np.hypot(*(pts - prep.centre).T)

    def source_first(i: int, j: int) -> tuple[int, int]:
        """The pair's search runs from the point farther from the grid centre (ties: larger key)."""
        return (i, j) if (far[i], keys[i]) > (far[j], keys[j]) else (j, i)

    results: list[tuple[bool, float, np.ndarray | None]] = [(False, np.inf, None)] * len(oi)
    by_src: dict[int, list[tuple[int, int]]] = {}
    for n, (i, j) in enumerate(zip(oi.tolist(), oj.tolist(), strict=True)):
        if len(np.intersect1d(conn[i][2], conn[j][2], assume_unique=True)) == 0:
            continue  # different free components (or no connection): unreachable
        s, t = source_first(i, j)
        by_src.setdefault(s, []).append((t, n))
    inv = 1.0 / grid.cell_m

    def one_source(item: tuple[int, list[tuple[int, int]]]) -> list[tuple]:
        s, tgts = item
        w = prep.workspace()
        try:
            si, sc, _ = conn[s]
            found: list[tuple[int, int, np.ndarray]] = []  # (n, target, padded cells)
            if search == "astar":
                gi = np.concatenate([conn[t][0] for t, _ in tgts])
                gc = np.concatenate([conn[t][1] for t, _ in tgts])
                gstart = np.zeros(len(tgts) + 1, dtype=np.int64)
                gstart[1:] = np.cumsum([len(conn[t][0]) for t, _ in tgts])
                tt = np.array([t for t, _ in tgts])
                hr = (pts[tt, 1] - grid.y0) * inv - 0.5 + PAD
                hc = (pts[tt, 0] - grid.x0) * inv - 0.5 + PAD
                rc = pg.rc(gi) + PAD
                owner = np.repeat(np.arange(len(tgts)), np.diff(gstart))
                slack = gauge16(rc[:, 0] - hr[owner], rc[:, 1] - hc[owner]) - gc
                hdelta = np.maximum(np.maximum.reduceat(slack, gstart[:-1]), 0.0) + 1e-9
                if w.gen + len(tgts) >= 2**30 - 2:  # keep the generations of this batch contiguous
                    w.gen = 2**30
                gens = [w.next_gen() for _ in tgts]
                cells, cstart, _cost, _ex = kernel.astar_many(
                    pg.flat, pg.mm, np.int64(pg.cols_p), pg.off, pg.step,
                    w.state, w.gmark, w.g, w.pred, w.heap_k, w.heap_v, np.int64(gens[0]),
                    np.ascontiguousarray(si, dtype=np.int64), np.ascontiguousarray(sc, dtype=np.float64),
                    np.ascontiguousarray(gi, dtype=np.int64), np.ascontiguousarray(gc, dtype=np.float64),
                    gstart, hr, hc, hdelta, float(ASTAR_WEIGHT),
                )  # fmt: skip
                for q, (t, n) in enumerate(tgts):
                    if cstart[q + 1] > cstart[q]:
                        found.append((n, t, cells[cstart[q] : cstart[q + 1]]))
            else:
                gi = np.concatenate([conn[t][0] for t, _ in tgts])
                gt = np.concatenate([np.full(len(conn[t][0]), q) for q, (t, _) in enumerate(tgts)])
                gc = np.concatenate([conn[t][1] for t, _ in tgts])
                best, cell, _ = kernel.run(w, pg, si, sc, gi, gt, gc, len(tgts), hmode=H_NONE)
                for q, (t, n) in enumerate(tgts):
                    if np.isfinite(best[q]):
                        found.append((n, t, kernel.trace(w.pred, np.int64(cell[q]))))
        finally:
            prep.pool.put(w)
        cells = [pg.rc(c) for _, _, c in found]
        ends = np.array([[*pts[s], *pts[t]] for _, t, _ in found]).reshape(-1, 4)
        pulled, tight = smooth_cells(grid, prep.corners, cells, ends)
        out = []
        for (n, t, _), rc, pu, ti in zip(found, cells, pulled, tight, strict=True):
            out.append((n, s, t, rc, pu, ti))
        return out

    nthreads = workers or min(2, os.cpu_count() or 1)
    items = sorted(by_src.items(), key=lambda kv: -len(kv[1]))
    if nthreads > 1 and len(items) > 1:
        with ThreadPoolExecutor(nthreads) as ex:
            done = [r for chunk in ex.map(one_source, items) for r in chunk]
    else:
        done = [r for it in items for r in one_source(it)]

    def raw(k: int) -> np.ndarray:
        _, s, t, rc, _, _ = done[k]
        return np.vstack([pts[s], grid.centers(rc), pts[t]])

    final = [ti for *_, ti in done]
    bad = bad_legs(prep.clear, final)
    if len(bad):  # rare: the pulled polyline (grid line of sight), then the raw grid polyline
        for k in bad:
            final[k] = done[k][4]
        still = bad[bad_legs(prep.clear, [final[k] for k in bad])]
        for k in still:
            final[k] = raw(int(k))
        worst = still[bad_legs(prep.clear, [final[k] for k in still])]
        if len(worst):
            raise SafetyError(f"legs {worst.tolist()}: no smoothed or grid polyline is clear (a bug)")
    for k, (n, s, t, _, _, _) in enumerate(done):
        poly = final[k]
        if keys[s] > keys[t]:
            poly = poly[::-1]
        results[n] = (False, polyline_length(raw(k)), np.ascontiguousarray(poly))
    return results
