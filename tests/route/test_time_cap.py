"""--time-limit-s is a real cap: a huge population stops at the cap even while the first
population is still being built, with the best tour found so far (issue 14: 137 s at 10^6)."""

from __future__ import annotations

import time

import numpy as np

from gcs_planner.route import RouteOptions, solve_route


def test_the_cap_holds_while_the_first_population_is_built() -> None:
    rng = np.random.default_rng(3)
    pts = rng.random((600, 2)) * 1000
    dist = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    solve_route(dist[:30, :30], 0, 0, RouteOptions(time_limit_s=0.5))  # compile outside the clock
    t0 = time.perf_counter()
    # building 10 000 members takes ~10 s of local search here; the cap is a quarter of a second
    route = solve_route(dist, 0, 0, RouteOptions(population=10_000, time_limit_s=0.25))
    elapsed = time.perf_counter() - t0
    assert route.stopped_by == "time" and route.generations == 0
    assert elapsed < 3.0, f"{elapsed:.1f} s for a 0.25 s cap"
    order = np.asarray(route.order)
    assert order[0] == order[-1] == 0 and sorted(order[:-1]) == list(range(600))
    assert route.length == np.sum(dist[order[:-1], order[1:]])
    greedy_bound = 2.5 * np.sqrt(600 * 1000 * 1000)  # far above any local-search tour of 600 points
    assert route.length < greedy_bound


def test_a_seeded_tour_is_kept_when_the_cap_strikes_first() -> None:
    """The caller's tour (the paper's order in `plan`) joins the population last: a cap that
    strikes before it is built still returns nothing longer than it."""
    rng = np.random.default_rng(4)
    pts = rng.random((400, 2)) * 1000
    dist = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    good = solve_route(dist, 0, 0, RouteOptions(time_limit_s=3.0))  # better than any single member
    capped = solve_route(dist, 0, 0, RouteOptions(population=10_000, time_limit_s=0.1))
    assert capped.generations == 0 and capped.length > good.length  # what the cap alone gives
    route = solve_route(dist, 0, 0, RouteOptions(population=10_000, time_limit_s=0.1), initial=good.order)
    assert route.generations == 0 and route.length <= good.length + 1e-6


def test_compiling_the_kernel_does_not_count_against_the_cap(monkeypatch) -> None:
    """On a cold numba cache the GA kernel takes seconds to compile; that must not eat the cap (it
    did: the first route after an install stopped after 0 generations, 4.5 % longer on 300 points).
    The compile step is made slower than the whole cap here: the search still runs to its stall."""
    from gcs_planner.route import ga

    rng = np.random.default_rng(5)
    pts = rng.random((40, 2)) * 1000
    dist = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    warm = solve_route(dist, 0, 0, RouteOptions(time_limit_s=30.0))
    real = ga._compiled

    def slow(kernel, args) -> None:
        time.sleep(2.0)
        real(kernel, args)

    monkeypatch.setattr(ga, "_compiled", slow)
    route = solve_route(dist, 0, 0, RouteOptions(time_limit_s=1.5, exact_max_middle=0))
    assert route.stopped_by == "stall", route.stopped_by
    assert route.length == warm.length and list(route.order) == list(warm.order)
