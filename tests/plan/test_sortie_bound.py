"""The sorties' lower bound against exhaustive search: never above the best set of sorties with
that many sorties (every order of the checkpoints, every way to cut it), equal to it where the
answer is forced, and close to it where the relaxation is known to be tight."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from sortiekit import random_times

from gcs_planner.plan.sortie_bound import sortie_lower_bound


def best_with(m: int, t: np.ndarray, to_finish: np.ndarray | None = None) -> float:
    """The cheapest m sorties from home and back over every checkpoint (the last one ending at the
    finish when `to_finish` is given), by exhaustive search."""
    n = t.shape[0] - 1
    best = math.inf
    for perm in itertools.permutations(range(1, n + 1)):
        for cuts in itertools.combinations(range(1, n), m - 1):
            ends = (0, *cuts, n)
            total = 0.0
            for k, (a, b) in enumerate(itertools.pairwise(ends)):
                s = perm[a:b]
                last = t[s[-1], 0] if to_finish is None or k < m - 1 else to_finish[s[-1] - 1]
                total += t[0, s[0]] + last + sum(t[x, y] for x, y in itertools.pairwise(s))
            best = min(best, total)
    return best


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**31 - 1), st.data())
def test_the_bound_never_exceeds_the_best_sorties(n: int, seed: int, data: st.DataObject) -> None:
    t = random_times(np.random.default_rng(seed), n + 1)
    m = data.draw(st.integers(1, n))
    assert sortie_lower_bound(t, m) <= best_with(m, t) + 1e-6


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**31 - 1), st.data())
def test_with_a_finish_the_bound_never_exceeds_the_best_sorties(
    n: int, seed: int, data: st.DataObject
) -> None:
    rng = np.random.default_rng(seed)
    t = random_times(rng, n + 1)
    to_finish = rng.uniform(5, 300, n)
    m = data.draw(st.integers(1, n))
    assert sortie_lower_bound(t, m, to_finish) <= best_with(m, t, to_finish) + 1e-6


def test_one_checkpoint_per_sortie_is_the_bound_exactly() -> None:
    t = random_times(np.random.default_rng(7), 6)
    assert math.isclose(sortie_lower_bound(t, 5), best_with(5, t), rel_tol=1e-12)


def test_the_bound_is_close_on_random_fields_and_exact_round_a_circle() -> None:
    rng = np.random.default_rng(1)
    ratios = []
    for _ in range(25):
        n = int(rng.integers(3, 8))
        t = random_times(rng, n + 1)
        m = int(rng.integers(1, 3))
        ratios.append(sortie_lower_bound(t, m) / best_with(m, t))
    assert min(ratios) > 0.97, min(ratios)
    k = 12  # home at the centre, checkpoints on a circle of 100 m: out, round, back
    ang = np.arange(k) * 2 * np.pi / k
    xy = np.vstack([[0.0, 0.0], 100 * np.c_[np.cos(ang), np.sin(ang)]])
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    tour = 200 + (k - 1) * 200 * math.sin(math.pi / k)
    assert math.isclose(sortie_lower_bound(d, 1), tour, rel_tol=1e-9)
