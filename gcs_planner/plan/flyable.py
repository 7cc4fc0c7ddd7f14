"""The planned path as the autopilots fly it best: short fly-through legs merged away.

The planners return shortest paths, which hug round obstacles corner by corner; ArduCopter crawls
through such metre legs (path/coarsen.py). The merge keeps every visit in place and every leg
exactly clear, so the plan stays what the safety check re-checks.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gcs_planner.path.clearance import Clearance
from gcs_planner.path.coarsen import coarsen
from gcs_planner.plan.planner import Plan


def flyable(plan: Plan) -> Plan:
    """`plan` with its path coarsened; lengths and the visit indices follow the new path."""
    if len(plan.path) < 4:
        return plan
    keep = np.zeros(len(plan.path), dtype=bool)
    keep[[0, -1]] = True
    keep[plan.visit_vertex] = True
    path, kept = coarsen(plan.path, keep, Clearance.from_scene(plan.scene))
    if len(path) == len(plan.path):
        return plan
    old_index = np.flatnonzero(keep)  # kept vertices keep their order
    new_index = np.flatnonzero(kept)
    where = dict(zip(old_index.tolist(), new_index.tolist(), strict=True))
    vertex = np.array([where[int(v)] for v in plan.visit_vertex], dtype=np.int64)
    length = float(np.hypot(*np.diff(path, axis=0).T).sum())
    return dataclasses.replace(plan, path=path, visit_vertex=vertex, length_m=length)
