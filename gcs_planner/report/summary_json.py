"""summary.json: the figures of a plan, as plain data."""

from __future__ import annotations

from typing import Any

import numpy as np

from gcs_planner.plan.planner import Plan
from gcs_planner.plan.safety import SafetyReport


def plan_summary(
    plan: Plan, safety: SafetyReport, waypoints: int, extra: dict[str, Any] | None = None
) -> dict:
    """What `plan` writes to summary.json (lengths in m, losses in %)."""
    relocated = [
        {
            "name": plan.scene.names[i],
            "offset_m": round(float(plan.offset_m[i]), 3),
            "coverage_loss_pct": round(float(plan.coverage_loss_pct[i]), 3),
            "widened": bool(plan.widened[i]),
        }
        for i in np.flatnonzero(plan.relocated)
    ]
    out = {
        "path_length_m": round(plan.length_m, 3),
        "paper_mode_length_m": None
        if plan.paper_mode_length_m is None
        else round(plan.paper_mode_length_m, 3),
        "straight_line_tour_m": round(plan.straight_line_tour_m, 3),
        "coverage_loss_pct": round(plan.mean_coverage_loss_pct, 4),
        "worst_coverage_loss_pct": round(plan.worst_coverage_loss_pct, 4),
        "checkpoints": len(plan.scene.points),
        "relocated": len(relocated),
        "relocations": relocated,
        "waypoints": waypoints,
        "path_vertices": len(plan.path),
        "visiting_order": [plan.scene.names[i] for i in plan.order],
        "planning_time_s": round(plan.planning_time_s, 3),
        "cell_m": None if plan.grid is None else plan.grid.cell_m,
        "grid": None if plan.grid is None else list(plan.grid.shape[::-1]),
        "search_radius_m": plan.search_radius_m,
        "d_weight": plan.d_weight,
        "cp_rounds": plan.cp_rounds_used,
        "seed": plan.seed,
        "min_clearance_m": None
        if not np.isfinite(safety.min_clearance_m)
        else round(safety.min_clearance_m, 3),
        "safety_margin_m": plan.scene.mission.safety_margin_m,
    }
    if extra:
        out.update(extra)
    return out
