"""The path-length / coverage-loss front: the (R, w) grid swept, non-dominated filtering, the pick.

A Candidate is one (R, w) priced by whoever evaluated it (a full plan in `plan.sweep`, a quick
re-run of the CP rounds on a fixed order in `coverage.screen`); the front and the operator's rule
do not care which.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from gcs_planner.errors import OptionError
from gcs_planner.field.scene import Scene

DEFAULT_WEIGHTS = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 16.0)

P = TypeVar("P")


def non_dominated(costs: np.ndarray) -> np.ndarray:
    """Mask of the rows no other row dominates (all objectives minimised; duplicates all kept)."""
    costs = np.asarray(costs, dtype=float)
    order = np.lexsort(costs.T[::-1])
    keep = np.zeros(len(costs), dtype=bool)
    best_second = np.inf
    # for two objectives: sweep by the first, keep rows that improve the second (ties kept)
    if costs.shape[1] == 2:
        i = 0
        while i < len(order):
            j = i
            while j + 1 < len(order) and np.array_equal(costs[order[j + 1]], costs[order[i]]):
                j += 1
            if costs[order[i], 1] < best_second:
                keep[order[i : j + 1]] = True
                best_second = costs[order[i], 1]
            i = j + 1
        return keep
    for idx in range(len(costs)):
        worse_eq = np.all(costs <= costs[idx], axis=1) & np.any(costs < costs[idx], axis=1)
        keep[idx] = not np.any(worse_eq)
    return keep


def normalised(costs: np.ndarray) -> np.ndarray:
    """Each objective scaled to [0, 1] over the given rows (a constant objective becomes 0)."""
    costs = np.asarray(costs, dtype=float)
    lo, hi = costs.min(axis=0), costs.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (costs - lo) / span


def pick(costs: np.ndarray, rule: str, max_loss_pct: float | None = None, loss_column: int = 1) -> int:
    """Index (into `costs`) of the solution the rule chooses among the feasible non-dominated rows.

    rule: `knee` (farthest from the line through the front's two ends, normalised), `shortest`,
    `min-loss`, or `weight=W` (minimise W * length + (1 - W) * loss, normalised; paper ref. [16]).
    """
    check_rule(rule)
    costs = np.asarray(costs, dtype=float)
    idx = np.arange(len(costs))
    if max_loss_pct is not None:
        idx = idx[costs[:, loss_column] <= max_loss_pct + 1e-9]
        if len(idx) == 0:
            best = costs[:, loss_column].min()
            raise OptionError(
                f"--max-coverage-loss: no solution has a coverage loss of {max_loss_pct:g} % or less "
                f"(the lowest is {best:.1f} %)"
            )
    front = idx[non_dominated(costs[idx])]
    norm = normalised(costs[front])
    if rule == "shortest":
        return int(front[np.lexsort((norm[:, 1], norm[:, 0]))[0]])
    if rule == "min-loss":
        return int(front[np.lexsort((norm[:, 0], norm[:, 1]))[0]])
    if rule.startswith("weight="):
        w = check_rule(rule)
        return int(front[np.argmin(w * norm[:, 0] + (1 - w) * norm[:, 1])])
    if rule == "knee":
        if len(front) <= 2:
            return int(front[np.argmin(norm.sum(axis=1))])
        a = norm[np.argmin(norm[:, 0])]
        b = norm[np.argmin(norm[:, 1])]
        line = b - a
        length = np.hypot(*line)
        if length == 0:
            return int(front[0])
        dist = np.abs(line[0] * (norm[:, 1] - a[1]) - line[1] * (norm[:, 0] - a[0])) / length
        # the knee bulges toward the utopia point (0, 0): only points below the line count
        below = (line[0] * (norm[:, 1] - a[1]) - line[1] * (norm[:, 0] - a[0])) * np.sign(
            line[0] * (0 - a[1]) - line[1] * (0 - a[0])
        ) > 0
        if not np.any(below):
            return int(front[np.argmin(norm.sum(axis=1))])
        return int(front[np.flatnonzero(below)[np.argmax(dist[below])]])
    raise AssertionError(f"unreachable: rule {rule!r} passed check_rule")


RULES = ("knee", "shortest", "min-loss")


def check_rule(rule: str) -> float:
    """Raise OptionError unless `rule` is knee, shortest, min-loss or weight=W (W in [0, 1]); the
    weight of a weight= rule (0 otherwise). Checked before planning, so a typo costs no time."""
    if rule in RULES:
        return 0.0
    if rule.startswith("weight="):
        try:
            w = float(rule.split("=", 1)[1])
        except ValueError:
            raise OptionError(f"--pick: {rule!r}: the weight must be a number in [0, 1]") from None
        if not 0.0 <= w <= 1.0:
            raise OptionError(f"--pick: {rule!r}: the weight must be in [0, 1]")
        return w
    raise OptionError(f"--pick: unknown rule {rule!r} (use knee, shortest, min-loss or weight=W)")


@dataclass(frozen=True, eq=False)
class Candidate(Generic[P]):
    radius_m: float
    d_weight: float
    path_length_m: float
    coverage_loss_pct: float
    worst_coverage_loss_pct: float
    dominated: bool
    plan: P | None  # the evaluator's result, kept for the non-dominated candidates only


def default_radii(scene: Scene, r_max_m: float | None, steps: int) -> np.ndarray:
    """0 .. R_max in `steps` values; R_max defaults to the search radius plus the coverage radius."""
    r_max = (
        r_max_m if r_max_m is not None else scene.mission.search_radius_m + float(scene.radii.max(initial=0))
    )
    return np.linspace(0.0, r_max, steps)


def with_front(rows: list[tuple]) -> list[Candidate]:
    """Candidates from (R, w, length, mean CL, worst CL, plan) rows, the non-dominated marked; only
    their plans are kept."""
    costs = np.array([[r[2], r[3]] for r in rows]) if rows else np.zeros((0, 2))
    front = non_dominated(costs) if len(costs) else np.zeros(0, dtype=bool)
    return [
        Candidate(
            radius_m=r[0],
            d_weight=r[1],
            path_length_m=r[2],
            coverage_loss_pct=r[3],
            worst_coverage_loss_pct=r[4],
            dominated=not bool(f),
            plan=r[5] if f else None,
        )
        for r, f in zip(rows, front, strict=True)
    ]


def choose(cands: list[Candidate], rule: str, max_loss_pct: float | None = None) -> int:
    """Index of the operator's pick among the candidates (see `pareto.pick`)."""
    costs = np.array([[c.path_length_m, c.coverage_loss_pct] for c in cands])
    return pick(costs, rule, max_loss_pct)
