"""Short fly-through legs around round obstacles are merged away; the path stays exactly clear."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point

from gcs_planner.path.clearance import Clearance
from gcs_planner.path.coarsen import MAX_GROWTH_M, MIN_LEG_M, coarsen


def arc_path(r: float, n: int, push: float = 0.03) -> tuple[np.ndarray, object]:
    """A path from (-3r, r) over the top of a round obstacle (an n-gon of radius r at the origin)
    to (3r, r), hugging its corners pushed `push` outside, as a visibility path does."""
    obstacle = Point(0, 0).buffer(r, quad_segs=max(1, n // 4))
    ring = np.asarray(obstacle.exterior.coords)[:-1]
    top = ring[ring[:, 1] > r * 0.5]
    top = top[np.argsort(-top[:, 0])][::-1]
    corners = top * (1 + push / r)
    path = np.vstack([[-3 * r, r * 0.9], corners, [3 * r, r * 0.9]])
    return path, obstacle


def legs(p: np.ndarray) -> np.ndarray:
    return np.hypot(*np.diff(p, axis=0).T)


def test_an_arc_of_metre_legs_becomes_a_few_long_ones():
    path, obstacle = arc_path(8.0, 32)
    assert (legs(path)[1:-1] < MIN_LEG_M).sum() >= 5
    clear = Clearance.build(obstacle, None)
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, -1]] = True
    out, kept = coarsen(path, keep, clear)
    assert (legs(out)[1:-1] < MIN_LEG_M).sum() < (legs(path)[1:-1] < MIN_LEG_M).sum()
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert kept[0] and kept[-1] and kept.sum() == 2
    line = LineString(out)
    assert not line.crosses(obstacle) and line.distance(obstacle) >= 0.0 and not line.within(obstacle)
    assert line.intersection(obstacle.buffer(-1e-6)).is_empty
    growth = line.length - LineString(path).length
    assert 0 <= growth <= MAX_GROWTH_M * (len(path) - len(out))


def test_visits_never_move():
    path, obstacle = arc_path(8.0, 32)
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, 5, 6, -1]] = True  # two corners are checkpoints
    out, kept = coarsen(path, keep, Clearance.build(obstacle, None))
    assert kept.sum() == 4
    np.testing.assert_array_equal(out[kept], path[keep])


def test_a_merge_that_would_cut_a_neighbour_is_refused():
    path, obstacle = arc_path(8.0, 32)
    # a second obstacle just above the arc: every outer meeting point would enter it
    lid = LineString([(-9, 9.0), (9, 9.0)]).buffer(0.4)
    clear = Clearance.build(obstacle.union(lid), None)
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, -1]] = True
    out, _ = coarsen(path, keep, clear)
    assert LineString(out).distance(lid) > 0


@settings(max_examples=40, deadline=None)
@given(st.floats(3.0, 30.0), st.sampled_from([16, 24, 32, 64]), st.floats(0.01, 0.1))
def test_random_arcs_stay_clear_and_barely_longer(r, n, push):
    path, obstacle = arc_path(r, n, push)
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, -1]] = True
    out, _ = coarsen(path, keep, Clearance.build(obstacle, None))
    line = LineString(out)
    assert line.intersection(obstacle.buffer(-1e-6)).is_empty
    assert line.length >= LineString(path).length - 1e-9
    assert line.length - LineString(path).length <= MAX_GROWTH_M * max(1, len(path) - len(out))
    short = [d for d in legs(out)[1:-1] if d < MIN_LEG_M]
    assert len(short) <= math.ceil(len(legs(path)) / 2)
