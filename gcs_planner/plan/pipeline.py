"""Field file -> checked GeoRoute: the one path every command (plan, export, upload) takes."""

from __future__ import annotations

import time
from collections.abc import Collection
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.coverage.pareto import Candidate, choose, default_radii
from gcs_planner.coverage.screen import screen
from gcs_planner.errors import FieldError
from gcs_planner.field.geojson import Field, load_field
from gcs_planner.field.grid import Grid, build_grid
from gcs_planner.field.nodes import tour_nodes
from gcs_planner.field.scene import Scene, build_scene
from gcs_planner.plan.flyable import flyable
from gcs_planner.plan.georoute import GeoRoute, to_georoute
from gcs_planner.plan.planner import Plan, PlanCache, PlanOptions, plan_route
from gcs_planner.plan.reachability import coverable_scene
from gcs_planner.plan.safety import SafetyReport, ensure_safe
from gcs_planner.plan.sweep import sweep

PLAN_SWEEP_STEPS = 5  # R values `plan` screens before picking; `pareto` sweeps finer
PLAN_WEIGHTS = (0.0, 1.0, 4.0, 16.0)  # weights on d `plan` screens (`pareto`: DEFAULT_WEIGHTS)


@dataclass(frozen=True, eq=False)
class Planned:
    field: Field
    plan: Plan  # of the coverable checkpoints: plan.scene leaves the uncoverable ones out
    route: GeoRoute
    safety: SafetyReport
    choice: dict[str, Any]  # how the solution was picked from the front (empty: nothing to pick)
    elapsed_s: float
    uncoverable: tuple[str, ...] = ()  # checkpoints no photo can cover: not flown, reported
    warnings: tuple[str, ...] = ()  # what `validate` would warn about this field, in its words
    cache: PlanCache | None = None  # the legs and distance fields planned: sorties reuse them


def plan_field(
    path: Path,
    options: PlanOptions,
    fix: bool = False,
    pick: str = "knee",
    max_coverage_loss: float | None = None,
    sweep_weight: bool = True,
    strict: bool = False,
    only: Collection[str] | None = None,
    start: tuple[float, float, float] | None = None,
    **overrides: float | None,
) -> Planned:
    """Validate, project, rasterise, plan (picking from the CP front), convert back and re-check.
    `only`: plan these checkpoints of the field and no other (a resumed flight); the safety check
    then expects exactly them. `start`: (lat, lon, AMSL m) to fly from instead of the field's
    start (a resumed flight from where the vehicle stands)."""
    t0 = time.perf_counter()
    fld = load_field(path, fix=fix)
    if only is not None:
        fld = _only(fld, only)
    if start is not None:
        fld = replace(fld, start=replace(fld.start, lat=start[0], lon=start[1]), start_amsl_m=start[2])
    mission = fld.mission.overridden(**overrides)
    scene = build_scene(fld, mission)
    grid = planner_grid(scene, options.path_planner)
    scene, dropped, notes = coverable_scene(scene, strict)
    cache = PlanCache()
    plan, choice = _plan_with_pick(scene, grid, options, cache, pick, max_coverage_loss, sweep_weight)
    plan = flyable(plan)
    route = to_georoute(plan, uncoverable=dropped)
    safety = ensure_safe(route, fld, mission.safety_margin_m)
    return Planned(
        field=fld,
        plan=plan,
        route=route,
        safety=safety,
        choice=choice,
        elapsed_s=time.perf_counter() - t0,
        uncoverable=tuple(c.name for c in dropped),
        warnings=fld.warnings + tuple(notes),
        cache=cache,
    )


def planner_grid(scene: Scene, planner: str) -> Grid | None:
    """The occupancy grid when the Path Planner needs one (the grid planner; the visibility planner
    and its Coverage Planner work on the exact geometry)."""
    return build_grid(scene) if planner == "grid" else None


def _only(fld: Field, names: Collection[str]) -> Field:
    wanted = set(names)
    unknown = sorted(wanted - {c.name for c in fld.checkpoints})
    if unknown:
        raise FieldError([f"checkpoint {n!r} is not in the field" for n in unknown])
    if not wanted:
        raise FieldError(["no checkpoint left to plan"])
    return replace(fld, checkpoints=tuple(c for c in fld.checkpoints if c.name in wanted))


def _plan_with_pick(
    scene: Scene,
    grid: Grid | None,
    options: PlanOptions,
    cache: PlanCache,
    pick: str,
    max_coverage_loss: float | None,
    sweep_weight: bool,
) -> tuple[Plan, dict[str, Any]]:
    """The plan to fly and how it was picked: screen (R, w) on a first plan's order (screen.py),
    pick, plan the pick in full. Where the full plan breaks --max-coverage-loss (it may relocate
    differently on its own order), every candidate is planned in full instead (sweep.py)."""
    plan = plan_route(scene, grid, options, cache)
    if not scene.unreachable.any():
        return plan, {}
    radii = default_radii(scene, scene.mission.search_radius_m, PLAN_SWEEP_STEPS)
    weights = PLAN_WEIGHTS if sweep_weight else (options.d_weight,)
    planner = options.path_planner
    metric = cache.metric(scene, grid, planner)
    nodes = tour_nodes(scene, plan.order)

    def lengths(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return cache.leg_lengths(scene, grid, planner, a, b)

    cands = screen(scene, metric, nodes, options.cp_rounds, radii, weights, lengths)
    best = cands[choose(cands, pick, max_coverage_loss)]
    if (best.radius_m, best.d_weight) != (plan.search_radius_m, plan.d_weight):
        opts = replace(options, search_radius_m=best.radius_m, d_weight=best.d_weight)
        plan = plan_route(scene, grid, opts, cache)
    if max_coverage_loss is None or plan.mean_coverage_loss_pct <= max_coverage_loss + 1e-9:
        return plan, _choice(pick, max_coverage_loss, best, cands, "screened")
    cands = sweep(scene, grid, options, radii, weights, cache=cache)
    best = cands[choose(cands, pick, max_coverage_loss)]
    opts = replace(options, search_radius_m=best.radius_m, d_weight=best.d_weight)
    plan = plan_route(scene, grid, opts, cache)  # with the paper-mode length the sweep skips
    return plan, _choice(pick, max_coverage_loss, best, cands, "full")


def _choice(pick: str, max_loss: float | None, best: Candidate, cands: list[Candidate], how: str) -> dict:
    return {
        "pick": pick,
        "max_coverage_loss_pct": max_loss,
        "search_radius_m": best.radius_m,
        "d_weight": best.d_weight,
        "candidates": len(cands),
        "non_dominated": sum(not c.dominated for c in cands),
        "front": how,  # screened: candidates priced on one visiting order; full: each planned in full
    }
