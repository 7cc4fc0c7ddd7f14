"""Exact any-angle shortest paths: the visibility graph of the inflated obstacles, corners only.

In a polygonal free space a shortest path bends only at convex obstacle corners (and reflex
boundary corners). Those corners, pushed PUSH_M into free space so that edges along a polygon do
not touch it, are the graph's nodes; an edge joins two corners when it is tangent at both ends (no
shortest path turns elsewhere: a numba O(V^2) test with O(E) memory) and exactly clear (a numba
pass over the ring edges in a bucket grid decides every candidate that properly crosses an edge or
keeps strictly apart from all of them, shapely the near-touching rest).

Query points are not nodes. A point's *sight* is the corners it sees along a line tangent at the
corner (the only corners a shortest path can leave it for). The distance between two points is
their straight line when that is clear; otherwise a Dijkstra over the corner graph seeded with the
source's sight settles corners in order and each settled corner offers its distance plus the
straight line to every target that sees it; a target is final once the settled distance reaches
its best offer, so a search stops as soon as its targets are decided (near targets: a small disc
of the graph). No point-point edge is ever built and nothing per pair is kept but its length.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numba import njit
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from gcs_planner.path.clearance import Clearance
from gcs_planner.path.kernel import heap_push, heap_sift_down

# Corners are pushed this far into free space, so that legs along a polygon edge do not touch it;
# 3 cm rather than 1 mm also covers the inflated polygons' chords, which lie up to ~2.6 cm inside
# the true margin disc on arcs (buffer quad_segs 8, 3 m margin) and would otherwise bring a leg
# hugging an arc inside the independent safety check's 2 cm tolerance.
PUSH_M = 0.03
PARALLEL_SOURCES = 64  # searches per call before they are split over two threads (numba, no GIL)


@dataclass(frozen=True)
class Corners:
    """Candidate bend nodes: pushed positions and the original corner with its ring neighbours."""

    xy: np.ndarray  # (v, 2) pushed into free space
    at: np.ndarray  # (v, 2) the polygon corner
    prev: np.ndarray
    next: np.ndarray


def _ring_corners(coords: np.ndarray, want_left_turn: bool, push_left: bool) -> tuple[np.ndarray, ...]:
    ring = coords[:-1]
    if len(ring) < 3:
        return (np.zeros((0, 2)),) * 4
    prv = np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0)
    d1 = ring - prv
    d2 = nxt - ring
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    keep = cross > 1e-12 if want_left_turn else cross < -1e-12
    d1 = d1 / np.maximum(np.hypot(*d1.T), 1e-12)[:, None]
    d2 = d2 / np.maximum(np.hypot(*d2.T), 1e-12)[:, None]
    sign = 1.0 if push_left else -1.0
    n1 = sign * np.column_stack([-d1[:, 1], d1[:, 0]])
    n2 = sign * np.column_stack([-d2[:, 1], d2[:, 0]])
    bis = n1 + n2
    bis /= np.maximum(np.hypot(*bis.T), 1e-12)[:, None]
    cosv = np.maximum(np.einsum("ij,ij->i", bis, n1), 0.2)
    pushed = ring + bis * (PUSH_M / cosv)[:, None]
    return pushed[keep], ring[keep], prv[keep], nxt[keep]


def corners(inflated: Polygon | MultiPolygon, boundary: Polygon | None, clear: Clearance) -> Corners:
    """Convex obstacle corners (left turns with the obstacle on the left) and reflex boundary corners."""
    out: list[tuple[np.ndarray, ...]] = []
    parts = [] if inflated.is_empty else list(getattr(inflated, "geoms", [inflated]))
    for part in parts:
        p = orient(part, 1.0)  # interior on the left of every ring
        for ring in [p.exterior, *p.interiors]:
            out.append(_ring_corners(np.asarray(ring.coords), want_left_turn=True, push_left=False))
    if boundary is not None:
        p = orient(boundary, 1.0)
        for ring in [p.exterior, *p.interiors]:
            out.append(_ring_corners(np.asarray(ring.coords), want_left_turn=False, push_left=True))
    if not out:
        z = np.zeros((0, 2))
        return Corners(z, z, z, z)
    xy, at, prv, nxt = (np.vstack([o[k] for o in out]) for k in range(4))
    ok = clear.points_free(xy) if len(xy) else np.zeros(0, dtype=bool)
    return Corners(*(np.ascontiguousarray(a, dtype=np.float64) for a in (xy[ok], at[ok], prv[ok], nxt[ok])))


def _bitangent_pairs(
    at: np.ndarray,
    prv: np.ndarray,
    nxt: np.ndarray,
    other: np.ndarray,
    self_pairs: bool,
    workers: int = 2,
    reach: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j) (i < j when `self_pairs`, else i corner, j other point) tangent at their corners,
    and (points) within reach[j] of point j; corner ranges split over threads with equal work (the
    kernel is numba without the GIL)."""
    nv = at.shape[0]
    other = np.ascontiguousarray(other, dtype=np.float64).reshape(-1, 2)
    r2 = np.full(len(other), np.inf) if reach is None else np.square(np.asarray(reach, dtype=np.float64))
    if workers < 2 or nv * len(other) < 4_000_000:
        return _bitangent_range(at, prv, nxt, other, self_pairs, 0, nv, r2)
    # self pairs: row i costs nv - i, so the halves of the triangle split at nv (1 - 1 / sqrt 2)
    cut = int(nv * (1.0 - 2.0**-0.5)) if self_pairs else nv // 2
    with ThreadPoolExecutor(2) as ex:
        parts = list(
            ex.map(
                lambda r: _bitangent_range(at, prv, nxt, other, self_pairs, r[0], r[1], r2),
                [(0, cut), (cut, nv)],
            )
        )
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


