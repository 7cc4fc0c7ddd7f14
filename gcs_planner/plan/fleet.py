"""Split the checkpoints among K vehicles that take off together: minimise the last landing.

Min-max, route first: the exact split of the tool's tour into at most K consecutive routes with
the longest as short as possible (dynamic programming over the tour), then moves off the longest
route (a checkpoint relocated next to one of its neighbours on another vehicle's route) while the
longest shrinks, and each route re-ordered when no move helps. Every route runs home -> ... ->
`end` (the start, or the finish where the field has one). `t(a, b)`: sortie_time.SortieTimes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

from gcs_planner.plan.sorties import EPS, Time, sortie_cost

Reorder = Callable[[list[int], int], list[int]]


def split_minmax(tour: Sequence[int], t: Time, k: int, home: int = 0, end: int = 0) -> list[list[int]]:
    """The consecutive split of `tour` into at most `k` routes whose longest is shortest (ties:
    the smallest total). O(k n^2) on prefix sums."""
    n = len(tour)
    if n == 0:
        return []
    k = max(1, min(k, n))
    cum = [0.0] * n
    for i in range(1, n):
        cum[i] = cum[i - 1] + t(tour[i - 1], tour[i])
    out = [t(home, c) for c in tour]
    back = [t(c, end) for c in tour]

    def cost(i: int, j: int) -> float:  # tour[i..j] inclusive
        return out[i] + cum[j] - cum[i] + back[j]

    # the shortest longest route first, then the smallest total among splits that keep to it
    # (a prefix's (longest, total) pair is not a sound DP state for the tie-break on its own)
    longest = [[math.inf] * (n + 1) for _ in range(k + 1)]
    longest[0][0] = 0.0
    for m in range(1, k + 1):
        for j in range(1, n + 1):
            longest[m][j] = min(
                (max(longest[m - 1][i], cost(i, j - 1)) for i in range(m - 1, j)), default=math.inf
            )
    cap = min(longest[m][n] for m in range(1, k + 1)) + EPS
    total = [[math.inf] * (n + 1) for _ in range(k + 1)]
    cut = [[-1] * (n + 1) for _ in range(k + 1)]
    total[0][0] = 0.0
    for m in range(1, k + 1):
        for j in range(1, n + 1):
            for i in range(m - 1, j):
                c = cost(i, j - 1)
                if c <= cap and total[m - 1][i] + c < total[m][j]:
                    total[m][j], cut[m][j] = total[m - 1][i] + c, i
    m = min(range(1, k + 1), key=lambda q: total[q][n])
    routes: list[list[int]] = []
    j = n
    while m > 0 and j > 0:
        i = cut[m][j]
        routes.append([int(c) for c in tour[i:j]])
        j, m = i, m - 1
    return routes[::-1]


def improve_minmax(
    routes: list[list[int]],
    t: Time,
    near: Mapping[int, Sequence[int]],
    reorder: Reorder | None = None,
    home: int = 0,
    end: int = 0,
    max_moves: int = 10_000,
) -> list[list[int]]:
    """Moves off the longest route while it gets shorter; the result is never longer than given."""
    work = [list(r) for r in routes]
    costs = [sortie_cost(r, t, home, end) for r in work]
    reordered_at = -1
    moves = 0
    while moves < max_moves:
        longest = max(range(len(work)), key=lambda q: costs[q])
        move = _best_move(longest, work, costs, near, t, home, end)
        if move is not None:
            a, seq_a, b, seq_b = move
            work[a], work[b] = seq_a, seq_b
            costs[a], costs[b] = sortie_cost(seq_a, t, home, end), sortie_cost(seq_b, t, home, end)
            moves += 1
            continue
        if reorder is None or reordered_at == moves:
            break
        reordered_at = moves
        for q in range(len(work)):
            if len(work[q]) > 2:
                seq = reorder(work[q], end)
                c = sortie_cost(seq, t, home, end)
                if c < costs[q] - EPS:
                    work[q], costs[q] = list(seq), c
                    moves += 1
    return [r for r in work if r]


def _best_move(a, work, costs, near, t, home, end):
    """The relocation off route `a` that lowers the longest route most (None: none does)."""
    where = {c: q for q, r in enumerate(work) for c in r}
    best = None
    best_key = (costs[a] - EPS, math.inf)
    for i, c in enumerate(work[a]):
        rest = work[a][:i] + work[a][i + 1 :]
        new_a = sortie_cost(rest, t, home, end)
        for nb in near.get(c, ()):
            b = where.get(nb)
            if b is None or b == a:
                continue
            j = work[b].index(nb)
            rest_max = max([costs[q] for q in range(len(work)) if q not in (a, b)], default=0.0)
            for pos in (j, j + 1):
                seq_b = [*work[b][:pos], c, *work[b][pos:]]
                new_b = sortie_cost(seq_b, t, home, end)
                key = (max(new_a, new_b, rest_max), new_a + new_b)
                if key < best_key:
                    best_key, best = key, (a, rest, b, seq_b)
    return best
