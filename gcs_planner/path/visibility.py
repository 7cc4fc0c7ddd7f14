"""Exact any-angle planner: shortest paths on the visibility graph of the inflated obstacles.

In a polygonal free space a shortest path bends only at convex obstacle corners (and reflex
boundary corners). Those corners, pushed PUSH_M into free space so that edges along a polygon do
not touch it, plus the query points are the nodes; an edge joins two nodes when it is tangent at
both ends (no shortest path turns elsewhere: a numba O(V^2) test with O(E) memory) and exactly
clear (a numba pass over the ring edges decides every candidate that properly crosses an edge or
keeps strictly apart from all of them, shapely the near-touching rest, in chunks). Used as a
planner and as the reference the grid planner is measured against.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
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
    return Corners(xy[ok], at[ok], prv[ok], nxt[ok])


def _tangent(c: Corners, idx: np.ndarray, other: np.ndarray) -> np.ndarray:
    """The line from corner idx towards `other` keeps both ring neighbours on one side."""
    d = other - c.at[idx]
    p = c.prev[idx] - c.at[idx]
    n = c.next[idx] - c.at[idx]
    s1 = d[:, 0] * p[:, 1] - d[:, 1] * p[:, 0]
    s2 = d[:, 0] * n[:, 1] - d[:, 1] * n[:, 0]
    return s1 * s2 >= -1e-12


def _bitangent_pairs(
    at: np.ndarray, prv: np.ndarray, nxt: np.ndarray, other: np.ndarray, self_pairs: bool, workers: int = 2
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j) (i < j when `self_pairs`, else i corner, j other point) tangent at their corners;
    corner ranges split over threads with equal work (the kernel is numba without the GIL)."""
    nv = at.shape[0]
    if workers < 2 or nv < 2000:
        return _bitangent_range(at, prv, nxt, other, self_pairs, 0, nv)
    # self pairs: row i costs nv - i, so the halves of the triangle split at nv (1 - 1 / sqrt 2)
    cut = int(nv * (1.0 - 2.0**-0.5)) if self_pairs else nv // 2
    with ThreadPoolExecutor(2) as ex:
        parts = list(
            ex.map(lambda r: _bitangent_range(at, prv, nxt, other, self_pairs, *r), [(0, cut), (cut, nv)])
        )
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


@njit(cache=True, nogil=True)
def _bitangent_range(at, prv, nxt, other, self_pairs, i0, i1):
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
                if (dx * py - dy * px) * (dx * qy - dy * qx) < -1e-12:
                    continue
                if self_pairs:
                    bx = other[j, 0]
                    by = other[j, 1]
                    ux = prv[j, 0] - bx
                    uy = prv[j, 1] - by
                    wx = nxt[j, 0] - bx
                    wy = nxt[j, 1] - by
                    if (-dx * uy + dy * ux) * (-dx * wy + dy * wx) < -1e-12:
                        continue
                if rep == 1:
                    out_i[cnt] = i
                    out_j[cnt] = j
                cnt += 1
        if rep == 0:
            out_i = np.empty(cnt, dtype=np.int64)
            out_j = np.empty(cnt, dtype=np.int64)
    return out_i, out_j


@dataclass(frozen=True)
class VisibilityGraph:
    corners: Corners
    edges: tuple[np.ndarray, np.ndarray, np.ndarray]  # corner-corner (i, j, length)
    clear: Clearance


def build_graph(
    clear: Clearance, inflated: Polygon | MultiPolygon, boundary: Polygon | None
) -> VisibilityGraph:
    c = corners(inflated, boundary, clear)
    iu, ju = _bitangent_pairs(c.at, c.prev, c.next, c.at, True)
    vis = _clear_chunked(clear, c.xy[iu], c.xy[ju], ends_free=True)  # corners(): all free
    iu, ju = iu[vis], ju[vis]
    return VisibilityGraph(c, (iu, ju, np.hypot(*(c.xy[iu] - c.xy[ju]).T)), clear)


@dataclass(frozen=True)
class VisibilityPaths:
    """Shortest paths between query points; `dist[i, j]` metres, inf if unreachable."""

    points: np.ndarray
    dist: np.ndarray
    pred: np.ndarray  # (m, v + m) scipy predecessors from each query point
    nodes: np.ndarray  # (v + m, 2) corners then query points

    def path(self, i: int, j: int) -> np.ndarray | None:
        if not np.isfinite(self.dist[i, j]):
            return None
        v0 = len(self.nodes) - len(self.points)
        k = v0 + j
        seq = [k]
        while k != v0 + i:
            k = int(self.pred[i, k])
            seq.append(k)
        return self.nodes[seq[::-1]]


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


