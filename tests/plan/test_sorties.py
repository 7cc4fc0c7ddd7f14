"""The sortie split against exhaustive search: every cut set of small giant tours, every partition
and order of tiny instances; and the moves never break the budget or lose a checkpoint."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from sortiekit import matrix_time, random_times

from gcs_planner.errors import PlanningError
from gcs_planner.plan.sorties import _Sorties, improve, sortie_cost, split_tour, too_long


def brute_split(tour: list[int], t, budget: float, home: int, finish: int) -> float:
    """Every set of cut points: the cheapest split whose sorties all fit."""
    n = len(tour)
    best = math.inf
    for mask in range(1 << (n - 1)):
        cuts = [0] + [k + 1 for k in range(n - 1) if mask >> k & 1] + [n]
        parts = [tour[a:b] for a, b in itertools.pairwise(cuts)]
        costs = [
            sortie_cost(p, t, home, finish if k == len(parts) - 1 else home) for k, p in enumerate(parts)
        ]
        if max(costs) <= budget + 1e-9:
            best = min(best, sum(costs))
    return best


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 9), st.integers(0, 2**31 - 1), st.floats(0.0, 1.0), st.booleans())
def test_the_split_is_the_best_of_every_cut_set(n: int, seed: int, slack: float, open_path: bool) -> None:
    rng = np.random.default_rng(seed)
    finish = 1 if open_path else 0
    first = 2 if open_path else 1
    m = random_times(rng, n + first)
    if open_path:
        m[0, 1] = m[1, 0] = 0.0
    t = matrix_time(m)
    tour = list(rng.permutation(np.arange(first, first + n)).astype(int))
    tightest = max(min(t(0, c) + t(c, 0), t(0, c) + t(c, finish)) for c in tour)
    budget = tightest + slack * (sortie_cost(tour, t, 0, finish) - tightest) + 1.0
    expected = brute_split(tour, t, budget, 0, finish)
    if not math.isfinite(expected):
        with pytest.raises(PlanningError):
            split_tour(tour, t, budget, 0, finish)
        return
    parts = split_tour(tour, t, budget, 0, finish)
    assert [c for p in parts for c in p] == tour  # consecutive pieces of the giant tour, in order
    costs = [sortie_cost(p, t, 0, finish if k == len(parts) - 1 else 0) for k, p in enumerate(parts)]
    assert max(costs) <= budget + 1e-9
    assert sum(costs) == pytest.approx(expected, rel=1e-12)


def test_a_checkpoint_beyond_any_battery_is_named() -> None:
    m = np.array([[0, 10, 500], [8, 0, 9], [400, 9, 0]], dtype=float)
    assert too_long([1, 2], matrix_time(m), 100.0) == [2]
    assert too_long([1], matrix_time(m), 100.0) == []


def best_partition(nodes: list[int], t, budget: float) -> float:
    """Every set partition of the checkpoints, every order of every block (closed tours)."""
    best = math.inf

    def partitions(items: list[int]):
        if not items:
            yield []
            return
        head, rest = items[0], items[1:]
        for part in partitions(rest):
            for k in range(len(part)):
                yield [*part[:k], [head, *part[k]], *part[k + 1 :]]
            yield [[head], *part]

    for part in partitions(nodes):
        total = 0.0
        for block in part:
            c = min(sortie_cost(list(p), t, 0, 0) for p in itertools.permutations(block))
            if c > budget + 1e-9:
                total = math.inf
                break
            total += c
        best = min(best, total)
    return best


def exact_reorder(t):
    def reorder(seq: list[int], end: int) -> list[int]:
        return list(min(itertools.permutations(seq), key=lambda p: sortie_cost(list(p), t, 0, end)))

    return reorder


def test_two_clusters_interleaved_in_the_giant_tour_are_flown_one_per_sortie() -> None:
    """East and west clusters, the giant tour zig-zagging between them: the split of that tour
    alone pays for the zig-zags, the moves recover the enumerated optimum."""
    xy = np.array([[0, 0], [500, 0], [510, 20], [520, -10], [-500, 0], [-510, 15], [-520, -15]], float)
    m = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) / 5.0 + 3.0
    np.fill_diagonal(m, 0.0)
    t = matrix_time(m)
    tour = [1, 4, 2, 5, 3, 6]
    budget = 240.0
    opt = best_partition(tour, t, budget)
    near = {c: sorted((d for d in tour if d != c), key=lambda d: m[c, d])[:3] for c in tour}
    first = split_tour(tour, t, budget)
    got = improve(first, t, budget, near, exact_reorder(t))
    total = sum(sortie_cost(s, t, 0, 0) for s in got)
    assert sum(sortie_cost(s, t, 0, 0) for s in first) > opt + 1.0
    assert total == pytest.approx(opt)
    assert sorted(map(sorted, got)) == [[1, 2, 3], [4, 5, 6]]


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.integers(0, 2**31 - 1), st.floats(0.0, 1.0))
def test_moves_keep_every_checkpoint_once_within_budget_and_never_cost_more(
    n: int, seed: int, slack: float
) -> None:
    rng = np.random.default_rng(seed)
    m = random_times(rng, n + 1)
    t = matrix_time(m)
    tour = list(range(1, n + 1))
    tightest = max(t(0, c) + t(c, 0) for c in tour)
    budget = tightest + slack * (sortie_cost(tour, t, 0, 0) - tightest) + 1.0
    parts = split_tour(tour, t, budget)
    near = {c: [d for d in tour if d != c] for c in tour}
    got = improve(parts, t, budget, near, exact_reorder(t))
    assert sorted(c for s in got for c in s) == tour
    assert all(s and sortie_cost(s, t, 0, 0) <= budget + 1e-9 for s in got)
    total = sum(sortie_cost(s, t, 0, 0) for s in got)
    assert total <= sum(sortie_cost(s, t, 0, 0) for s in parts) + 1e-9
    assert total >= best_partition(tour, t, budget) - 1e-6  # the enumeration is a true optimum


def test_an_emptied_last_sortie_hands_the_finish_on() -> None:
    """Open path: node 1 is the finish. Whatever the moves do, the last sortie ends there."""
    rng = np.random.default_rng(3)
    m = random_times(rng, 7)
    m[0, 1] = m[1, 0] = 0.0
    t = matrix_time(m)
    tour = [2, 3, 4, 5, 6]
    budget = max(t(0, c) + t(c, 0) for c in tour) + 30.0
    parts = split_tour(tour, t, budget, 0, 1)
    near = {c: [d for d in tour if d != c] for c in tour}
    got = improve(parts, t, budget, near, exact_reorder(t), 0, 1)
    costs = [sortie_cost(s, t, 0, 1 if k == len(got) - 1 else 0) for k, s in enumerate(got)]
    assert max(costs) <= budget + 1e-9
    assert sorted(c for s in got for c in s) == tour


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 7), st.integers(0, 2**31 - 1), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_a_floor_changes_which_legs_are_priced_not_the_sorties(
    n: int, seed: int, slack: float, k: float
) -> None:
    """improve with a lower bound of the times (k of the real one, 0 <= k <= 1: from useless to
    exact) makes the same sorties as without, and prices no more legs."""
    rng = np.random.default_rng(seed)
    m = random_times(rng, n + 1)
    t = matrix_time(m)
    priced: dict[str, set[tuple[int, int]]] = {"with": set(), "without": set()}

    def counted(name: str):
        def f(a: int, b: int) -> float:
            priced[name].add((a, b))
            return t(a, b)

        return f

    tour = list(range(1, n + 1))
    tightest = max(t(0, c) + t(c, 0) for c in tour)
    budget = tightest + slack * (sortie_cost(tour, t, 0, 0) - tightest) + 1.0
    parts = split_tour(tour, t, budget)
    near = {c: [d for d in tour if d != c] for c in tour}
    plain = improve(parts, counted("without"), budget, near, exact_reorder(t))
    bounded = improve(parts, counted("with"), budget, near, exact_reorder(t), floor=lambda a, b: k * t(a, b))
    assert bounded == plain
    assert priced["with"] <= priced["without"]


def improving_move(parts: list[list[int]], t, budget: float, near: dict[int, list[int]]) -> str | None:
    """A relocation of a checkpoint next to one of its `near` neighbours in another sortie, or a
    swap with such a neighbour, that lowers the total within the budget: the moves improve makes,
    each tried by pricing the two sorties whole (closed sorties)."""
    where = {c: k for k, s in enumerate(parts) for c in s}
    cost = [sortie_cost(s, t, 0, 0) for s in parts]
    for c, nbs in near.items():
        a = where[c]
        i = parts[a].index(c)
        for nb in nbs:
            b = where[nb]
            if b == a:
                continue
            j = parts[b].index(nb)
            rest = parts[a][:i] + parts[a][i + 1 :]
            for pos in (j, j + 1):
                moved = [*parts[b][:pos], c, *parts[b][pos:]]
                new_a, new_b = sortie_cost(rest, t, 0, 0), sortie_cost(moved, t, 0, 0)
                if new_b <= budget + 1e-9 and new_a + new_b < cost[a] + cost[b] - 1e-6:
                    return f"move {c} into sortie {b} at {pos}"
            sa, sb = list(parts[a]), list(parts[b])
            sa[i], sb[j] = nb, c
            new_a, new_b = sortie_cost(sa, t, 0, 0), sortie_cost(sb, t, 0, 0)
            if max(new_a, new_b) <= budget + 1e-9 and new_a + new_b < cost[a] + cost[b] - 1e-6:
                return f"swap {c} and {nb}"
    return None


def plane_instance(n: int, seed: int, slack: float):
    """Points in the plane, 3 neighbours each (a move changes sorties a checkpoint only
    neighbours) and a tight budget (several sorties); a cheap re-order sweeping round home."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-500.0, 500.0, (n + 1, 2))
    m = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) / 5.0 + 3.0
    np.fill_diagonal(m, 0.0)
    t = matrix_time(m)
    tour = [int(c) for c in rng.permutation(np.arange(1, n + 1))]
    tightest = max(t(0, c) + t(c, 0) for c in tour)
    budget = tightest + slack * (sortie_cost(tour, t, 0, 0) - tightest) + 1.0
    near = {c: sorted((d for d in tour if d != c), key=lambda d: m[c, d])[:3] for c in tour}
    angle = np.arctan2(xy[:, 1], xy[:, 0])

    def sweep(seq: list[int], _end: int) -> list[int]:
        return sorted(seq, key=lambda c: angle[c])

    return t, split_tour(tour, t, budget), budget, near, sweep