@njit(cache=True, nogil=True, inline="always")
def _tangent(dx, dy, px, py, qx, qy):
    """The line from a corner along (dx, dy) keeps both ring neighbours (p, q, relative) on one side."""
    return (dx * py - dy * px) * (dx * qy - dy * qx) >= -1e-12


@njit(cache=True, nogil=True)
def _bitangent_range(at, prv, nxt, other, self_pairs, i0, i1, r2):
    """The pairs of corners i0 <= i < i1. Two passes (count, fill) so the output is exact-size;
    O(V^2) flops, no O(V^2) memory."""
    no = other.shape[0]
    out_i = np.empty(0, dtype=np.int64)
    out_j = np.empty(0, dtype=np.int64)
    for rep in range(2):
        cnt = 0
        for i in range(i0, i1):
            ax = at[i, 0]
            ay = at[i, 1]
            px = prv[i, 0] - ax
            py = prv[i, 1] - ay
            qx = nxt[i, 0] - ax
            qy = nxt[i, 1] - ay
            j0 = i + 1 if self_pairs else 0
            for j in range(j0, no):
                dx = other[j, 0] - ax
                dy = other[j, 1] - ay
                if dx * dx + dy * dy > r2[j]:
                    continue
                if not _tangent(dx, dy, px, py, qx, qy):
                    continue
                if self_pairs:
                    bx = other[j, 0]
                    by = other[j, 1]
                    if not _tangent(-dx, -dy, prv[j, 0] - bx, prv[j, 1] - by, nxt[j, 0] - bx, nxt[j, 1] - by):
                        continue
                if rep == 1:
                    out_i[cnt] = i
                    out_j[cnt] = j
                cnt += 1
        if rep == 0:
            out_i = np.empty(cnt, dtype=np.int64)
            out_j = np.empty(cnt, dtype=np.int64)
    return out_i, out_j


def _clear_chunked(
    clear: Clearance, a: np.ndarray, b: np.ndarray, ends_free: bool, chunk: int = 200_000
) -> np.ndarray:
    """Exact segment checks in bounded-memory chunks."""
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    return np.concatenate(
        [
            clear.segments_clear(a[k : k + chunk], b[k : k + chunk], ends_free=ends_free)
            for k in range(0, len(a), chunk)
        ]
    )


@dataclass(frozen=True)
class VisibilityGraph:
    """The corners and their bitangent clear edges, as (i, j, length) and as a symmetric CSR."""

    corners: Corners
    edges: tuple[np.ndarray, np.ndarray, np.ndarray]  # corner-corner (i < j, length)
    clear: Clearance
    indptr: np.ndarray
    indices: np.ndarray
    weights: np.ndarray

    @property
    def n_corners(self) -> int:
        return len(self.corners.xy)


