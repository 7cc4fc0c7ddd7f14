"""Route planner: exactness on small instances, validity, determinism, degenerate and bad inputs."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.errors import OptionError
from gcs_planner.route import Route, RouteOptions, paper_ga, solve_route

GA_ONLY = RouteOptions(exact_max_middle=0)


def euclid(n: int, seed: int) -> np.ndarray:
    p = np.random.default_rng(seed).random((n, 2)) * 1000.0
    return np.sqrt(((p[:, None] - p[None]) ** 2).sum(-1))


def non_metric(n: int, seed: int) -> np.ndarray:
    a = np.random.default_rng(seed).random((n, n)) * 100.0
    d = a + a.T
    np.fill_diagonal(d, 0.0)
    return d


def brute(d: np.ndarray, start: int, finish: int) -> float:
    middle = [i for i in range(len(d)) if i not in (start, finish)]
    best = np.inf
    for perm in itertools.permutations(middle):
        order = (start, *perm, finish)
        best = min(best, sum(d[order[i], order[i + 1]] for i in range(len(order) - 1)))
    return float(best)


def held_karp(d: np.ndarray, start: int, finish: int) -> float:
    middle = [i for i in range(len(d)) if i not in (start, finish)]
    k = len(middle)
    cost = {(1 << j, j): d[start, middle[j]] for j in range(k)}
    for mask in range(1, 1 << k):
        for j in range(k):
            if not mask & (1 << j) or (mask, j) not in cost:
                continue
            base = cost[(mask, j)]
            for t in range(k):
                if mask & (1 << t):
                    continue
                key = (mask | (1 << t), t)
                value = base + d[middle[j], middle[t]]
                if value < cost.get(key, np.inf):
                    cost[key] = value
    full = (1 << k) - 1
    return float(min(cost[(full, j)] + d[middle[j], finish] for j in range(k)))


def check_route(r: Route, d: np.ndarray, start: int, finish: int) -> None:
    n = len(d)
    order = r.order
    assert order.dtype == np.int64
    assert order[0] == start and order[-1] == finish
    inner = order[1:-1].tolist()
    expected = sorted(set(range(n)) - {start, finish})
    assert sorted(inner) == expected
    assert len(order) == (n + 1 if start == finish else n)
    assert r.length == pytest.approx(float(sum(d[order[i], order[i + 1]] for i in range(len(order) - 1))))


@pytest.mark.parametrize("n", range(3, 10))
@pytest.mark.parametrize("maker", [euclid, non_metric])
@pytest.mark.parametrize("options", [RouteOptions(), GA_ONLY], ids=["default", "ga_only"])
def test_small_instances_are_optimal(n: int, maker, options: RouteOptions) -> None:
    for seed in range(2):
        d = maker(n, seed + 10 * n)
        for start, finish in [(0, 0), (0, n - 1), (n - 1, 1)]:
            r = solve_route(d, start, finish, options)
            check_route(r, d, start, finish)
            assert r.length == pytest.approx(brute(d, start, finish), rel=1e-9)


@pytest.mark.parametrize("n", [10, 11, 12])
@pytest.mark.parametrize("maker", [euclid, non_metric])
def test_ga_matches_held_karp(n: int, maker) -> None:
    d = maker(n, 100 + n)
    for start, finish in [(0, 0), (2, 5)]:
        r = solve_route(d, start, finish, GA_ONLY)
        check_route(r, d, start, finish)
        assert r.length == pytest.approx(held_karp(d, start, finish), rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 40),
    seed=st.integers(0, 10_000),
    metric=st.booleans(),
    data=st.data(),
)
def test_result_is_a_valid_route(n: int, seed: int, metric: bool, data) -> None:
    d = euclid(n, seed) if metric else non_metric(n, seed)
    start = data.draw(st.integers(0, n - 1))
    finish = data.draw(st.integers(0, n - 1))
    r = solve_route(
        d, start, finish, RouteOptions(seed=seed, exact_max_middle=data.draw(st.sampled_from([0, 8])))
    )
    check_route(r, d, start, finish)


def test_same_seed_same_route() -> None:
    d = euclid(120, 3)
    for finish in (0, 77):
        a = solve_route(d, 0, finish, RouteOptions(seed=5))
        b = solve_route(d, 0, finish, RouteOptions(seed=5))
        assert np.array_equal(a.order, b.order) and a.length == b.length
        assert a.stopped_by == "stall"


def test_result_does_not_depend_on_chunking(monkeypatch: pytest.MonkeyPatch) -> None:
    """The driver runs generations in timed chunks; chunk sizes (wall-clock driven) must not matter."""
    from gcs_planner.route import ga

    d = euclid(90, 6)
    runs = []
    for chunk_seconds in (1e-9, 10.0):
        monkeypatch.setattr(ga, "CHUNK_SECONDS", chunk_seconds)
        runs.append(solve_route(d, 0, 45, RouteOptions(seed=2, stall_generations=150)))
    assert np.array_equal(runs[0].order, runs[1].order)
    assert runs[0].generations == runs[1].generations


def test_paper_ga_baseline_is_valid_and_worse_or_equal() -> None:
    d = euclid(40, 4)
    base = paper_ga(d, 0, 39, RouteOptions(population=40, group_size=4, stall_generations=200))
    check_route(base, d, 0, 39)
    assert solve_route(d, 0, 39).length <= base.length + 1e-9


@pytest.mark.parametrize(
    "points",
    [
        np.zeros((1, 2)),
        np.array([[0.0, 0.0], [3.0, 4.0]]),
        np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 0.0]]),
        np.repeat(np.array([[1.0, 2.0], [5.0, 5.0]]), 12, axis=0),
        np.column_stack([np.arange(25.0)[::-1] * 7.0, np.zeros(25)]),
        np.zeros((20, 2)),
    ],
    ids=["n1", "n2", "n3", "duplicates", "line", "zeros"],
)
@pytest.mark.parametrize("exact_max_middle", [0, 8])
def test_degenerate_inputs(points: np.ndarray, exact_max_middle: int) -> None:
    d = np.sqrt(((points[:, None] - points[None]) ** 2).sum(-1))
    n = len(d)
    opts = RouteOptions(exact_max_middle=exact_max_middle)
    for start, finish in {(0, 0), (0, n - 1), (n - 1, 0)}:
        r = solve_route(d, start, finish, opts)
        check_route(r, d, start, finish)
    if n == 25:  # a line: the closed optimum is twice its span, the open end-to-end path its span
        assert solve_route(d, 0, 0, opts).length == pytest.approx(2 * 24 * 7.0)
        assert solve_route(d, 0, n - 1, opts).length == pytest.approx(24 * 7.0)
    if n == 20:
        assert solve_route(d, 0, 0, opts).length == 0.0


def test_single_point_route() -> None:
    r = solve_route(np.zeros((1, 1)), 0, 0)
    assert r.order.tolist() == [0, 0] and r.length == 0.0


@pytest.mark.parametrize(
    ("dist", "start", "finish", "words"),
    [
        (np.zeros((3, 4)), 0, 0, "square"),
        (np.zeros(5), 0, 0, "2-D"),
        (np.zeros((0, 0)), 0, 0, "empty"),
        (-np.ones((3, 3)), 0, 0, "negative"),
        (np.full((3, 3), np.nan), 0, 0, "NaN"),
        (np.full((3, 3), np.inf), 0, 0, "infinite"),
        (np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 3.0], [2.0, 3.5, 0.0]]), 0, 0, "symmetric"),
        (np.zeros((3, 3)), 3, 0, "start index 3"),
        (np.zeros((3, 3)), 0, -1, "finish index -1"),
        (np.zeros((3, 3)), 0.5, 0, "integer"),
        ([["a", "b"], ["c", "d"]], 0, 0, "numeric"),
    ],
)
def test_bad_matrix_raises_option_error(dist, start, finish, words: str) -> None:
    with pytest.raises(OptionError, match=words) as info:
        solve_route(dist, start, finish)
    assert "\n" not in str(info.value)


def test_tiny_asymmetry_is_tolerated() -> None:
    d = euclid(12, 1)
    d[2, 3] *= 1 + 1e-12
    check_route(solve_route(d, 0, 0), d, 0, 0)


def test_bad_options_raise_option_error() -> None:
    with pytest.raises(OptionError, match="population"):
        RouteOptions(population=7, group_size=5)
    with pytest.raises(OptionError, match="time_limit_s"):
        RouteOptions(time_limit_s=0)


def test_time_limit_is_a_safety_cap() -> None:
    r = solve_route(euclid(300, 2), 0, 0, RouteOptions(time_limit_s=0.05, stall_generations=10**9))
    assert r.stopped_by == "time"
    check_route(r, euclid(300, 2), 0, 0)


def test_open_path_as_good_as_closed_reference() -> None:
    """Open path = closed tour with a zero-cost dummy node tied to start and finish (benchmark reference)."""
    d = euclid(60, 8)
    start, finish = 3, 40
    big = 10 * d.max()
    e = np.full((61, 61), big)
    e[:60, :60] = d
    e[60, 60] = 0
    e[60, [start, finish]] = e[[start, finish], 60] = 0
    closed = solve_route(e, 60, 60).length
    assert solve_route(d, start, finish).length <= closed + 1e-6


TSPLIB = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "tsplib"


@pytest.mark.skipif(
    not (TSPLIB / "eil51.tsp").exists(), reason="TSPLIB data dir ../shared/data/tsplib absent"
)
def test_eil51_within_one_percent() -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    from tsplib import euc2d_matrix, read_euc2d, read_tour

    d = euc2d_matrix(read_euc2d(TSPLIB / "eil51.tsp"))
    opt = read_tour(TSPLIB / "eil51.opt.tour")
    optimum = float(d[opt, np.roll(opt, -1)].sum())
    assert optimum == 426
    for seed in range(3):
        assert solve_route(d, 0, 0, RouteOptions(seed=seed)).length <= 1.01 * optimum


@settings(max_examples=20, deadline=None)
@given(st.integers(12, 60), st.integers(0, 10_000), st.booleans(), st.booleans())
def test_seeded_route_is_never_longer_than_its_seed(n: int, seed: int, open_path: bool, metric: bool) -> None:
    """An order found elsewhere joins the population: the result is valid and no longer than it."""
    d = euclid(n, seed) if metric else non_metric(n, seed)
    finish = n - 1 if open_path else 0
    rng = np.random.default_rng(seed)
    middle = rng.permutation([i for i in range(n) if i not in (0, finish)])
    initial = np.array([0, *middle, finish])
    initial_len = float(d[initial[:-1], initial[1:]].sum())
    opts = RouteOptions(seed=seed, stall_generations=5, population=10, restarts=0, exact_max_middle=0)
    r = solve_route(d, 0, finish, opts, initial=initial)
    check_route(r, d, 0, finish)
    assert r.length <= initial_len + 1e-9


def test_a_good_seed_is_kept() -> None:
    """Seeded with the optimum (brute force), a short GA returns it."""
    d = non_metric(9, 4)
    best = brute(d, 0, 8)
    middle = [i for i in range(1, 8)]
    orders = [np.array([0, *p, 8]) for p in itertools.permutations(middle)]
    lens = [float(d[o[:-1], o[1:]].sum()) for o in orders]
    opt = orders[int(np.argmin(lens))]
    r = solve_route(d, 0, 8, RouteOptions(exact_max_middle=0, stall_generations=1, population=5), initial=opt)
    assert r.length == pytest.approx(best)


@pytest.mark.parametrize(
    ("initial", "words"),
    [([0, 1, 2, 3], "over all"), ([1, 0, 2, 3, 4, 1], "run from"), ([0, 1, 1, 3, 4, 0], "exactly once")],
)
def test_bad_seed_is_refused(initial: list[int], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        solve_route(euclid(5, 1), 0, 0, GA_ONLY, initial=np.array(initial))


@pytest.mark.parametrize("seed", range(4))
def test_refine_route_reaches_a_local_optimum_and_keeps_the_ends(seed: int) -> None:
    """The repair after some legs turned out longer: from any order to one no 2-opt move improves."""
    from gcs_planner.route import refine_route

    rng = np.random.default_rng(seed)
    p = rng.uniform(0, 100, (25, 2))
    d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
    finish = 0 if seed % 2 else 24
    middle = [i for i in range(25) if i not in (0, finish)]
    order = np.array([0, *rng.permutation(middle), finish])
    before = d[order[:-1], order[1:]].sum()
    r = refine_route(d, order, 0, finish)
    assert r.order[0] == 0 and r.order[-1] == finish and sorted(set(r.order.tolist())) == list(range(25))
    assert r.length <= before and r.length == pytest.approx(d[r.order[:-1], r.order[1:]].sum())
    t = r.order
    for i in range(len(t) - 3):
        for j in range(i + 2, len(t) - 1):
            assert d[t[i], t[i + 1]] + d[t[j], t[j + 1]] <= d[t[i], t[j]] + d[t[i + 1], t[j + 1]] + 1e-7
