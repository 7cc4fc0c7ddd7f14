"""Numba local search on an array tour: 2-opt and Or-opt over matrix neighbour lists with a don't-look queue.

A tour is a permutation `tour` of all nodes read cyclically, with `pos` its inverse.  Position 0 never
moves, so the GA's fixed start gene stays in place; an open path is a closed tour whose finish->start
edge carries a large negative weight, so no improving move ever removes it.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def neighbour_lists(dist: np.ndarray, k: int) -> np.ndarray:
    """k nearest by the matrix itself (not coordinates): later matrices are obstacle-aware path lengths."""
    n = dist.shape[0]
    k = max(0, min(k, n - 1))
    if k == 0:
        return np.zeros((n, 0), dtype=np.int64)
    d = dist.copy()
    np.fill_diagonal(d, np.inf)
    part = np.argpartition(d, k - 1, axis=1)[:, :k] if k < n - 1 else np.argsort(d, axis=1)[:, :k]
    rows = np.arange(n)[:, None]
    order = np.argsort(d[rows, part], axis=1, kind="stable")
    return np.ascontiguousarray(part[rows, order].astype(np.int64))


@njit(cache=True)
def tour_length(tour: np.ndarray, dist: np.ndarray) -> float:
    n = tour.shape[0]
    total = 0.0
    for i in range(n):
        total += dist[tour[i], tour[(i + 1) % n]]
    return total


@njit(cache=True)
def _reverse_path(tour, pos, i, j):
    """Reverse the cyclic path from position i to j, or its complement when the path holds position 0."""
    n = tour.shape[0]
    if i > j or i == 0:
        i, j = (j + 1) % n, i - 1
        if i == 0 and j == -1:
            return
        if j < 0:
            j += n
    while i < j:
        a = tour[i]
        b = tour[j]
        tour[i] = b
        pos[b] = i
        tour[j] = a
        pos[a] = j
        i += 1
        j -= 1


@njit(inline="always")
def _try_2opt(a, tour, pos, dist, neigh, eps, touched):
    """First improving 2-opt move at city a; a gain needs a new edge shorter than a removed one."""
    n = tour.shape[0]
    for direction in range(2):
        b = tour[(pos[a] + 1) % n] if direction == 0 else tour[(pos[a] - 1) % n]
        dab = dist[a, b]
        for k in range(neigh.shape[1]):
            c = neigh[a, k]
            g1 = dab - dist[a, c]
            if g1 <= eps:
                break
            d = tour[(pos[c] + 1) % n] if direction == 0 else tour[(pos[c] - 1) % n]
            if c == b or d == a:
                continue
            gain = g1 + dist[c, d] - dist[b, d]
            if gain > eps:
                if direction == 0:
                    _reverse_path(tour, pos, pos[b], pos[c])
                else:
                    _reverse_path(tour, pos, pos[a], pos[d])
                touched[0] = a
                touched[1] = b
                touched[2] = c
                touched[3] = d
                return 4, gain
    return 0, 0.0


@njit(cache=True)
def _make_2opt(tour, pos, a, b, c, d):
    """Replace tour edges (a,b), (c,d) by (a,c), (b,d); b follows a as d follows c, in either direction."""
    n = tour.shape[0]
    if tour[(pos[a] + 1) % n] == b:
        _reverse_path(tour, pos, pos[b], pos[c])
    else:
        _reverse_path(tour, pos, pos[a], pos[d])


@njit(cache=True)
def _move_segment(tour, pos, p, s1, s2, nx, c, e, reverse):
    """Move the segment p->[s1..s2]->nx between c->e as c->s2..s1->e (`reverse`) or c->s1..s2->e.

    Done as two or three 2-opt reversals, so the cost follows how far the segment travels, not n.
    """
    if e == p:
        _make_2opt(tour, pos, c, p, s2, nx)
    else:
        _make_2opt(tour, pos, p, s1, c, e)
        if c != nx:
            _make_2opt(tour, pos, p, c, nx, s2)
    if not reverse and s1 != s2:
        _make_2opt(tour, pos, c, s2, s1, e)


@njit(inline="always")
def _try_oropt(a, tour, pos, dist, neigh, eps, touched):
    """First improving move of a 1-3 city segment ending at a, either way round, next to a neighbour."""
    n = tour.shape[0]
    for seg_len in range(1, 4):
        if n < seg_len + 3:
            break
        for side in range(2 if seg_len > 1 else 1):
            if side == 0:
                s1 = a
                s2 = tour[(pos[a] + seg_len - 1) % n]
            else:
                s2 = a
                s1 = tour[(pos[a] - seg_len + 1) % n]
            p = tour[(pos[s1] - 1) % n]
            nx = tour[(pos[s2] + 1) % n]
            g0 = dist[p, s1] + dist[s2, nx] - dist[p, nx]
            if g0 <= eps:
                continue
            for end in range(2):
                x = s1 if end == 0 else s2
                for k in range(neigh.shape[1]):
                    c = neigh[x, k]
                    g1 = g0 - dist[x, c]
                    if g1 <= eps:
                        break
                    if (pos[c] - pos[s1]) % n < seg_len:
                        continue
                    # target edge c -> succ(c)
                    e = tour[(pos[c] + 1) % n]
                    if c != p:
                        other = s2 if end == 0 else s1
                        gain = g1 + dist[c, e] - dist[other, e]
                        if gain > eps:
                            _move_segment(tour, pos, p, s1, s2, nx, c, e, end == 1)
                            touched[0] = p
                            touched[1] = nx
                            touched[2] = s1
                            touched[3] = s2
                            touched[4] = c
                            touched[5] = e
                            return 6, gain
                    # target edge pred(c) -> c
                    b = tour[(pos[c] - 1) % n]
                    if c != nx:
                        other = s2 if end == 0 else s1
                        gain = g1 + dist[b, c] - dist[b, other]
                        if gain > eps:
                            _move_segment(tour, pos, p, s1, s2, nx, b, c, end == 0)
                            touched[0] = p
                            touched[1] = nx
                            touched[2] = s1
                            touched[3] = s2
                            touched[4] = b
                            touched[5] = c
                            return 6, gain
    return 0, 0.0


@njit(cache=True)
def local_search(tour, pos, dist, neigh, seeds, count, queue, in_queue, eps, or_opt):
    """Improve `tour` in place, looking first at the cities `seeds[:count]` (`in_queue` all False on entry);
    returns the length removed.

    Only queued cities are examined (don't-look bits), so repairing a small kick costs little.
    """
    n = tour.shape[0]
    touched = np.empty(6, dtype=np.int64)
    head = 0
    m = 0
    for t in range(count):
        x = seeds[t]
        if not in_queue[x]:
            in_queue[x] = True
            queue[m] = x
            m += 1
    count = m
    total = 0.0
    if n < 4:
        for i in range(count):
            in_queue[queue[i]] = False
        return total
    while count > 0:
        a = queue[head]
        head = (head + 1) % n
        count -= 1
        in_queue[a] = False
        while True:
            moved, gain = _try_2opt(a, tour, pos, dist, neigh, eps, touched)
            if moved == 0 and or_opt:
                moved, gain = _try_oropt(a, tour, pos, dist, neigh, eps, touched)
            if moved == 0:
                break
            total += gain
            for t in range(moved):
                x = touched[t]
                if x != a and not in_queue[x]:
                    in_queue[x] = True
                    queue[(head + count) % n] = x
                    count += 1
    return total
