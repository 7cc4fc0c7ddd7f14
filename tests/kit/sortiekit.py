"""Time matrices for the sortie and fleet splitters' tests."""

from __future__ import annotations

import numpy as np


def matrix_time(m: np.ndarray):
    return lambda a, b: float(m[a, b])


def random_times(rng: np.random.Generator, n_nodes: int) -> np.ndarray:
    """Asymmetric positive times: out legs carry a takeoff, back legs a landing, as the model's do."""
    xy = rng.uniform(0, 1000, size=(n_nodes, 2))
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) / 5.0 + rng.uniform(3, 6, (n_nodes, n_nodes))
    d[0, 1:] += 40.0
    d[1:, 0] += 25.0
    np.fill_diagonal(d, 0.0)
    return d
