"""The paper's mutations (swap, flip, slide) plus a segment-swap double bridge, on the middle genes only.

Genes at positions lo..hi move; the fixed start (position 0) and, for an open path, the finish
(position n-1) never do.  Each operator reports the cities whose tour edges changed, so local
search only has to look there, and the change of the tour's length (from the few edges it
replaces: the matrix is symmetric), so a child is priced without summing its n edges.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SWAP, FLIP, SLIDE, BRIDGE = 0, 1, 2, 3
N_OPERATORS = 4


@njit(inline="always")
def _two_points(lo, hi, window):
    i = np.random.randint(lo, hi)
    top = hi if window <= 0 else min(hi, i + window)
    j = np.random.randint(i + 1, top + 1)
    return i, j


@njit(inline="always")
def _mark(tour, touched, count, p):
    n = tour.shape[0]
    for q in (p - 1, p, p + 1):
        touched[count] = tour[q % n]
        count += 1
    return count


@njit(cache=True)
def mutate(tour, pos, op, lo, hi, window, touched, tmp, dist):
    """Apply `op` between random points of lo..hi; write changed cities to `touched`; return how
    many, and the change of the tour's length on the symmetric matrix `dist`."""
    n = tour.shape[0]
    if hi - lo < 1:
        return 0, 0.0
    if op == BRIDGE and hi - lo < 2:
        op = SWAP
    if op == BRIDGE:
        i = np.random.randint(lo, hi - 1)
        top = hi if window <= 0 else min(hi, i + window)
        j = np.random.randint(i + 1, top)
        k = np.random.randint(j, top + 1)
        p, a0, a1, b0, b1, z = tour[i - 1], tour[i], tour[j - 1], tour[j], tour[k], tour[(k + 1) % n]
        delta = dist[p, b0] + dist[b1, a0] + dist[a1, z] - dist[p, a0] - dist[a1, b0] - dist[b1, z]
        m = 0
        for q in range(j, k + 1):
            tmp[m] = tour[q]
            m += 1
        for q in range(i, j):
            tmp[m] = tour[q]
            m += 1
        for q in range(m):
            tour[i + q] = tmp[q]
            pos[tmp[q]] = i + q
        c = _mark(tour, touched, 0, i)
        c = _mark(tour, touched, c, i + k - j)
        c = _mark(tour, touched, c, i + k - j + 1)
        return _mark(tour, touched, c, k), delta
    i, j = _two_points(lo, hi, window)
    a, x, y, e = tour[i - 1], tour[i], tour[j], tour[(j + 1) % n]
    if op == SWAP:
        if j == i + 1:
            delta = dist[a, y] + dist[x, e] - dist[a, x] - dist[y, e]
        else:
            b, c = tour[i + 1], tour[j - 1]
            delta = dist[a, y] + dist[y, b] + dist[c, x] + dist[x, e] - dist[a, x] - dist[x, b] - dist[c, y]
            delta -= dist[y, e]
    elif op == FLIP:
        delta = dist[a, y] + dist[x, e] - dist[a, x] - dist[y, e]
    else:
        b = tour[i + 1]
        delta = dist[a, b] + dist[y, x] + dist[x, e] - dist[a, x] - dist[x, b] - dist[y, e]
    if op == SWAP:
        a = tour[i]
        tour[i] = tour[j]
        tour[j] = a
        pos[tour[i]] = i
        pos[tour[j]] = j
    elif op == FLIP:
        a, b = i, j
        while a < b:
            x = tour[a]
            tour[a] = tour[b]
            tour[b] = x
            a += 1
            b -= 1
        for q in range(i, j + 1):
            pos[tour[q]] = q
    else:
        x = tour[i]
        for q in range(i, j):
            tour[q] = tour[q + 1]
        tour[j] = x
        for q in range(i, j + 1):
            pos[tour[q]] = q
    c = _mark(tour, touched, 0, i)
    c = _mark(tour, touched, c, j - 1)
    return _mark(tour, touched, c, j), delta


@njit(cache=True)
def order_crossover(child, child_pos, p1, p2, lo, hi, used):
    """Single-point crossover kept a permutation: p1's genes up to the cut, then the rest in p2's order."""
    n = child.shape[0]
    cut = np.random.randint(lo, hi + 1)
    used[:] = False
    for q in range(cut):
        child[q] = p1[q]
        used[p1[q]] = True
    q = cut
    for r in range(n):
        city = p2[r]
        if not used[city]:
            child[q] = city
            q += 1
    for r in range(n):
        child_pos[child[r]] = r
