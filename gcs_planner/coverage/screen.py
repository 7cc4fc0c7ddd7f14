"""`plan`'s quick look at the (R, w) trade-off: relocations re-chosen on one fixed visiting order.

A full candidate (sweep.py) is a whole RP + PP + CP plan: on scenario2 ~0.15 s each even with the
legs between fixed points cached, mostly the legs from every relocated point to every other point
and the RP on them. To decide which (R, w) to fly, `plan` screens instead: on the visiting order of
one full plan, each candidate re-runs the CP rounds (Eq. 3.4, the same metric) and prices the legs
along that order with the same legs the Path Planner flies (only those its relocations change are
new). The screened length is what that order would fly, so an upper bound of the candidate's full
plan, which may re-sequence. The operator's rule picks from the screened front; the pick is then
planned in full. `gcs-plan pareto` plans every candidate in full.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gcs_planner.coverage.lens import coverage_loss_pct
from gcs_planner.coverage.metric import Metric
from gcs_planner.coverage.pareto import Candidate, with_front
from gcs_planner.coverage.rounds import nearest_visits, relocate_pass, relocation_candidates
from gcs_planner.field.nodes import first_checkpoint, node_points
from gcs_planner.field.scene import Scene


def screen(
    scene: Scene,
    metric: Metric,
    nodes: np.ndarray,
    cp_rounds: int,
    radii: np.ndarray,
    weights: tuple[float, ...],
    leg_lengths: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> list[Candidate]:
    """Every (R, w) on one visiting order (`nodes`, see `field.nodes.tour_nodes`); `leg_lengths(a, b)`
    prices the legs a[k] -> b[k]. Candidates carry no plan."""
    first = first_checkpoint(scene)
    relocated = np.asarray(scene.unreachable)
    rows = []
    for r in radii:
        cands = relocation_candidates(scene, metric, float(r))
        for w in weights:
            visit = nearest_visits(scene, cands)
            for _ in range(cp_rounds):
                if not relocate_pass(scene, metric, nodes, first, visit, cands, float(w)):
                    break
            points = node_points(scene, visit)[0]
            lengths = leg_lengths(points[nodes[:-1]], points[nodes[1:]])
            offset = np.hypot(*(visit - scene.points).T)
            loss = np.where(relocated, coverage_loss_pct(scene.radii, offset), 0.0)
            rows.append(
                (float(r), float(w), float(lengths.sum()), float(loss.mean()), float(loss.max()), None)
            )
    return with_front(rows)
