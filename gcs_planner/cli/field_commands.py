"""`gcs-plan validate` and `gcs-plan show`: look at a field before planning it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from gcs_planner.cli.app import app, reports_errors
from gcs_planner.cli.args import check_options, load_scene
from gcs_planner.cli.options import (
    FIELD_VALUES,
    FIX,
    GRID_VALUES,
    STRICT,
    FieldArg,
    mission_values,
    with_options,
)


@app.command()
@reports_errors
@with_options(FIX, STRICT, FIELD_VALUES)
def validate(field: FieldArg, **opts: Any) -> None:
    """Check a field (format, geometry, every checkpoint reachable) and print a summary; exit 2 with
    one line per problem if it is bad."""
    from gcs_planner.errors import FieldError
    from gcs_planner.field.grid import build_grid
    from gcs_planner.plan.pipeline import coverable_scene
    from gcs_planner.plan.reachability import reachability_problems
    from gcs_planner.report.console import field_summary

    check_options(opts)
    _fld, scene = load_scene(field, opts["fix"], **mission_values(opts))
    grid = build_grid(scene)
    problems = reachability_problems(scene, grid)
    if problems:
        raise FieldError(problems)
    _scene, _dropped, notes = coverable_scene(scene, grid, opts["strict"])
    typer.echo(field_summary(field, scene, grid, notes))


@app.command()
@reports_errors
@with_options(FIX, GRID_VALUES)
def show(
    field: FieldArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")] = Path("field.png"),
    **opts: Any,
) -> None:
    """Draw the field in metres: obstacles, margins, blocked grid, boundary, start/finish, checkpoints."""
    from gcs_planner.field.grid import build_grid
    from gcs_planner.mission.files import check_directory, check_target, write_atomic
    from gcs_planner.report.plots import field_png

    check_options(opts)
    check_target(output)
    check_directory(output.parent)
    _fld, scene = load_scene(field, opts["fix"], **mission_values(opts))
    grid = build_grid(scene)
    write_atomic(output, field_png(scene, grid))
    typer.echo(f"wrote {output}")
