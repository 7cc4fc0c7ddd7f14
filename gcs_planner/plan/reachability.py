"""Which checkpoints can be flown from the start: enclosure found by `validate`, before planning.

A checkpoint (or the finish) in a pocket walled off by obstacles or the boundary has no route, and
a checkpoint under an obstacle needs a reachable free point within twice its coverage radius (the
Coverage Planner's limit, beyond which no photo covers any of its target). `plan` finds both while
it builds the matrix; `validate` checks them here on the exact free space the visibility planner
flies (path/free_space.py) and the Coverage Planner's own free-point search, so the two agree.
Shapely only: no grid, numba or scipy.
"""

from __future__ import annotations

import numpy as np

from gcs_planner.coverage.free_points import FreePoints, widest_search_m
from gcs_planner.errors import PlanningError
from gcs_planner.field.scene import Scene
from gcs_planner.path.free_space import FreeSpace


def reachability_problems(scene: Scene) -> list[str]:
    """One line per unreachable checkpoint or finish, naming its feature (empty: all reachable)."""
    free = FreeSpace.from_scene(scene, pad_m=widest_search_m(scene))
    fld = scene.field
    problems: list[str] = []
    if fld.finish is not None and not scene.finish_is_start and not free.reachable(scene.finish[None])[0]:
        problems.append(f"feature {fld.finish.feature} ({fld.finish.name!r}): finish is {ENCLOSED}")
    under = np.asarray(scene.unreachable)
    home = free.reachable(scene.points) if len(scene.points) else np.zeros(0, dtype=bool)
    points = FreePoints(scene, free)
    for i, cp in enumerate(fld.checkpoints):
        who = f"feature {cp.feature} ({cp.name!r})"
        if not under[i]:
            if not home[i]:
                problems.append(f"{who}: checkpoint is {ENCLOSED}")
            continue
        limit = 2.0 * float(scene.radii[i])
        try:  # the Coverage Planner's own search, at its widest
            points.candidates(i, limit, limit)
        except PlanningError:
            problems.append(
                f"{who}: checkpoint is under an obstacle with no reachable free point within {limit:g} m, "
                "so no photo can cover any of its target circle; move it, shrink the obstacle or lower "
                "--safety-margin-m"
            )
    return problems


ENCLOSED = "enclosed by obstacles or the boundary: no path from the start"
