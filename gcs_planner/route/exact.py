"""Exact answer by enumeration for a handful of middle genes: cheaper and surer than any search there."""

from __future__ import annotations

import itertools

import numpy as np


def brute_force(dist: np.ndarray, start: int, finish: int) -> np.ndarray:
    """Best order (start ... finish) over every permutation of the middle; ties go to the first found."""
    n = dist.shape[0]
    middle = [i for i in range(n) if i != start and i != finish]
    if start != finish and n == 1:
        return np.array([start, finish], dtype=np.int64)
    if not middle:
        return np.array([start, finish], dtype=np.int64)
    perms = np.array(list(itertools.permutations(middle)), dtype=np.int64)
    total = dist[start, perms[:, 0]] + dist[perms[:, -1], finish]
    for i in range(perms.shape[1] - 1):
        total = total + dist[perms[:, i], perms[:, i + 1]]
    best = perms[int(np.argmin(total))]
    return np.concatenate(([start], best, [finish])).astype(np.int64)
