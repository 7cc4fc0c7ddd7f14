"""Any-angle smoothing of grid legs, checked against the exact inflated obstacles.

An 8-connected grid path is 6-8 % longer than the true shortest path and has a vertex per cell.
Three steps bring it to within a fraction of a percent with a handful of vertices:
1. string pulling on the grid (numba): from each kept vertex jump to the farthest cell of the path
   it sees on the grid (gallop + bisection), a conservative, cheap check;
2. vertex removal with the exact check (shapely), vectorised over all legs;
3. corner tightening: a bend a-v-b is replaced by the convex hull chain of the obstacle pieces inside
   the triangle (a, v, b), pushed out by 1 mm. The triangle's sides are clear, so the chain is the
   taut string from a to b on v's side; it makes the path hug the obstacle corners exactly.
Every change is taken only if the exact check passes; the final legs are re-verified as a whole.
"""

from __future__ import annotations

import numpy as np
import shapely
from numba import njit

from gcs_planner.errors import SafetyError
from gcs_planner.grid import Grid
from gcs_planner.path.clearance import Clearance, grid_los

PUSH_M = 1e-3  # how far hull-chain vertices are pushed off the obstacles


@njit(cache=True, nogil=True)
def pull_grid(blocked, xy):
    """Indices of `xy` (cell units, x = col, y = row) kept by greedy grid string pulling; ends kept."""
    k = xy.shape[0]
    keep = np.empty(k, dtype=np.int64)
    m = 0
    keep[m] = 0
    m += 1
    i = 0
    while i < k - 1:
        ok = i + 1
        step = 2
        bad = k
        while i + step < k:
            j = i + step
            if grid_los(blocked, xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1]):
                ok = j
                step *= 2
            else:
                bad = j
                break
        if bad == k and ok != k - 1 and grid_los(blocked, xy[i, 0], xy[i, 1], xy[k - 1, 0], xy[k - 1, 1]):
            ok = k - 1
            bad = k
        lo, hi = ok, min(bad, k)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if grid_los(blocked, xy[i, 0], xy[i, 1], xy[mid, 0], xy[mid, 1]):
                lo = mid
            else:
                hi = mid
        i = lo
        keep[m] = i
        m += 1
    return keep[:m]


def _grid_pull(grid: Grid, poly: np.ndarray) -> np.ndarray:
    """Pull the cell-centre part of [P, centres..., Q]; P and Q stay attached to their end cells."""
    if len(poly) <= 3:
        return poly
    inner = poly[1:-1]
    cu = np.ascontiguousarray((inner - [grid.x0, grid.y0]) / grid.cell_m, dtype=np.float64)
    keep = pull_grid(grid.blocked, cu)
    return np.vstack([poly[:1], inner[keep], poly[-1:]])


def _removal(clear: Clearance, legs: list[np.ndarray], rounds: int = 8) -> list[np.ndarray]:
    """Drop interior vertices whose neighbours see each other exactly (alternate parities)."""
    legs = list(legs)
    for _ in range(rounds):
        changed = False
        for parity in (1, 0):
            owner, pos = [], []
            for li, p in enumerate(legs):
                idx = np.arange(1, len(p) - 1)
                idx = idx[idx % 2 == parity]
                owner.append(np.full(len(idx), li))
                pos.append(idx)
            if not owner:
                continue
            own = np.concatenate(owner)
            ps = np.concatenate(pos)
            if len(own) == 0:
                continue
            a = np.array([legs[o][i - 1] for o, i in zip(own, ps, strict=True)])
            b = np.array([legs[o][i + 1] for o, i in zip(own, ps, strict=True)])
            ok = clear.segments_clear(a, b)
            if not ok.any():
                continue
            changed = True
            drop: dict[int, list[int]] = {}
            for o, i in zip(own[ok], ps[ok], strict=True):
                drop.setdefault(int(o), []).append(int(i))
            for o, idx in drop.items():
                legs[o] = np.delete(legs[o], idx, axis=0)
        if not changed:
            break
    return legs


def _chain(hull_xy: np.ndarray, a: np.ndarray, b: np.ndarray, v: np.ndarray) -> np.ndarray | None:
    """Interior vertices of the hull arc from a to b on v's side, pushed outward by PUSH_M."""
    ring = hull_xy[:-1]
    ia = int(np.argmin(np.hypot(*(ring - a).T)))
    ib = int(np.argmin(np.hypot(*(ring - b).T)))
    if ia == ib:
        return None
    n = len(ring)
    fwd = ring[[(ia + k) % n for k in range((ib - ia) % n + 1)]]
    bwd = ring[[(ia - k) % n for k in range((ia - ib) % n + 1)]]

    def length(p: np.ndarray) -> float:
        return float(np.hypot(*np.diff(p, axis=0).T).sum())

    arc = fwd if length(fwd) >= length(bwd) else bwd
    inner = arc[1:-1]
    if len(inner) == 0:
        return inner
    side = np.sign((b[0] - a[0]) * (v[1] - a[1]) - (b[1] - a[1]) * (v[0] - a[0]))
    full = np.vstack([a, inner, b])
    d = np.diff(full, axis=0)
    d /= np.maximum(np.hypot(*d.T), 1e-12)[:, None]
    # outward: left normal when the chain bulges to the left of a->b
    nrm = side * np.column_stack([-d[:, 1], d[:, 0]])
    bis = nrm[:-1] + nrm[1:]
    bl = np.maximum(np.hypot(*bis.T), 1e-12)
    bis /= bl[:, None]
    cosv = np.maximum(np.einsum("ij,ij->i", bis, nrm[:-1]), 0.2)
    return inner + bis * (PUSH_M / cosv)[:, None]