def shortest_paths(vg: VisibilityGraph, points: np.ndarray) -> VisibilityPaths:
    """All-pairs shortest paths between `points` (assumed free) through the corner graph."""
    pts = np.asarray(points, dtype=np.float64)
    m, v = len(pts), len(vg.corners.xy)
    c = vg.corners
    rows, cols, w = [vg.edges[0]], [vg.edges[1]], [vg.edges[2]]
    free = bool(vg.clear.points_free(pts).all()) if m else True
    if v and m:
        ci, pi = _bitangent_pairs(c.at, c.prev, c.next, pts, False)
        vis = _clear_chunked(vg.clear, pts[pi], c.xy[ci], ends_free=free)
        pi, ci = pi[vis], ci[vis]
        rows.append(v + pi)
        cols.append(ci)
        w.append(np.hypot(*(pts[pi] - c.xy[ci]).T))
    iu, ju = np.triu_indices(m, k=1)
    vis = vg.clear.segments_clear(pts[iu], pts[ju], ends_free=free) if len(iu) else np.zeros(0, dtype=bool)
    rows.append(v + iu[vis])
    cols.append(v + ju[vis])
    w.append(np.maximum(np.hypot(*(pts[iu[vis]] - pts[ju[vis]]).T), 1e-12))
    n = v + m
    g = sp.coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    dist, pred = dijkstra_many(g.maximum(g.T).tocsr(), v + np.arange(m))
    d = dist[:, v:]
    same = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)) == 0
    d[same] = 0.0
    return VisibilityPaths(pts, d, pred, np.vstack([c.xy, pts]))


def dijkstra_many(g: sp.csr_matrix, sources: np.ndarray, workers: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(dist, pred) from each source over the symmetric CSR graph `g` (pred -1 at the source and
    where unreachable). numba without the GIL, sources split over threads: scipy's dijkstra holds
    the GIL and was half of the visibility planner's time at 2 km."""
    n = g.shape[0]
    src = np.ascontiguousarray(sources, dtype=np.int64)
    dist = np.empty((len(src), n))
    pred = np.empty((len(src), n), dtype=np.int32)
    indptr = np.ascontiguousarray(g.indptr, dtype=np.int64)
    indices = np.ascontiguousarray(g.indices, dtype=np.int64)
    data = np.ascontiguousarray(g.data, dtype=np.float64)
    parts = np.array_split(np.arange(len(src)), max(1, min(workers, len(src))))

    def run(rows: np.ndarray) -> None:
        if len(rows):
            a, b = int(rows[0]), int(rows[-1]) + 1
            _sssp(indptr, indices, data, src[a:b], dist[a:b], pred[a:b])

    if len(parts) > 1:
        with ThreadPoolExecutor(len(parts)) as ex:
            list(ex.map(run, parts))
    else:
        run(parts[0])
    return dist, pred


@njit(cache=True, nogil=True)
def _sssp(indptr, indices, data, sources, dist, pred):
    n = indptr.shape[0] - 1
    cap = indices.shape[0] + 2
    hk = np.empty(cap, dtype=np.float64)
    hv = np.empty(cap, dtype=np.int32)
    done = np.zeros(n, dtype=np.bool_)
    for q in range(sources.shape[0]):
        d = dist[q]
        p = pred[q]
        d[:] = np.inf
        p[:] = -1
        done[:] = False
        s = sources[q]
        d[s] = 0.0
        size = heap_push(hk, hv, 0, 0.0, np.int32(s))
        while size > 0:
            key = hk[0]
            u = np.int64(hv[0])
            size -= 1
            if size > 0:
                heap_sift_down(hk, hv, 0, size, hk[size], hv[size])
            if done[u]:
                continue
            done[u] = True
            for e in range(indptr[u], indptr[u + 1]):
                w = indices[e]
                nd = key + data[e]
                if nd < d[w]:
                    d[w] = nd
                    p[w] = np.int32(u)
                    size = heap_push(hk, hv, size, nd, np.int32(w))
