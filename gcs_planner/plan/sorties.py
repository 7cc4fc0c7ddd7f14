"""Split one tour into sorties that each fit a battery: route first, split second, then improve.

The checkpoints are nodes of the leg matrix (field/nodes.py); a sortie is the list of checkpoint
nodes it visits, flown home -> ... -> home, the last one ending at the finish. `t(a, b)` is the
time between nodes (sortie_time.SortieTimes: out and back included), `budget` the usable time of
one battery. The objective is the total flight time. Plain lists and callables in and out, so the
tests can feed any matrix and compare with exhaustive search.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from gcs_planner.errors import PlanningError

Time = Callable[[int, int], float]
Reorder = Callable[[list[int], int], list[int]]  # (sortie, end node) -> a better order or the same
EPS = 1e-9


def sortie_cost(seq: Sequence[int], t: Time, home: int, end: int) -> float:
    """Time of one sortie: home -> seq... -> end."""
    if not seq:
        return 0.0
    total = t(home, seq[0]) + t(seq[-1], end)
    for a, b in itertools.pairwise(seq):
        total += t(a, b)
    return total


def split_tour(
    tour: Sequence[int], t: Time, budget: float, home: int = 0, finish: int = 0
) -> list[list[int]]:
    """The exact best split of `tour` into consecutive sorties within `budget` (Beasley's
    route-first cluster-second DP, O(n^2) with the sweep cut where a sortie can only grow longer).
    Raises PlanningError when no split fits (see `too_long` for the checkpoint to blame)."""
    n = len(tour)
    if n == 0:
        return []
    cum = np.zeros(n)
    for k in range(1, n):
        cum[k] = cum[k - 1] + t(tour[k - 1], tour[k])
    best = np.full(n + 1, math.inf)
    best[0] = 0.0
    cut = np.full(n + 1, -1, dtype=np.int64)
    for i in range(n):
        if not math.isfinite(best[i]):
            continue
        out = t(home, tour[i])
        for j in range(i, n):
            core = out + cum[j] - cum[i]
            if core > budget + EPS:
                break  # legs are positive: a longer sortie only takes longer
            cost = core + t(tour[j], finish if j == n - 1 else home)
            if cost <= budget + EPS and best[i] + cost < best[j + 1] - EPS:
                best[j + 1] = best[i] + cost
                cut[j + 1] = i
    if not math.isfinite(best[n]):
        raise PlanningError("no split of the tour fits the budget")
    sorties: list[list[int]] = []
    j = n
    while j > 0:
        i = int(cut[j])
        sorties.append([int(v) for v in tour[i:j]])
        j = i
    return sorties[::-1]


def too_long(nodes: Sequence[int], t: Time, budget: float, home: int = 0, finish: int = 0) -> list[int]:
    """Checkpoint nodes that no sortie can hold: out and back alone exceed the budget."""
    return [c for c in nodes if min(t(home, c) + t(c, home), t(home, c) + t(c, finish)) > budget + EPS]


def improve(
    sorties: list[list[int]],
    t: Time,
    budget: float,
    near: Mapping[int, Sequence[int]],
    reorder: Reorder | None = None,
    home: int = 0,
    finish: int = 0,
    max_rounds: int = 8,
    floor: Time | None = None,
) -> list[list[int]]:
    """Moves between sorties while the total time falls: relocate a checkpoint (to a position next
    to one of its `near` neighbours in another sortie), swap two checkpoints of different sorties,
    and `reorder` each sortie a move touched. Every sortie stays within `budget`; a sortie emptied
    by relocations is dropped. The last sortie keeps the finish. `floor(a, b) <= t(a, b)` for
    every pair (default 0): a move it shows cannot gain is passed over before its new legs are
    priced."""
    floor = floor or _no_floor
    st = _Sorties([list(s) for s in sorties], t, budget, home, finish, floor)
    # a checkpoint's moves depend only on its sortie and its neighbours' sorties: one whose moves
    # all failed is not tried again until one of those sorties changes (the same moves, fewer tries)
    failed: dict[int, tuple[int, ...]] = {}
    for _ in range(max_rounds):
        touched: set[int] = set()
        where = {c: k for k, s in enumerate(st.work) for c in s}
        for c in list(where):
            state = st.state_around(c, where, near)
            if failed.get(c) == state:
                continue
            if not st.relocate(c, where, near, touched) and not st.swap(c, where, near, touched):
                failed[c] = state
        if reorder is not None:
            for k in sorted(touched):
                if k < len(st.work) and len(st.work[k]) > 2:
                    seq = reorder(st.work[k], st.end_of(k))
                    new = st.cost(k, seq)
                    if new < st.costs[k] - EPS:
                        st.work[k], st.costs[k] = list(seq), new
                        st.changed(k)
        if any(not s for s in st.work):
            keep_last_finish = bool(st.work[-1]) or finish == home
            work = [s for s in st.work if s]
            if not keep_last_finish:  # the last sortie emptied: the new last must reach the finish
                work = _refit_finish(work, t, budget, home, finish)
            st = _Sorties(work, t, budget, home, finish, floor)
            failed.clear()  # the sorties are numbered anew
        if not touched:
            break
    return st.work


class _Sorties:
    """The sorties being improved and their times; a move is priced by the legs it changes (a
    sortie's time is a sum over its legs), and a sortie it touches is summed again whole."""

    def __init__(self, work: list[list[int]], t: Time, budget: float, home: int, finish: int, floor: Time):
        self.work, self.t, self.budget, self.home, self.finish = work, t, budget, home, finish
        self.floor = floor
        self.costs = [self.cost(k) for k in range(len(work))]
        self._stamps = itertools.count(len(work))
        self.stamp = list(range(len(work)))  # a new number whenever the sortie changes

    def changed(self, *ks: int) -> None:
        for k in ks:
            self.stamp[k] = next(self._stamps)

    def state_around(
        self, c: int, where: Mapping[int, int], near: Mapping[int, Sequence[int]]
    ) -> tuple[int, ...]:
        """What c's moves depend on: the stamps of its sortie and of each neighbour's sortie."""
        return (
            self.stamp[where[c]],
            *(self.stamp[where[nb]] if nb in where else -1 for nb in near.get(c, ())),
        )

    def end_of(self, k: int) -> int:
        return self.finish if k == len(self.work) - 1 else self.home

    def cost(self, k: int, seq: Sequence[int] | None = None) -> float:
        return sortie_cost(self.work[k] if seq is None else seq, self.t, self.home, self.end_of(k))

    def gap(self, k: int, i: int) -> tuple[int, int]:
        """The nodes either side of the gap before position i of sortie k (home or its end outside)."""
        seq = self.work[k]
        return (seq[i - 1] if i > 0 else self.home), (seq[i] if i < len(seq) else self.end_of(k))

    def around(self, k: int, i: int) -> tuple[int, int]:
        """The nodes before and after the checkpoint at position i of sortie k."""
        return self.gap(k, i)[0], self.gap(k, i + 1)[1]

    def relocate(
        self, c: int, where: dict[int, int], near: Mapping[int, Sequence[int]], touched: set[int]
    ) -> bool:
        work, costs, t, fl = self.work, self.costs, self.t, self.floor
        a = where[c]
        i = work[a].index(c)
        if len(work[a]) == 1:
            saved = costs[a]  # the sortie goes
        else:
            p, q = self.around(a, i)
            saved = t(p, c) + t(c, q) - t(p, q)
        best: tuple[float, int, int] | None = None
        for nb in near.get(c, ()):
            b = where.get(nb)
            if b is None or b == a:
                continue
            j = work[b].index(nb)
            for pos in (j, j + 1):
                u, v = self.gap(b, pos)
                most = saved - (fl(u, c) + fl(c, v) - t(u, v))  # the gain is at most this
                if most <= EPS or (best is not None and most <= best[0]):
                    continue
                new_b = costs[b] + t(u, c) + t(c, v) - t(u, v)
                gain = saved - (new_b - costs[b])
                if new_b <= self.budget + EPS and gain > EPS and (best is None or gain > best[0]):
                    best = (gain, b, pos)
        if best is None:
            return False
        _, b, pos = best
        work[a] = work[a][:i] + work[a][i + 1 :]
        work[b] = [*work[b][:pos], c, *work[b][pos:]]
        costs[a], costs[b] = self.cost(a), self.cost(b)
        self.changed(a, b)
        where[c] = b
        touched.update((a, b))
        return True

    def swap(
        self, c: int, where: dict[int, int], near: Mapping[int, Sequence[int]], touched: set[int]
    ) -> bool:
        work, costs, t, fl = self.work, self.costs, self.t, self.floor
        a = where[c]
        i = work[a].index(c)
        pa, qa = self.around(a, i)
        for nb in near.get(c, ()):
            b = where.get(nb)
            if b is None or b == a:
                continue
            j = work[b].index(nb)
            pb, qb = self.around(b, j)
            out = t(pa, c) + t(c, qa) + t(pb, nb) + t(nb, qb)  # the legs the swap replaces
            if fl(pa, nb) + fl(nb, qa) + fl(pb, c) + fl(c, qb) >= out - EPS:
                continue  # the new legs cannot be shorter
            new_a = costs[a] - t(pa, c) - t(c, qa) + t(pa, nb) + t(nb, qa)
            new_b = costs[b] - t(pb, nb) - t(nb, qb) + t(pb, c) + t(c, qb)
            fits = new_a <= self.budget + EPS and new_b <= self.budget + EPS
            if fits and new_a + new_b < costs[a] + costs[b] - EPS:
                work[a][i], work[b][j] = nb, c
                costs[a], costs[b] = self.cost(a), self.cost(b)
                self.changed(a, b)
                where[c], where[nb] = b, a
                touched.update((a, b))
                return True
        return False


def _no_floor(_a: int, _b: int) -> float:
    return 0.0


def _refit_finish(work: list[list[int]], t: Time, budget: float, home: int, finish: int) -> list[list[int]]:
    """After the last sortie emptied, the sortie that now ends at the finish must still fit."""
    if sortie_cost(work[-1], t, home, finish) <= budget + EPS:
        return work
    for k in range(len(work) - 1):
        if sortie_cost(work[k], t, home, finish) <= budget + EPS:
            return [*work[:k], *work[k + 1 :], work[k]]
    return split_tour([c for s in work for c in s], t, budget, home, finish)
