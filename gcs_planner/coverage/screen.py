"""`plan`'s quick look at the (R, w) trade-off: relocations re-chosen on one fixed visiting order.

A full candidate (sweep.py) is a whole RP + PP + CP plan: on scenario2 ~0.15 s each even with the
legs between fixed points cached, mostly the legs from every relocated point to every other point
and the RP on them. To decide which (R, w) to fly, `plan` screens instead: on the visiting order of
one full plan, each candidate re-runs the CP rounds (Eq. 3.4, the same distance fields) and prices
the legs along that order with the same smoothed grid legs (only those its relocations change are
new). The screened length is what that order would fly, so an upper bound of the candidate's full
plan, which may re-sequence. The operator's rule picks from the screened front; the pick is then
planned in full. `gcs-plan pareto` plans every candidate in full.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.coverage.lens import coverage_loss_pct
from gcs_planner.coverage.sweep import Candidate, with_front
from gcs_planner.grid import Grid
from gcs_planner.path.legs import pair_lengths
from gcs_planner.plan import (
    Plan,
    PlanCache,
    PlanOptions,
    nearest_visits,
    node_points,
    relocate_pass,
    relocation_candidates,
)
from gcs_planner.scene import Scene


def node_order(plan: Plan) -> np.ndarray:
    """The plan's visiting order as matrix nodes (start, checkpoints, finish; see `node_points`)."""
    scene = plan.scene
    finish, first = (0, 1) if scene.finish_is_start else (1, 2)
    return np.concatenate([[0], np.asarray(plan.order) + first, [finish]]).astype(np.int64)


def screen(
    scene: Scene,
    grid: Grid,
    base: Plan,
    options: PlanOptions,
    radii: np.ndarray,
    weights: tuple[float, ...],
    cache: PlanCache,
) -> list[Candidate]:
    """Every (R, w) on `base`'s visiting order; candidates carry no plan."""
    nodes = node_order(base)
    first = 1 if scene.finish_is_start else 2
    relocated = np.asarray(scene.unreachable)
    rows = []
    for r in radii:
        cands = relocation_candidates(scene, grid, float(r), cache)
        for w in weights:
            visit = nearest_visits(scene, cands)
            for _ in range(options.cp_rounds):
                if not relocate_pass(scene, grid, nodes, first, visit, cands, float(w), cache.fields):
                    break
            points = node_points(scene, visit)[0]
            legs = pair_lengths(scene, grid, points[nodes[:-1]], points[nodes[1:]], cache.legs)
            offset = np.hypot(*(visit - scene.points).T)
            loss = np.where(relocated, coverage_loss_pct(scene.radii, offset), 0.0)
            rows.append((float(r), float(w), float(legs.sum()), float(loss.mean()), float(loss.max()), None))
    return with_front(rows)
