"""The one numba search behind A*, multi-target Dijkstra and distance fields.

A lazy binary heap over flat cell indices; 8-connected moves costing 1 and sqrt(2) (in cells), a
diagonal only when both side cells are free, so no step cuts a blocked corner. Work arrays live in
a reusable `Workspace` stamped with a generation counter: a search costs what it expands, not a
memset of the whole grid, which is what makes many short searches on a 4 M-cell grid cheap.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)
H_NONE, H_EUCLID, H_OCTILE = 0, 1, 2


class Workspace:
    """Per-thread search state for one grid shape (not thread-safe: one per worker)."""

    def __init__(self, n_cells: int):
        self.state = np.zeros(n_cells, dtype=np.int32)  # 2*gen: open (g valid), 2*gen+1: closed
        self.gmark = np.zeros(n_cells, dtype=np.int32)  # gen: the cell ends some target
        self.g = np.zeros(n_cells, dtype=np.float64)
        self.pred = np.zeros(n_cells, dtype=np.int32)
        self.heap_k = np.zeros(1024, dtype=np.float64)
        self.heap_v = np.zeros(1024, dtype=np.int64)
        self.gen = 0

    def next_gen(self) -> int:
        self.gen += 1
        if self.gen >= 2**30 - 1:  # wrap: clear the stamps once
            self.state[:] = 0
            self.gmark[:] = 0
            self.gen = 1
        return self.gen


@njit(cache=True, nogil=True)
def _push(hk, hv, n, key, val):
    if n == hk.shape[0]:
        nk = np.empty(2 * n, dtype=np.float64)
        nv = np.empty(2 * n, dtype=np.int64)
        nk[:n] = hk
        nv[:n] = hv
        hk, hv = nk, nv
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        hv[i] = hv[p]
        i = p
    hk[i] = key
    hv[i] = val
    return hk, hv, n + 1


@njit(cache=True, nogil=True)
def _pop(hk, hv, n):
    key, val = hk[0], hv[0]
    n -= 1
    lk, lv = hk[n], hv[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and hk[c + 1] < hk[c]:
            c += 1
        if hk[c] >= lk:
            break
        hk[i] = hk[c]
        hv[i] = hv[c]
        i = c
    if n > 0:
        hk[i] = lk
        hv[i] = lv
    return key, val, n


@njit(cache=True, nogil=True)
def _h(mode, r, c, hr, hc, delta):
    if mode == 0:
        return 0.0
    dr = abs(r - hr)
    dc = abs(c - hc)
    v = math.sqrt(dr * dr + dc * dc) if mode == 1 else max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc)
    v -= delta
    return v if v > 0.0 else 0.0


@njit(cache=True, nogil=True)
def search(
    blocked,
    cols,
    state,
    gmark,
    g,
    pred,
    hk,
    hv,
    gen,
    src,
    src_cost,
    goal,
    goal_tgt,
    goal_cost,
    n_tgt,
    hmode,
    hr,
    hc,
    hdelta,
    hweight,
    max_cost,
):
    """Settle cells from `src` (initial costs `src_cost`) until every target is final.

    Target t is reached through any of its goal cells e (goal[e], goal_tgt[e] == t) at g + goal_cost[e];
    `goal` must be sorted. Without a heuristic (Dijkstra) t is final once the popped key plus its
    cheapest goal cost reaches its best value; with one (A*, single target) once the key reaches it.
    Returns (best, best_cell, hk, hv, expanded); `pred` then holds the search tree (-1 at sources).
    """
    n_cells = blocked.shape[0]
    open_s = 2 * gen
    closed_s = 2 * gen + 1
    best = np.full(n_tgt, np.inf)
    best_cell = np.full(n_tgt, -1, dtype=np.int64)
    extra = np.zeros(n_tgt)
    if hmode == 0:
        extra[:] = np.inf
        for e in range(goal.shape[0]):
            t = goal_tgt[e]
            if goal_cost[e] < extra[t]:
                extra[t] = goal_cost[e]
    done = np.zeros(n_tgt, dtype=np.bool_)
    remaining = n_tgt
    thr = np.inf
    for e in range(goal.shape[0]):
        gmark[goal[e]] = gen
    n = 0
    for i in range(src.shape[0]):
        v = src[i]
        if blocked[v]:
            continue
        if state[v] != open_s or src_cost[i] < g[v]:
            state[v] = open_s
            g[v] = src_cost[i]
            pred[v] = -1
            r = v // cols
            c = v - r * cols
            hk, hv, n = _push(hk, hv, n, src_cost[i] + hweight * _h(hmode, r, c, hr, hc, hdelta), v)
    expanded = 0
    while n > 0 and (remaining > 0 or n_tgt == 0):
        key, v, n = _pop(hk, hv, n)
        if state[v] == closed_s:
            continue
        if key > max_cost:
            break
        if key >= thr:
            thr = np.inf
            for t in range(n_tgt):
                if not done[t]:
                    if key + extra[t] >= best[t]:
                        done[t] = True
                        remaining -= 1
                    elif best[t] - extra[t] < thr:
                        thr = best[t] - extra[t]
            if remaining == 0:
                break
        state[v] = closed_s
        expanded += 1
        gv = g[v]
        if gmark[v] == gen:
            lo, hi = 0, goal.shape[0]
            while lo < hi:
                mid = (lo + hi) >> 1
                if goal[mid] < v:
                    lo = mid + 1
                else:
                    hi = mid
            e = lo
            while e < goal.shape[0] and goal[e] == v:
                t = goal_tgt[e]
                val = gv + goal_cost[e]
                if val < best[t]:
                    best[t] = val
                    best_cell[t] = v
                    if not done[t] and val - extra[t] < thr:
                        thr = val - extra[t]
                e += 1
        r = v // cols
        c = v - r * cols
        rows = n_cells // cols
        for dr in range(-1, 2):
            rr = r + dr
            if rr < 0 or rr >= rows:
                continue
            for dc in range(-1, 2):
                if dr == 0 and dc == 0:
                    continue
                cc = c + dc
                if cc < 0 or cc >= cols:
                    continue
                w = rr * cols + cc
                if blocked[w] or state[w] == closed_s:
                    continue
                if dr != 0 and dc != 0:
                    if blocked[r * cols + cc] or blocked[rr * cols + c]:
                        continue
                    step = SQRT2
                else:
                    step = 1.0
                ng = gv + step
                if state[w] != open_s or ng < g[w]:
                    state[w] = open_s
                    g[w] = ng
                    pred[w] = v
                    hk, hv, n = _push(hk, hv, n, ng + hweight * _h(hmode, rr, cc, hr, hc, hdelta), w)
    # a final check for targets whose best is already exact when the heap ran dry
    return best, best_cell, hk, hv, expanded


@njit(cache=True, nogil=True)
def trace(pred, cell):
    """Flat cells from the source to `cell` along the search tree."""
    k = 0
    v = cell
    while v >= 0:
        k += 1
        v = pred[v]
    out = np.empty(k, dtype=np.int64)
    v = cell
    for i in range(k - 1, -1, -1):
        out[i] = v
        v = pred[v]
    return out


@njit(cache=True, nogil=True)
def collect(state, g, gen, out):
    """Copy the settled costs of the last search into `out` (inf elsewhere)."""
    closed_s = 2 * gen + 1
    for i in range(out.shape[0]):
        out[i] = g[i] if state[i] == closed_s else np.inf


def run(
    ws: Workspace,
    blocked_flat: np.ndarray,
    cols: int,
    src: np.ndarray,
    src_cost: np.ndarray,
    goal: np.ndarray,
    goal_tgt: np.ndarray,
    goal_cost: np.ndarray,
    n_tgt: int,
    hmode: int = H_NONE,
    hrc: tuple[float, float] = (0.0, 0.0),
    hdelta: float = 0.0,
    hweight: float = 1.0,
    max_cost: float = np.inf,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Typed wrapper: one specialisation of `search` for every caller."""
    order = np.argsort(goal, kind="stable")
    gen = ws.next_gen()
    best, best_cell, ws.heap_k, ws.heap_v, expanded = search(
        blocked_flat,
        np.int64(cols),
        ws.state,
        ws.gmark,
        ws.g,
        ws.pred,
        ws.heap_k,
        ws.heap_v,
        np.int64(gen),
        np.ascontiguousarray(src, dtype=np.int64),
        np.ascontiguousarray(src_cost, dtype=np.float64),
        np.ascontiguousarray(goal[order], dtype=np.int64),
        np.ascontiguousarray(goal_tgt[order], dtype=np.int64),
        np.ascontiguousarray(goal_cost[order], dtype=np.float64),
        np.int64(n_tgt),
        np.int64(hmode),
        float(hrc[0]),
        float(hrc[1]),
        float(hdelta),
        float(hweight),
        float(max_cost),
    )
    return best, best_cell, int(expanded)


def flat_blocked(blocked: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(blocked, dtype=np.bool_).ravel()
