"""The coverage-loss / path-length trade-off: sweep R and the weight on d, keep the front (paper VI).

Every (R, w) pair is a full RP + PP + CP plan; the sweep keeps each candidate's objectives and the
plans of the non-dominated ones. Candidates run in a process pool (fork: the scene and grid are
inherited, each worker keeps its own leg cache) when there are enough of them to pay for it.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from typing import cast

import numpy as np

from gcs_planner.coverage.pareto import DEFAULT_WEIGHTS, Candidate, with_front
from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene
from gcs_planner.plan.planner import Plan, PlanCache, PlanOptions, plan_route

_SHARED: dict[str, object] = {}


def _evaluate(job: tuple[float, float]) -> tuple[float, float, float, float, float, Plan]:
    scene, grid = cast(Scene, _SHARED["scene"]), cast(Grid | None, _SHARED["grid"])
    options, cache = cast(PlanOptions, _SHARED["options"]), cast(PlanCache, _SHARED["cache"])
    radius, weight = job
    opts = replace(options, search_radius_m=radius, d_weight=weight, paper_mode=False)
    plan = plan_route(scene, grid, opts, cache)
    return radius, weight, plan.length_m, plan.mean_coverage_loss_pct, plan.worst_coverage_loss_pct, plan


def _evaluate_remote(job: tuple[float, float]) -> tuple[float, float, float, float, float, Plan]:
    """In a worker: the scene and grid stay behind (the parent has them), only the plan travels."""
    res = _evaluate(job)
    return (*res[:5], replace(res[5], scene=None, grid=None))  # type: ignore[arg-type]


def sweep(
    scene: Scene,
    grid: Grid | None,
    options: PlanOptions,
    radii: np.ndarray,
    weights: tuple[float, ...] = DEFAULT_WEIGHTS,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    cache: PlanCache | None = None,
) -> list[Candidate]:
    """Plan every (R, w) and mark the non-dominated candidates (length and mean CL minimised)."""
    jobs = [(float(r), float(w)) for r in radii for w in weights]
    if not scene.unreachable.any():
        jobs = [(float(r), 1.0) for r in radii[:1]]  # nothing to relocate: every candidate is the same
    _SHARED.clear()
    _SHARED.update(scene=scene, grid=grid, options=options, cache=cache or PlanCache())
    workers = workers if workers is not None else min(len(jobs), os.cpu_count() or 1)
    # the first candidate runs here: the legs between fixed points it computes are then inherited
    results = [_evaluate(jobs[0])]
    if progress:
        progress(1, len(jobs))
    rest = jobs[1:]
    if workers > 1 and len(rest) >= 8 and "fork" in mp.get_all_start_methods():
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork")) as pool:
            # small chunks: candidates differ in cost several-fold, and a last big chunk leaves the
            # other worker idle (112 candidates: 4 a chunk, not 13)
            chunk = max(1, len(rest) // (12 * workers))
            for k, res in enumerate(pool.map(_evaluate_remote, rest, chunksize=chunk)):
                results.append((*res[:5], replace(res[5], scene=scene, grid=grid)))
                if progress:
                    progress(k + 2, len(jobs))
    else:
        for k, job in enumerate(rest):
            results.append(_evaluate(job))
            if progress:
                progress(k + 2, len(jobs))
    return with_front(results)
