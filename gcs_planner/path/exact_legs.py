"""The visibility planner's legs: exact shortest-path lengths between free points, polylines on demand.

`ExactLegs` (one per scene) holds the corner graph (visibility.py), each point's sight (cached by
its coordinates, so a re-plan that moves a few points only looks from those) and the matrices
already computed. Between m points it computes every pair up to DENSE_MAX_POINTS points; beyond,
only each point's NEAR_PAIRS nearest (Euclidean) pairs, which is all the Route Planner's local
search reads (its neighbour lists are a point's nearest by the matrix). The other entries are the
straight-line length, a lower bound, flagged in `known`; `resolve` makes any of them exact, and the
planner does so for every leg its route flies before it accepts the route (plan/planner.py).

A leg's polyline is found again when asked for (`polyline`): the same search from the same source,
so its length is bit for bit the matrix entry. Nothing per pair is stored but the lengths.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from gcs_planner.errors import PlanningError
from gcs_planner.field.scene import Scene
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.free_space import FreeSpace
from gcs_planner.path.visibility import (
    Sight,
    VisibilityGraph,
    build_graph,
    search_path,
    search_paths,
    searches,
    sight,
)

DENSE_MAX_POINTS = 600  # every pair exact up to this many points (~180 k pairs)
NEAR_PAIRS = 16  # beyond: the exact legs of each point's nearest this many points
NEAR_REACH = 3.0  # ... looking for corners within this many times the k-th nearest's distance
NEAR_REACH_MIN_M = 100.0  # (at least this far); longer legs are searched again with every corner
LEG_REACH = 2.0  # single legs: corners within this many times the straight line of either end first
LEG_REACH_MIN_M = 30.0
ROW_CACHE = 4096  # rows (one moved point against the first point set) kept for re-plans


class ExactLegs:
    """Exact legs on one scene; see the module docstring. Not thread-safe."""

    def __init__(self, scene: Scene, clear: Clearance | None = None):
        self.scene = scene
        self.clear = clear or Clearance.from_scene(scene)
        self.graph: VisibilityGraph = build_graph(self.clear, scene.inflated, scene.boundary)
        self.free = FreeSpace.from_scene(scene)
        self._sight: dict[bytes, tuple[float, np.ndarray, np.ndarray]] = {}  # key: (reach, corners, m)
        self._base: _Matrix | None = None
        self._rows: OrderedDict[bytes, _Row] = OrderedDict()
        self._pairs: dict[tuple[bytes, bytes], tuple[float, bool]] = {}

    # -- points ---------------------------------------------------------------------------------
    def sights(self, pts: np.ndarray, reach: np.ndarray | None = None) -> tuple[Sight, np.ndarray]:
        """The sight of each point within reach[k] (None: all of it), from the cache where looked
        at before at least as far; and the reach each list holds (>= the one asked for)."""
        want = np.full(len(pts), np.inf) if reach is None else np.asarray(reach, dtype=np.float64)
        keys = [p.tobytes() for p in pts]
        todo: dict[bytes, int] = {}
        for k, key in enumerate(keys):
            got = self._sight.get(key)
            if (got is None or got[0] < want[k]) and (key not in todo or want[k] > want[todo[key]]):
                todo[key] = k
        if todo:
            idx = np.fromiter(todo.values(), dtype=np.int64, count=len(todo))
            s = sight(self.graph, pts[idx], None if np.isinf(want[idx]).all() else want[idx])
            for n, key in enumerate(todo):
                ci, w = s.of(n)
                self._sight[key] = (float(want[idx[n]]), ci, w)
        parts = [self._sight[key] for key in keys]
        used = np.array([p[0] for p in parts]) if parts else np.zeros(0)
        ptr = np.zeros(len(pts) + 1, dtype=np.int64)
        ptr[1:] = np.cumsum([len(p[1]) for p in parts])
        if ptr[-1] == 0:
            return Sight(ptr, np.zeros(0, dtype=np.int64), np.zeros(0)), used
        ci = np.concatenate([p[1] for p in parts])
        w = np.concatenate([p[2] for p in parts])
        return Sight(ptr, ci, w), used

    # -- pairs ----------------------------------------------------------------------------------
    def pair_lengths(
        self, pts: np.ndarray, ii: np.ndarray, jj: np.ndarray, reach: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(length, straight) of the legs pts[ii[k]] -> pts[jj[k]] (free points; inf: no way round).

        `reach` (per point of `pts`): look for corners only this far from each point. A found length
        within the reach of both ends is exact (a shorter path would only use corners nearer than
        its length); the rest are searched again with all corners in sight.
        """
        pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
        ii = np.asarray(ii, dtype=np.int64)
        jj = np.asarray(jj, dtype=np.int64)
        if len(ii) == 0:
            return np.zeros(0), np.zeros(0, dtype=bool)
        a, b = pts[ii], pts[jj]
        same = np.all(a == b, axis=1)
        straight = same.copy()
        if (~same).any():
            straight[~same] = self.clear.segments_clear(a[~same], b[~same], ends_free=True)
        length = np.where(straight, np.hypot(*(a - b).T), np.inf)
        obst = np.flatnonzero(~straight)
        if len(obst):
            length[obst] = self._searched(pts, ii[obst], jj[obst], reach)
        return length, straight

    def _searched(
        self, pts: np.ndarray, ii: np.ndarray, jj: np.ndarray, reach: np.ndarray | None
    ) -> np.ndarray:
        if len(np.unique(ii)) > len(np.unique(jj)):  # legs are symmetric: search from the fewer ends
            return self._searched(pts, jj, ii, reach)
        need, inv = np.unique(np.concatenate([ii, jj]), return_inverse=True)
        si, ti = inv[: len(ii)], inv[len(ii) :]
        order = np.argsort(si, kind="stable")
        ptr = np.zeros(len(need) + 1, dtype=np.int64)
        np.add.at(ptr, si + 1, 1)
        s, used = self.sights(pts[need], None if reach is None else reach[need])
        out = np.empty(len(ii))
        out[order] = searches(self.graph, s, s, np.cumsum(ptr), ti[order])
        if reach is not None:
            again = np.flatnonzero(~(out <= np.minimum(used[si], used[ti])))
            if len(again):
                out[again] = self._searched(pts, ii[again], jj[again], None)
        return out

    def lengths(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(length, straight) of the legs a[k] -> b[k], remembered by the two points' coordinates
        (the Coverage Planner asks for the same legs again across rounds and sweep candidates).

        Corners are looked for within LEG_REACH times a leg's straight line (plus LEG_REACH_MIN_M)
        of its ends first; the legs that turn out longer are searched again with every corner."""
        a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 2)
        keys = [_pair_key(p.tobytes(), q.tobytes()) for p, q in zip(a, b, strict=True)]
        length = np.empty(len(a))
        st = np.zeros(len(a), dtype=bool)
        todo = []
        for k, key in enumerate(keys):
            got = self._pairs.get(key)
            if got is None:
                todo.append(k)
            else:
                length[k], st[k] = got
        if todo:
            t = np.array(todo, dtype=np.int64)
            reach = LEG_REACH * np.hypot(*(a[t] - b[t]).T) + LEG_REACH_MIN_M
            # one entry per distinct point (the Coverage Planner asks for a leg from the same route
            # neighbour to many free points: one search from it, not one per pair), with the
            # farthest reach any of its legs asks for
            ends, inv = np.unique(np.vstack([a[t], b[t]]), axis=0, return_inverse=True)
            inv = inv.reshape(-1)
            far = np.zeros(len(ends))
            np.maximum.at(far, inv, np.concatenate([reach, reach]))
            got_l, got_s = self.pair_lengths(ends, inv[: len(t)], inv[len(t) :], far)
            length[t], st[t] = got_l, got_s
            for k, x, y in zip(todo, got_l.tolist(), got_s.tolist(), strict=True):
                self._pairs[keys[k]] = (x, y)
        return length, st

    def polyline(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The leg a -> b as a polyline (its length is `lengths` of the pair, searched from a)."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        if np.array_equal(a, b) or self.clear.segments_clear(a[None], b[None], ends_free=True)[0]:
            return np.vstack([a, b])
        s, _ = self.sights(np.vstack([a, b]))
        length, chain = search_path(self.graph, s.of(0), s.of(1))
        if not np.isfinite(length):
            raise PlanningError("no path between the two points (a planner bug: it was asked for one)")
        return np.vstack([a, self.graph.corners.xy[chain], b])

    def polylines_from(self, a: np.ndarray, bs: np.ndarray) -> list[np.ndarray]:
        """The legs a -> bs[k] as polylines, the obstructed ones found by one search from a."""
        a = np.asarray(a, dtype=np.float64)
        bs = np.asarray(bs, dtype=np.float64).reshape(-1, 2)
        out = [np.vstack([a, b]) for b in bs]
        if not len(bs):
            return out
        same = np.all(bs == a, axis=1)
        clear = self.clear.segments_clear(np.repeat(a[None], len(bs), axis=0), bs, ends_free=True)
        hard = np.flatnonzero(~same & ~clear)
        if not len(hard):
            return out
        s, _ = self.sights(np.vstack([a[None], bs[hard]]))
        arrivals = Sight(s.ptr[1:] - s.ptr[1], s.ci[s.ptr[1] :], s.w[s.ptr[1] :])
        lengths, chains = search_paths(self.graph, s.of(0), arrivals)
        if not np.all(np.isfinite(lengths)):
            raise PlanningError("no path between the two points (a planner bug: it was asked for one)")
        for k, chain in zip(hard.tolist(), chains, strict=True):
            out[k] = np.vstack([a, self.graph.corners.xy[chain], bs[k]])
        return out

    # -- matrices -------------------------------------------------------------------------------
    def matrix(self, pts: np.ndarray, all_pairs: bool | None = None) -> tuple[np.ndarray, ...]:
        """(dist, straight, known) between all points: exact where `known`, else the straight line.

        `all_pairs` None: every pair up to DENSE_MAX_POINTS points, else the nearest NEAR_PAIRS each.
        Raises PlanningError with `.unreachable` for points outside the free space or cut off.
        """
        pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
        m = len(pts)
        bad = ~self.free.points_free(pts) if m else np.zeros(0, dtype=bool)
        if bad.any():
            raise_unreachable(
                np.flatnonzero(bad).tolist(), "inside an inflated obstacle or outside the boundary"
            )
        part = self.free.part_of(pts)
        if m and (part != np.bincount(part).argmax()).any():
            cut = np.flatnonzero(part != np.bincount(part).argmax()).tolist()
            raise_unreachable(cut, "enclosed: no path to the other points")
        dense = m <= DENSE_MAX_POINTS if all_pairs is None else all_pairs
        reach = None
        if dense:
            ii, jj = np.triu_indices(m, k=1)
        else:
            ii, jj, kth = near_pairs(pts, NEAR_PAIRS)
            reach = np.maximum(NEAR_REACH * kth, NEAR_REACH_MIN_M)
        eucl = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
        dist = eucl.copy()
        straight = np.zeros((m, m), dtype=bool)
        known = np.zeros((m, m), dtype=bool)
        np.fill_diagonal(straight, True)
        np.fill_diagonal(known, True)
        keys = [p.tobytes() for p in pts]
        self._gather(keys, pts, dist, straight, known)
        todo = ~known[ii, jj]
        self.resolve(pts, keys, ii[todo], jj[todo], dist, straight, known, reach)
        if not np.all(np.isfinite(dist)):
            self._raise_cut_off(dist)
        return dist, straight, known

    def resolve(
        self,
        pts: np.ndarray,
        keys: list[bytes],
        ii: np.ndarray,
        jj: np.ndarray,
        dist: np.ndarray,
        straight: np.ndarray,
        known: np.ndarray,
        reach: np.ndarray | None = None,
    ) -> None:
        """Make the entries (ii, jj) of a matrix over `pts` exact, in place (and remember them);
        `reach` as in `pair_lengths`."""
        if len(ii) == 0:
            return
        length, st = self.pair_lengths(pts, ii, jj, reach)
        dist[ii, jj] = dist[jj, ii] = length
        straight[ii, jj] = straight[jj, ii] = st
        known[ii, jj] = known[jj, ii] = True
        self._remember(keys, pts, ii, jj, length, st)

    def _gather(
        self, keys: list[bytes], pts: np.ndarray, dist: np.ndarray, straight: np.ndarray, known: np.ndarray
    ) -> None:
        """Fill in what earlier matrices computed: the first point set's block, moved points' rows."""
        base = self._base
        if base is None:
            return
        at = np.array([base.index.get(k, -1) for k in keys], dtype=np.int64)
        inb = np.flatnonzero(at >= 0)
        if len(inb):
            sub = np.ix_(at[inb], at[inb])
            blk = np.ix_(inb, inb)
            kn = base.known[sub]
            dist[blk] = np.where(kn, base.dist[sub], dist[blk])
            straight[blk] = np.where(kn, base.straight[sub], straight[blk])
            known[blk] |= kn
        for k in np.flatnonzero(at < 0).tolist():
            row = self._rows.get(keys[k])
            if row is None or not len(inb):
                continue
            kn = row.known[at[inb]]
            hit = inb[kn]
            dist[k, hit] = dist[hit, k] = row.dist[at[hit]]
            straight[k, hit] = straight[hit, k] = row.straight[at[hit]]
            known[k, hit] = known[hit, k] = True
        out = np.flatnonzero(at < 0)
        for x, y in zip(*np.triu_indices(len(out), 1), strict=True):
            i, j = int(out[x]), int(out[y])
            got = self._pairs.get(_pair_key(keys[i], keys[j]))
            if got is not None:
                dist[i, j] = dist[j, i] = got[0]
                straight[i, j] = straight[j, i] = got[1]
                known[i, j] = known[j, i] = True

    def _remember(
        self,
        keys: list[bytes],
        pts: np.ndarray,
        ii: np.ndarray,
        jj: np.ndarray,
        length: np.ndarray,
        st: np.ndarray,
    ) -> None:
        if self._base is None:
            uniq: dict[bytes, int] = {}
            for key in keys:
                uniq.setdefault(key, len(uniq))
            self._base = _Matrix.empty(uniq)
        base = self._base
        ai = np.array([base.index.get(keys[i], -1) for i in ii.tolist()], dtype=np.int64)
        aj = np.array([base.index.get(keys[j], -1) for j in jj.tolist()], dtype=np.int64)
        both = (ai >= 0) & (aj >= 0)
        if both.any():
            x, y = ai[both], aj[both]
            base.dist[x, y] = base.dist[y, x] = length[both]
            base.straight[x, y] = base.straight[y, x] = st[both]
            base.known[x, y] = base.known[y, x] = True
        for k in np.flatnonzero(~both).tolist():
            i, j, bi, bj = int(ii[k]), int(jj[k]), int(ai[k]), int(aj[k])
            if bi < 0 and bj < 0:
                self._pairs[_pair_key(keys[i], keys[j])] = (float(length[k]), bool(st[k]))
                continue
            moved, fixed = (i, bj) if bi < 0 else (j, bi)
            row = self._rows.get(keys[moved])
            if row is None:
                row = self._rows[keys[moved]] = _Row.empty(len(base.index))
                if len(self._rows) > ROW_CACHE:
                    self._rows.popitem(last=False)
            row.dist[fixed] = length[k]
            row.straight[fixed] = st[k]
            row.known[fixed] = True

    @staticmethod
    def _raise_cut_off(dist: np.ndarray) -> None:
        """Points in the start's part of the free space that the corner graph cannot join to the rest
        (a gap under ~6 cm, see free_space.py): the smaller side of the finite entries."""
        from scipy.sparse.csgraph import connected_components

        comp = connected_components(np.isfinite(dist), directed=False)[1]
        cut = np.flatnonzero(comp != np.bincount(comp).argmax())
        if not len(cut):  # only some unknown-side pairs failed: name their ends
            cut = np.unique(np.nonzero(~np.isfinite(dist))[0])
        raise_unreachable(cut.tolist(), "enclosed: no way round the obstacles (a gap narrower than 6 cm?)")


class _Matrix:
    """The first point set's pairs: what a re-plan with some points moved reuses."""

    def __init__(self, index: dict[bytes, int], dist: np.ndarray, straight: np.ndarray, known: np.ndarray):
        self.index, self.dist, self.straight, self.known = index, dist, straight, known

    @classmethod
    def empty(cls, index: dict[bytes, int]) -> _Matrix:
        n = len(index)
        known = np.eye(n, dtype=bool)
        return cls(index, np.zeros((n, n)), known.copy(), known)


class _Row:
    """One point not in the first set, against every point of it."""

    def __init__(self, n: int):
        self.dist = np.zeros(n)
        self.straight = np.zeros(n, dtype=bool)
        self.known = np.zeros(n, dtype=bool)

    @classmethod
    def empty(cls, n: int) -> _Row:
        return cls(n)


def near_pairs(pts: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique pairs (i < j) joining each point to its k nearest others (Euclidean), and each point's
    distance to its k-th nearest."""
    from scipy.spatial import cKDTree

    m = len(pts)
    k = min(k, m - 1)
    if k <= 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(m)
    dd, nb = cKDTree(pts).query(pts, k=k + 1)
    i = np.repeat(np.arange(m), k)
    j = nb[:, 1:].ravel()
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    keep = lo != hi
    code = np.unique(lo[keep] * m + hi[keep])
    return (code // m).astype(np.int64), (code % m).astype(np.int64), dd[:, -1]


def _pair_key(ka: bytes, kb: bytes) -> tuple[bytes, bytes]:
    return (ka, kb) if ka <= kb else (kb, ka)


def raise_unreachable(idx: list[int], why: str) -> None:
    exc = PlanningError(f"unreachable point(s) {', '.join(map(str, idx))}: {why}")
    exc.unreachable = list(idx)  # type: ignore[attr-defined]
    raise exc
