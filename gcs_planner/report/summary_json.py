"""summary.json: the figures of a plan, as plain data."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gcs_planner.mission.fleet import FleetMissions
from gcs_planner.mission.flight_profile import flight_profile
from gcs_planner.mission.items import Mission
from gcs_planner.mission.sorties import SortieMissions
from gcs_planner.plan.flight_time import VehicleLimits, estimate
from gcs_planner.plan.planner import Plan
from gcs_planner.plan.safety import SafetyReport


def plan_summary(
    plan: Plan,
    safety: SafetyReport,
    waypoints: int,
    extra: dict[str, Any] | None = None,
    uncoverable: tuple[str, ...] = (),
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
        "uncoverable": list(uncoverable),  # not flown: no photo can cover any of their target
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


def flight_time_entry(mission: Mission) -> dict[str, Any]:
    """summary.json's `flight_time`: the flight-time model on the dialect's default parameters
    (`upload` reads the vehicle's own and records that estimate in upload.json)."""
    limits = VehicleLimits(mission.dialect)
    ft = estimate(flight_profile(mission, limits), limits)
    return {
        "autopilot": mission.dialect,
        "airborne_s": round(ft.airborne_s, 1) if math.isfinite(ft.airborne_s) else None,
        "arm_to_disarm_s": round(ft.total_s, 1) if math.isfinite(ft.total_s) else None,
        "phases_s": {k: (round(v, 1) if math.isfinite(v) else None) for k, v in ft.phases.items()},
        "parameters": "defaults of the dialect (the vehicle's own are read at upload)",
    }


def sorties_entry(sm: SortieMissions) -> dict[str, Any]:
    """summary.json's sortie figures: the budget, and each sortie's checkpoints, path and time."""
    return {
        "endurance_s": sm.endurance_s,
        "reserve_pct": sm.reserve_pct,
        "usable_s": round(sm.budget_s, 1),
        "whole_mission_s": round(sm.whole_s, 1),
        "sorties": [
            {
                "sortie": k,
                "checkpoints": [v.name for v in sorted(r.visits, key=lambda v: v.order)],
                "path_length_m": round(length, 3),
                "flight_time_s": round(secs, 1),
            }
            for k, (r, length, secs) in enumerate(zip(sm.routes, sm.lengths_m, sm.times_s, strict=True), 1)
        ],
        "total_flight_time_s": round(sum(sm.times_s), 1),
        "flight_time_model": "arm to disarm, the dialect's default parameters",
    }


def fleet_entry(fm: FleetMissions) -> dict[str, Any]:
    """summary.json's fleet figures: each vehicle's checkpoints, path and time, the makespan and
    how the vehicles are kept apart."""
    vehicles = []
    for v, (routes, lengths, secs) in enumerate(zip(fm.routes, fm.lengths_m, fm.times_s, strict=True), 1):
        names = [[x.name for x in sorted(r.visits, key=lambda x: x.order)] for r in routes]
        entry: dict[str, Any] = {
            "vehicle": v,
            "checkpoints": [n for ns in names for n in ns],
            "path_length_m": round(sum(lengths), 3),
            "flight_time_s": round(sum(secs), 1),
            "altitude_m": fm.deconfliction.altitudes_m[v - 1],
            "takeoff_at_s": round(fm.deconfliction.takeoff_at_s[v - 1], 1),
        }
        if fm.endurance_s is not None:
            entry["sorties"] = [
                {
                    "sortie": k,
                    "checkpoints": ns,
                    "path_length_m": round(length, 3),
                    "flight_time_s": round(t, 1),
                }
                for k, (ns, length, t) in enumerate(zip(names, lengths, secs, strict=True), 1)
            ]
        vehicles.append(entry)
    return {
        "vehicles": vehicles,
        "makespan_s": round(fm.makespan_s, 1),
        "deconfliction": fm.deconfliction.as_dict(),
        **(
            {"endurance_s": fm.endurance_s, "reserve_pct": fm.reserve_pct}
            if fm.endurance_s is not None
            else {}
        ),
    }
