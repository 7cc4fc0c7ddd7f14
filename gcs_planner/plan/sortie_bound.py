"""A lower bound on the total time of any set of sorties: what the planned sorties are measured
against without trusting the tool's own tour.

m sorties from home (node 0) back to home are m closed walks; without home they are m paths that
cover every checkpoint once: a spanning forest of m trees on the checkpoints (n - m edges), plus m
legs out of home and m legs back (with a finish, one of them ends there instead). Dropping "each
checkpoint has two edges" leaves a problem solved exactly by a minimum spanning tree less its
m - 1 longest edges and the cheapest legs out and back; Lagrangian penalties on each checkpoint's
degree (Held & Karp's subgradient ascent) lift the bound towards the optimum. Any value the ascent
reaches is a valid bound; the budget of one battery is not used, so it holds for every split into
m sorties. The legs between checkpoints are taken at the shorter of their two directions (out legs
carry the takeoff, back legs the landing, and those are kept apart).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree

EDGE_FLOOR = 1e-9  # scipy's MST reads 0 as "no edge": a zero-time leg becomes this


def sortie_lower_bound(
    t: np.ndarray, sorties: int, to_finish: np.ndarray | None = None, iterations: int = 300
) -> float:
    """A lower bound on the total of `sorties` sorties over the nodes 1..n of the time matrix `t`
    (t[0, i]: out of home to i, t[i, 0]: back from i; seconds). With `to_finish` (from each node
    1..n to the finish) the last sortie ends at the finish instead of home."""
    n = t.shape[0] - 1
    if n == 0:
        return 0.0
    m = min(max(sorties, 1), n)
    between = np.minimum(t[1:, 1:], t[1:, 1:].T)
    out, back = t[0, 1:].astype(float), t[1:, 0].astype(float)
    pi = np.zeros(n)
    best = -np.inf
    step = 0.01 * float(np.mean(out + back))
    for _ in range(iterations):
        value, degree = _relaxed(between, out, back, pi, m, to_finish)
        best = max(best, value)
        g = degree - 2.0
        if not g.any():
            break  # every checkpoint has two edges: the relaxed solution is a set of sorties
        pi += step * g
        step *= 0.98
    return float(best)


def _relaxed(
    between: np.ndarray,
    out: np.ndarray,
    back: np.ndarray,
    pi: np.ndarray,
    m: int,
    to_finish: np.ndarray | None,
) -> tuple[float, np.ndarray]:
    """The relaxation at penalties `pi`: its value and each checkpoint's degree."""
    n = len(pi)
    cost = between + pi[:, None] + pi[None, :]
    shift = cost.min() - 1.0  # MST is unchanged by a constant; keep every weight positive
    w = np.maximum(cost - shift, EDGE_FLOOR)
    np.fill_diagonal(w, 0.0)
    tree = minimum_spanning_tree(w).tocoo()
    weights = tree.data + shift
    keep = np.argsort(weights)[: n - m]  # drop the m - 1 longest: a forest of m trees
    degree = np.zeros(n)
    np.add.at(degree, tree.row[keep], 1.0)
    np.add.at(degree, tree.col[keep], 1.0)
    total = float(weights[keep].sum())
    ends = [(out, m), (back, m)] if to_finish is None else [(out, m), (back, m - 1), (to_finish, 1)]
    for legs, count in ends:
        pick = np.argsort(legs + pi)[:count]
        total += float((legs + pi)[pick].sum())
        np.add.at(degree, pick, 1.0)
    return total - 2.0 * float(pi.sum()), degree
