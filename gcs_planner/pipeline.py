"""Field file -> checked GeoRoute: the one path every command (plan, export, upload) takes."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from gcs_planner.coverage.sweep import choose, default_radii, sweep
from gcs_planner.field import Field, load_field
from gcs_planner.georoute import GeoRoute
from gcs_planner.georoute_from_plan import to_georoute
from gcs_planner.grid import build_grid
from gcs_planner.plan import Plan, PlanCache, PlanOptions, plan_route
from gcs_planner.safety import SafetyReport, ensure_safe
from gcs_planner.scene import build_scene

PLAN_SWEEP_STEPS = 5  # R values `plan` tries before picking; `pareto` sweeps finer
PLAN_WEIGHTS = (0.0, 1.0, 4.0, 16.0)  # weights on d `plan` tries (`pareto`: DEFAULT_WEIGHTS)


@dataclass(frozen=True, eq=False)
class Planned:
    field: Field
    plan: Plan
    route: GeoRoute
    safety: SafetyReport
    choice: dict[str, Any]  # how the solution was picked from the front (empty: nothing to pick)
    elapsed_s: float


def plan_field(
    path: Path,
    options: PlanOptions,
    fix: bool = False,
    pick: str = "knee",
    max_coverage_loss: float | None = None,
    sweep_weight: bool = True,
    **overrides: float | None,
) -> Planned:
    """Validate, project, rasterise, plan (picking from the CP front), convert back and re-check."""
    t0 = time.perf_counter()
    fld = load_field(path, fix=fix)
    mission = fld.mission.overridden(**overrides)
    scene = build_scene(fld, mission)
    grid = build_grid(scene)
    choice: dict[str, Any] = {}
    cache = PlanCache()
    if scene.unreachable.any():
        radii = default_radii(scene, mission.search_radius_m, PLAN_SWEEP_STEPS)
        weights = PLAN_WEIGHTS if sweep_weight else (options.d_weight,)
        cands = sweep(scene, grid, options, radii, weights, cache=cache)
        k = choose(cands, pick, max_coverage_loss)
        best = cands[k]
        options = replace(options, search_radius_m=best.radius_m, d_weight=best.d_weight)
        choice = {
            "pick": pick,
            "max_coverage_loss_pct": max_coverage_loss,
            "search_radius_m": best.radius_m,
            "d_weight": best.d_weight,
            "candidates": len(cands),
            "non_dominated": sum(not c.dominated for c in cands),
        }
    plan = plan_route(scene, grid, options, cache)
    route = to_georoute(plan)
    safety = ensure_safe(route, fld, mission.safety_margin_m)
    return Planned(
        field=fld, plan=plan, route=route, safety=safety, choice=choice, elapsed_s=time.perf_counter() - t0
    )
