"""Which checkpoints can be flown from the start: enclosure found by `validate`, before planning.

A checkpoint (or the finish) in a pocket walled off by obstacles or the boundary has no route: an
error. A checkpoint under an obstacle needs a reachable free point within twice its coverage radius
(the Coverage Planner's limit, beyond which no photo covers any of its target); one without is
*uncoverable*: `plan` flies the others and reports it (an operator with 300 trees to photograph
wants the other 299), `--strict` makes it an error. Both are judged on the exact free space the
visibility planner flies (path/free_space.py) with the Coverage Planner's own free-point search, so
`validate` and `plan` agree. Shapely only: no grid, numba or scipy.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gcs_planner.coverage.free_points import FreePoints, widest_search_m
from gcs_planner.errors import FieldError, PlanningError
from gcs_planner.field.geojson import Checkpoint
from gcs_planner.field.scene import Scene
from gcs_planner.path.free_space import FreeSpace


def _free(scene: Scene) -> FreeSpace:
    return FreeSpace.from_scene(scene, pad_m=widest_search_m(scene))


def reachability_problems(scene: Scene) -> list[str]:
    """One line per checkpoint or finish walled off from the start, naming its feature (empty: all
    reachable). Checkpoints under an obstacle are judged by `uncoverable` instead."""
    free = _free(scene)
    fld = scene.field
    problems: list[str] = []
    if fld.finish is not None and not scene.finish_is_start and not free.reachable(scene.finish[None])[0]:
        problems.append(f"feature {fld.finish.feature} ({fld.finish.name!r}): finish is {ENCLOSED}")
    under = np.asarray(scene.unreachable)
    home = free.reachable(scene.points) if len(scene.points) else np.zeros(0, dtype=bool)
    for i, cp in enumerate(fld.checkpoints):
        if not under[i] and not home[i]:
            problems.append(f"feature {cp.feature} ({cp.name!r}): checkpoint is {ENCLOSED}")
    return problems


def uncoverable(scene: Scene) -> list[int]:
    """Checkpoints under an obstacle with no free point reachable from the start within twice their
    coverage radius (the Coverage Planner's limit: beyond it no photo covers any of the target).
    `plan` flies the others and reports these; `--strict` makes them an error."""
    under = np.flatnonzero(scene.unreachable)
    if not len(under):
        return []
    points = FreePoints(scene, _free(scene))
    out = []
    for i in map(int, under):
        limit = 2.0 * float(scene.radii[i])
        try:  # the Coverage Planner's own search, at its widest
            points.candidates(i, limit, limit)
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


def coverable_scene(scene: Scene, strict: bool) -> tuple[Scene, tuple[Checkpoint, ...], list[str]]:
    """The scene without its uncoverable checkpoints, those checkpoints, and the warning for each;
    with `strict` they are an error instead."""
    drop = uncoverable(scene)
    if not drop:
        return scene, (), []
    if strict:
        raise FieldError([uncoverable_line(scene, i, strict=True) for i in drop])
    lines = [uncoverable_line(scene, i) for i in drop]
    if len(drop) == len(scene.points):
        raise FieldError([*lines, "no checkpoint of the field can be covered: nothing to fly"])
    keep = np.setdiff1d(np.arange(len(scene.points)), drop)
    fld = scene.field
    reduced = replace(
        scene,
        points=scene.points[keep],
        names=tuple(scene.names[i] for i in keep),
        radii=scene.radii[keep],
        field=replace(fld, checkpoints=tuple(fld.checkpoints[i] for i in keep)),
    )
    return reduced, tuple(fld.checkpoints[i] for i in drop), lines


ENCLOSED = "enclosed by obstacles or the boundary: no path from the start"
