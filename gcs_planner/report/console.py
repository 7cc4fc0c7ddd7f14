"""The summaries the CLI prints: a field for `validate`, a plan for `plan` / `export`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene


def field_summary(path: Path, scene: Scene, grid: Grid, notes: list[str] | tuple[str, ...] = ()) -> str:
    """What `validate` prints for a good field; `notes`: warnings beyond the field's own (uncoverable
    checkpoints), worded as plan, export and upload word them."""
    xmin, ymin, xmax, ymax = scene.bounds()
    rows, cols = grid.shape
    unreachable = np.flatnonzero(scene.unreachable)
    m = scene.mission
    lines = [
        f"{path}: ok",
        f"  checkpoints     {len(scene.points)}",
        f"  obstacles       {len(scene.field.obstacles)} ({len(scene.obstacles)} polygons)",
        f"  boundary        {'yes' if scene.boundary is not None else 'no (grid extent bounds the flight)'}",
        f"  finish          {'back to start' if scene.finish_is_start else 'separate finish point'}",
        f"  extent          {xmax - xmin:.1f} x {ymax - ymin:.1f} m (east x north)",
        f"  grid            {cols} x {rows} cells of {grid.cell_m:g} m, "
        f"{grid.blocked.mean() * 100:.1f} % blocked",
        f"  mission         altitude {m.altitude_m:g} m, speed {m.speed_m_s:g} m/s, safety margin "
        f"{m.safety_margin_m:g} m, coverage radius {m.coverage_radius_m:g} m, "
        f"search radius {m.search_radius_m:g} m",
        f"  inside obstacles {len(unreachable)}"
        + (
            f": {', '.join(scene.names[i] for i in unreachable)} (the Coverage Planner relocates them)"
            if len(unreachable)
            else ""
        ),
    ]
    for w in (*scene.field.warnings, *notes):
        lines.append(f"warning: {w}")
    return "\n".join(lines)


def plan_line(field: Path, plan: Any, items: int, elapsed_s: float) -> str:
    """The one line `plan` and `export` print about the route they wrote."""
    paper = f"{plan.paper_mode_length_m:.1f} m" if plan.paper_mode_length_m is not None else "n/a"
    return (
        f"{field}: {len(plan.order)} checkpoints, path {plan.length_m:.1f} m (paper mode {paper}, "
        f"straight-line tour {plan.straight_line_tour_m:.1f} m), {int(plan.relocated.sum())} relocated, "
        f"mean coverage loss {plan.mean_coverage_loss_pct:.2f} %, {items} mission items, "
        f"planned in {elapsed_s:.2f} s"
    )
