"""The fleet split against exhaustive search (every cut set into at most K routes), the moves off
the longest route, and the separation check on crossing timelines."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sortiekit import matrix_time, random_times

from gcs_planner.plan.deconflict import LAYER_M, deconflict, timeline
from gcs_planner.plan.fleet import improve_minmax, split_minmax
from gcs_planner.plan.flight_time import VehicleLimits
from gcs_planner.plan.sorties import sortie_cost


def brute_minmax(tour: list[int], t, k: int) -> tuple[float, float]:
    n = len(tour)
    best = (math.inf, math.inf)
    for cuts_n in range(min(k, n)):
        for cuts in itertools.combinations(range(1, n), cuts_n):
            bounds = [0, *cuts, n]
            costs = [sortie_cost(tour[a:b], t, 0, 0) for a, b in itertools.pairwise(bounds)]
            best = min(best, (max(costs), sum(costs)))
    return best


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 9), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_the_minmax_split_is_the_best_of_every_cut_set(n: int, k: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    t = matrix_time(random_times(rng, n + 1))
    tour = [int(c) for c in rng.permutation(np.arange(1, n + 1))]
    routes = split_minmax(tour, t, k)
    assert [c for r in routes for c in r] == tour and len(routes) <= k
    costs = [sortie_cost(r, t, 0, 0) for r in routes]
    assert (max(costs), sum(costs)) == pytest.approx(brute_minmax(tour, t, k), rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 8), st.integers(2, 3), st.integers(0, 2**31 - 1))
def test_moves_never_lengthen_the_longest_route_nor_lose_a_checkpoint(n: int, k: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    m = random_times(rng, n + 1)
    t = matrix_time(m)
    tour = list(range(1, n + 1))
    routes = split_minmax(tour, t, k)
    near = {c: [d for d in tour if d != c] for c in tour}
    got = improve_minmax(routes, t, near)
    assert sorted(c for r in got for c in r) == tour
    before = max(sortie_cost(r, t, 0, 0) for r in routes)
    assert max(sortie_cost(r, t, 0, 0) for r in got) <= before + 1e-9


def test_two_vehicles_crossing_on_one_layer_are_held_apart() -> None:
    """Two straight out-and-back flights that cross: on one layer the later takeoff is delayed
    until they no longer meet; on two layers they may cross."""
    lim = VehicleLimits("px4")
    a = (np.array([[0.0, 0.0], [0.0, 200.0], [0.0, 0.0]]), np.array([1]))
    b = (np.array([[0.0, 0.0], [-100.0, 100.0], [100.0, 100.0], [0.0, 0.0]]), np.array([1, 2]))
    same = [timeline([a], 30.0, 5.0, 2.0, lim), timeline([b], 30.0, 5.0, 2.0, lim)]
    d = deconflict(same, (30.0, 30.0), gap_s=0.0)
    assert d.ok and max(d.takeoff_at_s) > 0 and d.min_separation_m >= 10.0
    layered = [timeline([a], 30.0, 5.0, 2.0, lim), timeline([b], 30.0 + LAYER_M, 5.0, 2.0, lim)]
    d2 = deconflict(layered, (30.0, 30.0 + LAYER_M), gap_s=15.0)
    assert d2.ok and d2.takeoff_at_s == (0.0, 15.0)
