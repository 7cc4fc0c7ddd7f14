"""Which checkpoints can be flown from the start: enclosure found by `validate`, before planning.

A checkpoint (or the finish) in a pocket walled off by obstacles or the boundary has no route: an
error. A checkpoint under an obstacle needs a reachable free point within twice its coverage radius
(the Coverage Planner's limit, beyond which no photo covers any of its target); one without is
*uncoverable*: `plan` flies the others and reports it (an operator with 300 trees to photograph
wants the other 299), `--strict` makes it an error. `validate` finds both here on the same grid
moves the leg searches use (path/exact_moves.py) and the same free cells the Coverage Planner
relocates to, so it and `plan` agree.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.coverage.candidates import candidates, reachable_mask
from gcs_planner.errors import PlanningError
from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene
from gcs_planner.path.legs import connect, prepared


def reachability_problems(scene: Scene, grid: Grid) -> list[str]:
    """One line per checkpoint or finish walled off from the start, naming its feature (empty: all
    reachable). Checkpoints under an obstacle are judged by `uncoverable` instead."""
    prep = prepared(scene, grid)
    cols = grid.shape[1]

    def labels(xy: np.ndarray) -> set[int]:
        cells, _ = connect(grid, prep.clear, xy, prep.usable)
        return set(prep.labels[prep.pg.index(cells // cols, cells % cols)].tolist())

    home = labels(scene.start)

    def cut_off(xy: np.ndarray) -> bool:
        """No grid path from the start, and no straight leg either (a point off the grid's reach)."""
        if labels(xy) & home:
            return False
        return not bool(prep.clear.segments_clear(scene.start[None], np.asarray(xy)[None])[0])

    fld = scene.field
    problems: list[str] = []
    if fld.finish is not None and not scene.finish_is_start and cut_off(scene.finish):
        problems.append(f"feature {fld.finish.feature} ({fld.finish.name!r}): finish is {ENCLOSED}")
    under = np.asarray(scene.unreachable)
    for i, cp in enumerate(fld.checkpoints):
        if not under[i] and cut_off(scene.points[i]):
            problems.append(f"feature {cp.feature} ({cp.name!r}): checkpoint is {ENCLOSED}")
    return problems


def uncoverable(scene: Scene, grid: Grid) -> list[int]:
    """Checkpoints under an obstacle with no free point reachable from the start within twice their
    coverage radius (the Coverage Planner's limit: beyond it no photo covers any of the target).
    `plan` flies the others and reports these; `--strict` makes them an error."""
    under = np.flatnonzero(scene.unreachable)
    if not len(under):
        return []
    reach = reachable_mask(grid, scene.start)
    out = []
    for i in map(int, under):
        limit = 2.0 * float(scene.radii[i])
        try:  # the Coverage Planner's own search, at its widest
            candidates(grid, reach, scene.points[i], limit, limit, scene.names[i])
        except PlanningError:
            out.append(i)
    return out


def uncoverable_line(scene: Scene, i: int, strict: bool = False) -> str:
    """What validate, plan, export, upload and pareto say about an uncoverable checkpoint."""
    cp = scene.field.checkpoints[i]
    limit = 2.0 * float(scene.radii[i])
    outcome = "(--strict)" if strict else "it is not flown (uncoverable)"
    return (
        f"feature {cp.feature} ({cp.name!r}): checkpoint is under an obstacle with no reachable free point "
        f"within {limit:g} m, so no photo can cover any of its target circle; {outcome}: move it, "
        "shrink the obstacle or lower --safety-margin-m"
    )


ENCLOSED = "enclosed by obstacles or the boundary: no path from the start"
