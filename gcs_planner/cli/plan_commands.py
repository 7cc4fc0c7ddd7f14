"""`gcs-plan plan`, `export` and `pareto`: plan a field and write what the planners decided."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from gcs_planner.cli import checks
from gcs_planner.cli.app import app, reports_errors
from gcs_planner.cli.args import (
    check_options,
    echo_warnings,
    load_scene,
    mission_from_args,
    plan_from_args,
    plan_options,
)
from gcs_planner.cli.options import (
    AUTOPILOT,
    FIELD_VALUES,
    FIX,
    GRID_VALUES,
    MISSION_BUILD,
    PICKING,
    PLANNING,
    ROUTE_GA,
    SEARCH,
    STRICT,
    FieldArg,
    mission_values,
    with_options,
)

PLAN_OUTPUTS = ("route.geojson", "summary.json", "mission.plan", "route.png", "map.html")


def _echo_mission_notes(mission: Any, mopts: Any) -> None:
    from gcs_planner.mission.build import mission_notes

    for note in mission_notes(mission, mopts):
        typer.echo(f"warning: {note}", err=True)


def _echo_plan(field: Path, planned: Any, items: int, end: str = "auto") -> None:
    from gcs_planner.report.console import plan_line

    if end == "rtl" and not planned.route.finish_is_start:
        typer.echo(
            "warning: --end rtl flies straight from the finish back to the start, a leg the safety "
            "check did not see; --end land (the default for an open path) lands at the finish",
            err=True,
        )
    typer.echo(plan_line(field, planned.plan, items, planned.elapsed_s))


@app.command()
@reports_errors
@with_options(PLANNING, AUTOPILOT, MISSION_BUILD, FIELD_VALUES)
def plan(
    field: FieldArg,
    output: Annotated[
        Path,
        typer.Option(
            "-o",
            "--output",
            help="Directory for route.geojson, summary.json, route.png, mission.plan, map.html.",
        ),
    ] = Path("out"),
    **opts: Any,
) -> None:
    """Plan a collision-free route; write route.geojson, summary.json, route.png, mission.plan, map.html."""
    import json

    from gcs_planner.mission import build_mission, write_plan
    from gcs_planner.mission.files import check_set, write_set
    from gcs_planner.mission.route_geojson import write_route_geojson
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import plan_map
    from gcs_planner.report.plots import route_png
    from gcs_planner.report.summary_json import flight_time_entry, plan_summary

    autopilot = opts["autopilot"]
    mopts = mission_from_args(opts, autopilot)
    check_options(opts)
    check_set(output, PLAN_OUTPUTS)
    planned = plan_from_args(field, opts)
    echo_warnings(planned.warnings)
    mission = build_mission(planned.route, mopts, autopilot)
    _echo_mission_notes(mission, mopts)
    summary = plan_summary(
        planned.plan,
        planned.safety,
        waypoints=len(mission.items),
        extra=planned.choice,
        uncoverable=planned.uncoverable,
    )
    summary["flight_time"] = flight_time_entry(mission)
    summary["fence_omitted"] = list(mission.fence_omitted)
    outputs: dict[str, str | bytes] = {
        "route.geojson": write_route_geojson(planned.route, choice=planned.choice),
        "summary.json": json.dumps(summary, indent=2, allow_nan=False) + "\n",
        "mission.plan": write_plan(mission),
        "route.png": route_png(planned.plan),
        "map.html": render_map_html(plan_map(planned, mission, f"{field.stem}: plan")),
    }
    write_set(output, outputs)
    _echo_plan(field, planned, len(mission.items), opts["end"])
    typer.echo(f"wrote {output}/route.geojson, summary.json, route.png, mission.plan, map.html")


@app.command()
@reports_errors
@with_options(PLANNING, AUTOPILOT, MISSION_BUILD, FIELD_VALUES)
def export(
    field: FieldArg,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="File to write: .plan, .waypoints, .geojson or .kml.")
    ],
    **opts: Any,
) -> None:
    """Dry run: plan the field and write the mission in the format the extension names."""
    from gcs_planner.errors import OptionError
    from gcs_planner.mission import build_mission
    from gcs_planner.mission.export import EXPORT_FORMATS, export_mission
    from gcs_planner.mission.files import check_directory, check_target

    if output.suffix.lower() not in EXPORT_FORMATS:
        raise OptionError(
            f"-o: cannot export to {output.suffix or 'a file without extension'!r}; "
            f"supported: {', '.join(EXPORT_FORMATS)}"
        )
    check_directory(output.parent)
    if not output.parent.is_dir():
        raise OptionError(f"-o: directory {str(output.parent)!r} does not exist")
    check_target(output)
    autopilot = opts["autopilot"]
    mopts = mission_from_args(opts, autopilot)
    check_options(opts)
    planned = plan_from_args(field, opts)
    echo_warnings(planned.warnings)
    mission = build_mission(planned.route, mopts, autopilot)
    _echo_mission_notes(mission, mopts)
    export_mission(planned.route, output, mopts, autopilot)
    _echo_plan(field, planned, len(mission.items), opts["end"])
    typer.echo(f"wrote {output}")


@app.command()
@reports_errors
@with_options(FIX, STRICT, PICKING, ROUTE_GA, GRID_VALUES, SEARCH)
def pareto(
    field: FieldArg,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Directory for pareto.json, pareto.png and map.html.")
    ] = Path("out"),
    r_max_m: Annotated[
        float | None, typer.Option("--r-max-m", help="Largest R swept (default: search + coverage radius).")
    ] = None,
    r_steps: Annotated[int, typer.Option("--r-steps", help="R values from 0 to R_max.")] = 16,
    weights: Annotated[str, typer.Option("--weights", help="Comma-separated weights on d to sweep.")] = "",
    workers: Annotated[int | None, typer.Option("--workers", help="Processes (default: all cores).")] = None,
    **opts: Any,
) -> None:
    """Sweep R and the weight on d; write every candidate, the front and the pick (paper Fig. 16)."""
    import json

    from gcs_planner.cli.progress import progress_printer
    from gcs_planner.coverage.pareto import DEFAULT_WEIGHTS, choose, default_radii
    from gcs_planner.field.grid import build_grid
    from gcs_planner.mission.files import check_set, write_set
    from gcs_planner.plan.pipeline import coverable_scene
    from gcs_planner.plan.sweep import sweep
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import pareto_map
    from gcs_planner.report.pareto_json import pareto_doc
    from gcs_planner.report.plots import pareto_png

    wlist = checks.pareto_sweep(r_max_m, r_steps, weights, workers) or DEFAULT_WEIGHTS
    check_options(opts)
    options = plan_options({**opts, "d_weight": None})
    check_set(output, ("pareto.json", "pareto.png", "map.html"))
    pick, max_coverage_loss = opts["pick"], opts["max_coverage_loss"]
    fld, scene = load_scene(field, opts["fix"], **mission_values(opts))
    grid = build_grid(scene)
    scene, dropped, notes = coverable_scene(scene, grid, opts["strict"])
    echo_warnings(fld.warnings + tuple(notes))
    radii = default_radii(scene, r_max_m, r_steps)
    with progress_printer("sweep") as progress:
        cands = sweep(scene, grid, options, radii, wlist, workers=workers, progress=progress)
    k = choose(cands, pick, max_coverage_loss)
    doc = pareto_doc(field, scene, cands, k, pick, max_coverage_loss)
    doc["uncoverable"] = [c.name for c in dropped]
    page = render_map_html(pareto_map(scene, cands, k, pick, f"{field.stem}: Pareto front"))
    write_set(
        output,
        {
            "pareto.json": json.dumps(doc, indent=1, allow_nan=False) + "\n",
            "pareto.png": pareto_png(cands, k),
            "map.html": page,
        },
    )
    best = cands[k]
    typer.echo(
        f"{field}: {len(cands)} candidates, {sum(not c.dominated for c in cands)} non-dominated; "
        f"{pick}: R {best.radius_m:.1f} m, w {best.d_weight:g}, path {best.path_length_m:.1f} m, "
        f"mean coverage loss {best.coverage_loss_pct:.2f} %"
    )
    typer.echo(f"wrote {output}/pareto.json, pareto.png, map.html")