def build_graph(
    clear: Clearance, inflated: Polygon | MultiPolygon, boundary: Polygon | None
) -> VisibilityGraph:
    c = corners(inflated, boundary, clear)
    iu, ju = _bitangent_pairs(c.at, c.prev, c.next, c.at, True)
    vis = _clear_chunked(clear, c.xy[iu], c.xy[ju], ends_free=True)  # corners(): all free
    iu, ju = iu[vis], ju[vis]
    w = np.hypot(*(c.xy[iu] - c.xy[ju]).T)
    v = len(c.xy)
    src = np.concatenate([iu, ju])
    dst = np.concatenate([ju, iu])
    ww = np.concatenate([w, w])
    order = np.lexsort((dst, src))
    indptr = np.zeros(v + 1, dtype=np.int64)
    np.add.at(indptr, src + 1, 1)
    return VisibilityGraph(
        corners=c,
        edges=(iu, ju, w),
        clear=clear,
        indptr=np.cumsum(indptr),
        indices=np.ascontiguousarray(dst[order], dtype=np.int64),
        weights=np.ascontiguousarray(ww[order], dtype=np.float64),
    )


@dataclass(frozen=True)
class Sight:
    """Per point k, the corners ci[ptr[k]:ptr[k+1]] it sees tangentially and the distances to them."""

    ptr: np.ndarray
    ci: np.ndarray
    w: np.ndarray

    def of(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        return self.ci[self.ptr[k] : self.ptr[k + 1]], self.w[self.ptr[k] : self.ptr[k + 1]]


def sight(vg: VisibilityGraph, pts: np.ndarray, reach: np.ndarray | None = None) -> Sight:
    """The sight of each point (points assumed free; within reach[k] of point k when given):
    tangent candidates, then one exact check."""
    pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
    c = vg.corners
    m = len(pts)
    if m == 0 or vg.n_corners == 0:
        return Sight(np.zeros(m + 1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))
    ci, pi = _bitangent_pairs(c.at, c.prev, c.next, pts, False, reach=reach)
    vis = _clear_chunked(vg.clear, pts[pi], c.xy[ci], ends_free=True)
    ci, pi = ci[vis], pi[vis]
    order = np.argsort(pi, kind="stable")
    ci, pi = ci[order], pi[order]
    ptr = np.zeros(m + 1, dtype=np.int64)
    np.add.at(ptr, pi + 1, 1)
    w = np.hypot(*(pts[pi] - c.xy[ci]).T)
    return Sight(np.cumsum(ptr), np.ascontiguousarray(ci), np.ascontiguousarray(w))


def searches(
    vg: VisibilityGraph,
    seeds: Sight,
    arrivals: Sight,
    tgt_ptr: np.ndarray,
    tgt: np.ndarray,
    workers: int = 2,
) -> np.ndarray:
    """Corner-graph distances: source q (seeded with seeds.of(q)) to the targets tgt[tgt_ptr[q]:
    tgt_ptr[q+1]], each an index into `arrivals` (reached from the corners that see it).

    Returns one length per target entry (inf if unreachable through the corners). Sources are
    independent searches, split over two threads when there are many.
    """
    n_src = len(tgt_ptr) - 1
    out = np.full(len(tgt), np.inf)
    if n_src == 0 or len(tgt) == 0 or vg.n_corners == 0:
        return out
    rev_ptr, rev_pt, rev_w = _reverse(arrivals, vg.n_corners)
    args = (
        vg.indptr, vg.indices, vg.weights, seeds.ptr, seeds.ci, seeds.w,
        np.ascontiguousarray(tgt_ptr, dtype=np.int64), np.ascontiguousarray(tgt, dtype=np.int64),
        rev_ptr, rev_pt, rev_w, np.int64(len(arrivals.ptr) - 1),
    )  # fmt: skip
    pred = np.empty(0, dtype=np.int64)
    argc = np.empty(0, dtype=np.int64)
    if workers < 2 or n_src < PARALLEL_SOURCES:
        _sssp_targets(*args, np.int64(0), np.int64(n_src), out, pred, argc)
        return out
    work = np.diff(tgt_ptr) + 1
    cut = int(np.searchsorted(np.cumsum(work), work.sum() / 2)) + 1
    cut = min(max(cut, 1), n_src - 1)
    with ThreadPoolExecutor(2) as ex:
        list(
            ex.map(
                lambda r: _sssp_targets(*args, np.int64(r[0]), np.int64(r[1]), out, pred, argc),
                [(0, cut), (cut, n_src)],
            )
        )
    return out


def search_path(
    vg: VisibilityGraph, seeds: tuple[np.ndarray, np.ndarray], arrivals: tuple[np.ndarray, np.ndarray]
) -> tuple[float, np.ndarray]:
    """One source to one target: (length, corner indices of the path in order); the same search,
    step for step, as `searches`, so the length is the one the matrix holds."""
    v = vg.n_corners
    sc, sw = seeds
    ac, aw = arrivals
    one = Sight(np.array([0, len(sc)], dtype=np.int64), np.asarray(sc, np.int64), np.asarray(sw, float))
    arr = Sight(np.array([0, len(ac)], dtype=np.int64), np.asarray(ac, np.int64), np.asarray(aw, float))
    rev_ptr, rev_pt, rev_w = _reverse(arr, v)
    out = np.full(1, np.inf)
    pred = np.full(max(v, 1), -1, dtype=np.int64)
    argc = np.full(1, -1, dtype=np.int64)
    _sssp_targets(
        vg.indptr, vg.indices, vg.weights, one.ptr, one.ci, one.w, np.array([0, 1], dtype=np.int64),
        np.zeros(1, dtype=np.int64), rev_ptr, rev_pt, rev_w, np.int64(1), np.int64(0), np.int64(1),
        out, pred, argc,
    )  # fmt: skip
    if not np.isfinite(out[0]):
        return np.inf, np.zeros(0, dtype=np.int64)
    chain = [int(argc[0])]
    while pred[chain[-1]] >= 0:
        chain.append(int(pred[chain[-1]]))
    return float(out[0]), np.array(chain[::-1], dtype=np.int64)


def search_paths(
    vg: VisibilityGraph, seeds: tuple[np.ndarray, np.ndarray], arrivals: Sight
) -> tuple[np.ndarray, list[np.ndarray]]:
    """One source to every point of `arrivals`: (lengths, corner indices of each path in order),
    one search instead of one per target (`search_path`); the lengths are Dijkstra's, equal to
    `searches`' (a tie between equally short paths may be broken the other way)."""
    v = vg.n_corners
    m = len(arrivals.ptr) - 1
    sc, sw = seeds
    one = Sight(np.array([0, len(sc)], dtype=np.int64), np.asarray(sc, np.int64), np.asarray(sw, float))
    rev_ptr, rev_pt, rev_w = _reverse(arrivals, v)
    out = np.full(m, np.inf)
    pred = np.full(max(v, 1), -1, dtype=np.int64)
    argc = np.full(m, -1, dtype=np.int64)
    if m and v:
        _sssp_targets(
            vg.indptr, vg.indices, vg.weights, one.ptr, one.ci, one.w, np.array([0, m], dtype=np.int64),
            np.arange(m, dtype=np.int64), rev_ptr, rev_pt, rev_w, np.int64(m), np.int64(0), np.int64(1),
            out, pred, argc,
        )  # fmt: skip
    chains = []
    for k in range(m):
        chain = [int(argc[k])] if np.isfinite(out[k]) else []
        while chain and pred[chain[-1]] >= 0:
            chain.append(int(pred[chain[-1]]))
        chains.append(np.array(chain[::-1], dtype=np.int64))
    return out, chains


def _reverse(s: Sight, v: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sight lists turned round: per corner, the points that see it and their distances."""
    owner = np.repeat(np.arange(len(s.ptr) - 1, dtype=np.int64), np.diff(s.ptr))
    order = np.argsort(s.ci, kind="stable")
    ptr = np.zeros(v + 1, dtype=np.int64)
    np.add.at(ptr, s.ci + 1, 1)
    return np.cumsum(ptr), np.ascontiguousarray(owner[order]), np.ascontiguousarray(s.w[order])


@njit(cache=True, nogil=True)
def _sssp_targets(
    indptr, indices, weights, seed_ptr, seed_c, seed_w, tgt_ptr, tgt, rev_ptr, rev_pt, rev_w, n_pts,
    q0, q1, out, pred, argc,
):  # fmt: skip
    """Sources q0 <= q < q1 (see `searches`). Work arrays are stamped per source, so a search costs
    what it settles. `pred` / `argc` (when sized) receive the tree and each target's last corner."""
    v = indptr.shape[0] - 1
    track = pred.shape[0] == v and v > 0
    dist = np.empty(v)
    state = np.zeros(v, dtype=np.int64)  # 2 * gen: open, 2 * gen + 1: settled
    tmark = np.zeros(n_pts, dtype=np.int64)  # gen: a target of this source; -gen: decided
    best = np.empty(n_pts)
    bestc = np.empty(n_pts, dtype=np.int64)
    cap = indices.shape[0] + seed_c.shape[0] + 2
    hk = np.empty(cap, dtype=np.float64)
    hv = np.empty(cap, dtype=np.int32)
    for q in range(q0, q1):
        gen = q - q0 + 1
        open_s = 2 * gen
        closed_s = 2 * gen + 1
        remaining = 0
        for k in range(tgt_ptr[q], tgt_ptr[q + 1]):
            t = tgt[k]
            if tmark[t] != gen:
                tmark[t] = gen
                best[t] = np.inf
                bestc[t] = -1
                remaining += 1
        size = 0
        for e in range(seed_ptr[q], seed_ptr[q + 1]):
            c = seed_c[e]
            w = seed_w[e]
            if state[c] != open_s or w < dist[c]:
                state[c] = open_s
                dist[c] = w
                if track:
                    pred[c] = -1
                size = heap_push(hk, hv, size, w, np.int32(c))
        thr = np.inf
        # with many targets, rescan them only every `every` settled corners: O(settled) in all
        every = max(1, (tgt_ptr[q + 1] - tgt_ptr[q]) // 16)
        since = every
        while size > 0 and remaining > 0:
            key = hk[0]
            u = np.int64(hv[0])
            size -= 1
            if size > 0:
                heap_sift_down(hk, hv, 0, size, hk[size], hv[size])
            if state[u] == closed_s:
                continue
            since += 1
            if key >= thr and since >= every:
                since = 0
                thr = np.inf
                for k in range(tgt_ptr[q], tgt_ptr[q + 1]):
                    t = tgt[k]
                    if tmark[t] == gen:
                        if key >= best[t]:
                            tmark[t] = -gen
                            remaining -= 1
                        elif best[t] < thr:
                            thr = best[t]
                if remaining == 0:
                    break
            state[u] = closed_s
            for e in range(rev_ptr[u], rev_ptr[u + 1]):
                t = rev_pt[e]
                if tmark[t] == gen:
                    nd = key + rev_w[e]
                    if nd < best[t]:
                        best[t] = nd
                        bestc[t] = u
                        if nd < thr:
                            thr = nd
            for e in range(indptr[u], indptr[u + 1]):
                w = indices[e]
                if state[w] == closed_s:
                    continue
                nd = key + weights[e]
                if state[w] != open_s or nd < dist[w]:
                    state[w] = open_s
                    dist[w] = nd
                    if track:
                        pred[w] = u
                    size = heap_push(hk, hv, size, nd, np.int32(w))
        for k in range(tgt_ptr[q], tgt_ptr[q + 1]):
            t = tgt[k]
            out[k] = best[t]
            if argc.shape[0] == out.shape[0]:
                argc[k] = bestc[t]


@dataclass(frozen=True)
class VisibilityPaths:
    """All-pairs shortest paths between query points (`shortest_paths`); `dist[i, j]` metres."""

    points: np.ndarray
    dist: np.ndarray
    graph: VisibilityGraph
    sights: Sight

    def path(self, i: int, j: int) -> np.ndarray | None:
        if not np.isfinite(self.dist[i, j]):
            return None
        if i == j:
            return self.points[[i, i]]
        if self.graph.clear.segments_clear(self.points[i][None], self.points[j][None], ends_free=True)[0]:
            return self.points[[i, j]]
        _, chain = search_path(self.graph, self.sights.of(i), self.sights.of(j))
        return np.vstack([self.points[i], self.graph.corners.xy[chain], self.points[j]])


def shortest_paths(vg: VisibilityGraph, points: np.ndarray) -> VisibilityPaths:
    """All-pairs exact distances between free `points`: straight where clear, else the corner graph."""
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    m = len(pts)
    iu, ju = np.triu_indices(m, k=1)
    straight = vg.clear.segments_clear(pts[iu], pts[ju], ends_free=True) if len(iu) else np.zeros(0, bool)
    d = np.zeros((m, m))
    d[iu, ju] = np.where(straight, np.hypot(*(pts[iu] - pts[ju]).T), np.inf)
    s = sight(vg, pts)
    oi, oj = iu[~straight], ju[~straight]
    ptr = np.zeros(m + 1, dtype=np.int64)
    np.add.at(ptr, oi + 1, 1)
    d[oi, oj] = searches(vg, s, s, np.cumsum(ptr), oj)  # iu is sorted by row: oj is grouped by oi
    d[ju, iu] = d[iu, ju]
    return VisibilityPaths(pts, d, vg, s)