@settings(max_examples=80, deadline=None)
@given(st.integers(6, 16), st.integers(0, 2**31 - 1), st.floats(0.0, 0.3), st.booleans())
def test_the_moves_end_where_no_relocation_or_swap_gains(
    n: int, seed: int, slack: float, reordered: bool
) -> None:
    """Run to the end, the moves leave no gaining relocation or swap (each tried by pricing its
    sorties whole): a checkpoint improve passes over as already tried must really have none."""
    t, parts, budget, near, sweep = plane_instance(n, seed, slack)
    got = improve(parts, t, budget, near, sweep if reordered else None, max_rounds=10_000)
    assert sorted(c for s in got for c in s) == sorted(c for s in parts for c in s)
    assert improving_move(got, t, budget, near) is None


@settings(max_examples=80, deadline=None)
@given(st.integers(6, 16), st.integers(0, 2**31 - 1), st.floats(0.0, 0.3), st.booleans())
# found by search with the memory broken on purpose, one case each: a swap not marking its two
# sorties changed, the checkpoint's own sortie left out of its state, a kept re-order not marking
# its sortie, the memory kept when an emptied sortie renumbers the rest
@example(20, 67, 0.15, False)
@example(16, 34, 0.3, True)
@example(8, 3, 0.3, True)
@example(20, 42, 0.02, False)
def test_passing_over_tried_checkpoints_makes_the_same_sorties_as_trying_all(
    n: int, seed: int, slack: float, reordered: bool
) -> None:
    """The memory of failed checkpoints only saves work: with it made to forget everything (each
    state unlike any other), the moves and the sorties are the same."""
    t, parts, budget, near, sweep = plane_instance(n, seed, slack)
    reorder = sweep if reordered else None
    remembered = improve(parts, t, budget, near, reorder)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_Sorties, "state_around", lambda *_args: object())
        forgetful = improve(parts, t, budget, near, reorder)
    assert remembered == forgetful