def _tighten(clear: Clearance, legs: list[np.ndarray], parity: int) -> list[np.ndarray]:
    """Replace bends a-v-b (at interior positions of one parity) by the hull chain around the obstacles."""
    legs = list(legs)
    own_l, pos_l = [], []
    for li, p in enumerate(legs):
        idx = np.arange(1, len(p) - 1)
        idx = idx[idx % 2 == parity]
        own_l.append(np.full(len(idx), li))
        pos_l.append(idx)
    if not own_l:
        return legs
    own = np.concatenate(own_l)
    ps = np.concatenate(pos_l)
    if len(own) == 0:
        return legs
    a = np.array([legs[o][i - 1] for o, i in zip(own, ps, strict=True)])
    v = np.array([legs[o][i] for o, i in zip(own, ps, strict=True)])
    b = np.array([legs[o][i + 1] for o, i in zip(own, ps, strict=True)])
    cross = (v[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1]) - (v[:, 1] - a[:, 1]) * (b[:, 0] - a[:, 0])
    live = np.abs(cross) > 1e-9
    if not live.any():
        return legs
    own, ps, a, v, b = own[live], ps[live], a[live], v[live], b[live]
    tris = shapely.polygons(np.stack([a, v, b, a], axis=1))
    pieces_idx, pieces = [], []
    if len(clear.parts):
        ti, pi = clear.tree.query(tris, predicate="intersects")
        if len(ti):
            pieces.append(shapely.intersection(tris[ti], clear.parts[pi]))
            pieces_idx.append(ti)
    if clear.boundary is not None:
        out = shapely.difference(tris, clear.boundary)
        pieces.append(out)
        pieces_idx.append(np.arange(len(tris)))
    if not pieces:
        return legs
    geoms = np.concatenate(pieces)
    gidx = np.concatenate(pieces_idx)
    coords, ci = shapely.get_coordinates(geoms, return_index=True)
    ci = gidx[ci]
    allc = np.vstack([coords, a, b])
    alli = np.concatenate([ci, np.arange(len(tris)), np.arange(len(tris))])
    order = np.argsort(alli, kind="stable")
    mp = shapely.multipoints(allc[order], indices=alli[order])
    hulls = shapely.convex_hull(mp)
    has = np.bincount(ci, minlength=len(tris)) > 0
    cand_owner, cand_pos, cand_poly = [], [], []
    for k in np.flatnonzero(has):
        h = hulls[k]
        if shapely.get_type_id(h) != 3:  # not a polygon: nothing to wrap around
            continue
        chain = _chain(shapely.get_coordinates(h.exterior), a[k], b[k], v[k])
        if chain is None:
            continue
        new = np.vstack([a[k], chain, b[k]])
        old = np.hypot(*(v[k] - a[k])) + np.hypot(*(b[k] - v[k]))
        if float(np.hypot(*np.diff(new, axis=0).T).sum()) < old - 1e-9:
            cand_owner.append(int(own[k]))
            cand_pos.append(int(ps[k]))
            cand_poly.append(new)
    if not cand_poly:
        return legs
    seg_a = np.vstack([p[:-1] for p in cand_poly])
    seg_b = np.vstack([p[1:] for p in cand_poly])
    seg_of = np.concatenate([np.full(len(p) - 1, i) for i, p in enumerate(cand_poly)])
    ok_seg = clear.segments_clear(seg_a, seg_b)
    bad = np.bincount(seg_of[~ok_seg], minlength=len(cand_poly)) > 0
    repl: dict[int, list[tuple[int, np.ndarray]]] = {}
    for i in np.flatnonzero(~bad):
        repl.setdefault(cand_owner[i], []).append((cand_pos[i], cand_poly[i][1:-1]))
    for o, items in repl.items():
        p = legs[o]
        parts = []
        last = 0
        for pos, chain in sorted(items, key=lambda t: t[0]):
            parts.append(p[last:pos])
            parts.append(chain)
            last = pos + 1
        parts.append(p[last:])
        legs[o] = np.vstack(parts)
    return legs


def smooth_legs(clear: Clearance, grid: Grid, raw: list[np.ndarray], cycles: int = 3) -> list[np.ndarray]:
    """Smooth raw legs [P, cell centres..., Q] (segments clear) into short, exactly clear polylines."""
    legs = [_grid_pull(grid, p) for p in raw]
    for _ in range(cycles):
        legs = _removal(clear, legs)
        before = sum(len(p) for p in legs)
        legs = _tighten(clear, legs, 1)
        legs = _tighten(clear, legs, 0)
        if sum(len(p) for p in legs) == before and _ == cycles - 1:
            break
    legs = _removal(clear, legs)
    return verified(clear, legs, raw)


def verified(clear: Clearance, legs: list[np.ndarray], fallback: list[np.ndarray]) -> list[np.ndarray]:
    """The final exact check over all segments; a failing leg falls back to its raw grid polyline."""
    if not legs:
        return legs
    seg_a = np.vstack([p[:-1] for p in legs if len(p) > 1] or [np.zeros((0, 2))])
    seg_b = np.vstack([p[1:] for p in legs if len(p) > 1] or [np.zeros((0, 2))])
    seg_of = np.concatenate(
        [np.full(len(p) - 1, i) for i, p in enumerate(legs) if len(p) > 1] or [[]]
    ).astype(int)
    ok = clear.segments_clear(seg_a, seg_b)
    bad = set(np.unique(seg_of[~ok]).tolist())
    out = list(legs)
    for i in bad:
        if not clear.polyline_clear(fallback[i]):
            raise SafetyError(f"leg {i}: neither the smoothed nor the grid polyline is clear (a bug)")
        out[i] = fallback[i]
    return out


def polyline_length(p: np.ndarray) -> float:
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0
