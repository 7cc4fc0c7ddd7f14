"""Local search kernels: at a fixpoint no improving 2-opt move remains, nor any neighbour-list Or-opt move."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.route.ga import _working_matrix
from gcs_planner.route.local_search import local_search, neighbour_lists, tour_length
from gcs_planner.route.operators import mutate


def matrix(n: int, seed: int, metric: bool) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if metric:
        p = rng.random((n, 2)) * 100.0
        return np.sqrt(((p[:, None] - p[None]) ** 2).sum(-1))
    a = rng.random((n, n)) * 100.0
    d = a + a.T
    np.fill_diagonal(d, 0.0)
    return d


def optimise(d: np.ndarray, tour: np.ndarray, or_opt: bool) -> np.ndarray:
    """Repeat full-queue passes: don't-look bits alone only approximate a local optimum."""
    n = len(d)
    tour = tour.copy()
    pos = np.empty(n, dtype=np.int64)
    pos[tour] = np.arange(n)
    neigh = neighbour_lists(d, n - 1)
    before = np.inf
    while True:
        queue = np.empty(n, dtype=np.int64)
        in_queue = np.zeros(n, dtype=np.bool_)
        seeds = np.arange(n, dtype=np.int64)
        local_search(tour, pos, d, neigh, seeds, n, queue, in_queue, 1e-9, or_opt)
        assert not in_queue.any()
        assert np.array_equal(pos[tour], np.arange(n))
        now = tour_length(tour, d)
        assert now <= before + 1e-9
        if now >= before - 1e-9:
            return tour
        before = now


def improving_2opt(d: np.ndarray, t: np.ndarray) -> bool:
    n = len(t)
    for i in range(n):
        for j in range(i + 2, n):
            a, b, c, e = t[i], t[i + 1], t[j], t[(j + 1) % n]
            if e == a:
                continue
            if d[a, b] + d[c, e] - d[a, c] - d[b, e] > 1e-7:
                return True
    return False


def improving_oropt(d: np.ndarray, t: np.ndarray) -> bool:
    """Segment moves of 1-3 cities whose new end edge is shorter than the removal gain (Bentley)."""
    n = len(t)
    for i in range(n):
        for length in (1, 2, 3):
            if n < length + 3:
                continue
            seg = [t[(i + q) % n] for q in range(length)]
            p, nx = t[(i - 1) % n], t[(i + length) % n]
            g0 = d[p, seg[0]] + d[seg[-1], nx] - d[p, nx]
            rest = [t[(i + length + q) % n] for q in range(n - length)]
            for q in range(len(rest) - 1):
                c, e = rest[q], rest[q + 1]
                for u, v in ((seg[0], seg[-1]), (seg[-1], seg[0])):
                    gain = g0 + d[c, e] - d[c, u] - d[v, e]
                    if gain > 1e-7 and (d[c, u] < g0 - 1e-9 or d[v, e] < g0 - 1e-9):
                        return True
    return False


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("metric", [True, False])
def test_two_opt_fixpoint_has_no_improving_move(seed: int, metric: bool) -> None:
    n = 14 + seed
    d = matrix(n, seed, metric)
    tour = optimise(d, np.random.default_rng(seed).permutation(n), or_opt=False)
    assert not improving_2opt(d, tour)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("metric", [True, False])
def test_or_opt_fixpoint_has_no_improving_move(seed: int, metric: bool) -> None:
    n = 12 + seed
    d = matrix(n, seed, metric)
    tour = optimise(d, np.random.default_rng(seed).permutation(n), or_opt=True)
    assert not improving_2opt(d, tour)
    assert not improving_oropt(d, tour)


@pytest.mark.parametrize("seed", range(4))
def test_forced_edge_keeps_open_path_ends(seed: int) -> None:
    n = 30
    d = matrix(n, seed, True)
    start, finish = 0, n - 1
    work, _ = _working_matrix(d, start, finish)
    tour = np.concatenate(([start], np.random.default_rng(seed).permutation(np.arange(1, n - 1)), [finish]))
    tour = optimise(work, tour.astype(np.int64), or_opt=True)
    assert tour[0] == start and tour[-1] == finish


@pytest.mark.parametrize("window", [0, 10])
@pytest.mark.parametrize("op", range(4))
def test_mutations_keep_fixed_genes_and_price_the_change(op: int, window: int) -> None:
    n = 40
    d = matrix(n, op, False)
    tour = np.arange(n, dtype=np.int64)
    pos = tour.copy()
    touched = np.empty(12, dtype=np.int64)
    hi = n - 2 if window else n - 1  # an open path's finish stays; a closed tour moves every middle gene
    for _ in range(300):
        before = tour_length(tour, d)
        count, delta = mutate(tour, pos, op, 1, hi, window, touched, np.empty(n, dtype=np.int64), d)
        assert 0 < count <= 12
        assert tour[0] == 0 and (hi == n - 1 or tour[-1] == n - 1)
        assert np.array_equal(np.sort(tour), np.arange(n))
        assert np.array_equal(pos[tour], np.arange(n))
        assert tour_length(tour, d) == pytest.approx(before + delta, abs=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_local_search_returns_what_it_removed(seed: int) -> None:
    n = 60
    d = matrix(n, seed, seed % 2 == 0)
    tour = np.random.default_rng(seed).permutation(n).astype(np.int64)
    pos = np.empty(n, dtype=np.int64)
    pos[tour] = np.arange(n)
    before = tour_length(tour, d)
    gain = local_search(
        tour, pos, d, neighbour_lists(d, 8), np.arange(n, dtype=np.int64), n, np.empty(n, dtype=np.int64),
        np.zeros(n, dtype=np.bool_), 1e-9, True,
    )  # fmt: skip
    assert gain > 0
    assert tour_length(tour, d) == pytest.approx(before - gain, abs=1e-9)
