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
    fleet_from_args,
    load_scene,
    mission_from_args,
    plan_from_args,
    plan_options,
    sorties_from_args,
)
from gcs_planner.cli.options import (
    AUTOPILOT,
    FIELD_VALUES,
    FIX,
    FLEET,
    GRID_VALUES,
    MISSION_BUILD,
    PICKING,
    PLANNING,
    ROUTE_GA,
    SEARCH,
    SORTIES,
    STRICT,
    FieldArg,
    mission_values,
    with_options,
)
from gcs_planner.report.painter import Painter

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
@with_options(PLANNING, AUTOPILOT, MISSION_BUILD, SORTIES, FLEET, FIELD_VALUES)
def plan(
    field: FieldArg,
    output: Annotated[
        Path,
        typer.Option(
            "-o",
            "--output",
            help="Directory for route.geojson, summary.json, route.png, mission.plan (mission-<k>.plan "
            "per sortie), map.html.",
        ),
    ] = Path("out"),
    **opts: Any,
) -> None:
    """Plan a collision-free route; write route.geojson, summary.json, route.png, mission.plan, map.html."""
    with Painter() as painter:  # started first: matplotlib's import overlaps the checks and the planning
        from gcs_planner.mission.files import check_set

        autopilot = opts["autopilot"]
        mopts = mission_from_args(opts, autopilot)
        check_options(opts)
        check_set(output, PLAN_OUTPUTS)
        _plan_and_write(field, output, opts, mopts, painter)


def _plan_and_write(field: Path, output: Path, opts: dict[str, Any], mopts: Any, painter: Painter) -> None:
    import json

    from gcs_planner.mission import build_mission, write_plan
    from gcs_planner.mission.files import check_set, write_set
    from gcs_planner.mission.route_geojson import write_route_geojson, write_sorties_geojson
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import plan_map, sorties_map
    from gcs_planner.report.summary_json import flight_time_entry, plan_summary, sorties_entry

    autopilot = opts["autopilot"]
    planned = plan_from_args(field, opts)
    echo_warnings(planned.warnings)
    mission = build_mission(planned.route, mopts, autopilot)
    _echo_mission_notes(mission, mopts)
    fm = fleet_from_args(planned, mopts, autopilot, opts)
    if fm is not None:
        _write_fleet(field, output, planned, mission, fm, painter)
        return
    sm = sorties_from_args(planned, mopts, autopilot, opts)
    route = planned.route
    if sm is not None and sm.split is None:  # one mission: the tour, or re-ordered to fit the battery
        mission, route = sm.missions[0], sm.routes[0]
    split = sm is not None and sm.split is not None
    painter.ask("route_png", planned.plan, sorties=sm.split.plans if split else ())  # drawn meanwhile
    summary = plan_summary(
        planned.plan,
        planned.safety,
        waypoints=len(mission.items),
        extra=planned.choice,
        uncoverable=planned.uncoverable,
    )
    summary["flight_time"] = flight_time_entry(mission)
    summary["fence_omitted"] = list(mission.fence_omitted)
    if sm is not None:
        summary.update(sorties_entry(sm))
    outputs: dict[str, str | bytes] = {
        "route.geojson": write_sorties_geojson(sm.routes, choice=planned.choice)
        if split
        else write_route_geojson(route, choice=planned.choice),
        "summary.json": json.dumps(summary, indent=2, allow_nan=False) + "\n",
    }
    if split:
        outputs.update({f"mission-{k}.plan": write_plan(m) for k, m in enumerate(sm.missions, 1)})
        page = sorties_map(planned, sm.routes, sm.missions[0], f"{field.stem}: {len(sm.missions)} sorties")
    else:
        outputs["mission.plan"] = write_plan(mission)
        page = plan_map(planned, mission, f"{field.stem}: plan")
    html = render_map_html(page)
    outputs["route.png"] = painter.picture()
    outputs["map.html"] = html
    check_set(output, tuple(outputs))
    write_set(output, outputs)
    stale = drop_stale_missions(output, tuple(outputs))
    _echo_plan(field, planned, len(mission.items), opts["end"])
    if sm is not None:
        _echo_sorties(sm)
    if stale:
        typer.echo(f"removed the previous plan's {', '.join(stale)}")
    typer.echo(f"wrote {output}/{', '.join(outputs)}")


def _write_fleet(field: Path, output: Path, planned: Any, whole: Any, fm: Any, painter: Painter) -> None:
    """plan --vehicles K: mission-v<k>[-<s>].plan, route.geojson tagged by vehicle (and sortie)."""
    import json

    from gcs_planner.mission import write_plan
    from gcs_planner.mission.files import check_set, write_set
    from gcs_planner.mission.route_geojson import write_sorties_geojson
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import sorties_map
    from gcs_planner.report.summary_json import fleet_entry, flight_time_entry, plan_summary

    tags, labels = fm.route_tags(), fm.route_labels()
    plans = [p for ps in fm.plan.plans for p in ps]
    painter.ask(
        "route_png",
        planned.plan,
        title=f"{len(fm.routes)} vehicles, makespan {fm.makespan_s:.0f} s",
        sorties=plans,
        labels=labels,
    )
    summary = plan_summary(
        planned.plan,
        planned.safety,
        waypoints=len(whole.items),
        extra=planned.choice,
        uncoverable=planned.uncoverable,
    )
    summary["flight_time"] = flight_time_entry(whole)
    summary.update(fleet_entry(fm))
    routes = [r for rs in fm.routes for r in rs]
    outputs: dict[str, str | bytes] = {
        "route.geojson": write_sorties_geojson(routes, choice=planned.choice, tags=tags),
        "summary.json": json.dumps(summary, indent=2, allow_nan=False) + "\n",
    }
    missions = [m for ms in fm.missions for m in ms]
    outputs.update({name: write_plan(m) for name, m in zip(fm.file_names(), missions, strict=True)})
    page = sorties_map(
        planned, routes, missions[0], f"{field.stem}: {len(fm.routes)} vehicles", groups=labels
    )
    html = render_map_html(page)
    outputs["route.png"] = painter.picture()
    outputs["map.html"] = html
    check_set(output, tuple(outputs))
    write_set(output, outputs)
    stale = drop_stale_missions(output, tuple(outputs))
    _echo_plan(field, planned, len(whole.items), "auto")
    _echo_fleet(fm)
    if stale:
        typer.echo(f"removed the previous plan's {', '.join(stale)}")
    typer.echo(f"wrote {output}/{', '.join(outputs)}")


def _echo_fleet(fm: Any) -> None:
    d = fm.deconfliction
    per = ", ".join(f"{sum(t):.0f}" for t in fm.times_s)
    typer.echo(
        f"{len(fm.routes)} vehicles: {per} s of flight each, makespan {fm.makespan_s:.0f} s; altitudes "
        f"{', '.join(f'{a:g}' for a in d.altitudes_m)} m, takeoffs at "
        f"{', '.join(f'{t:.0f}' for t in d.takeoff_at_s)} s; separation "
        + ("kept" if d.ok else "NOT kept: see summary.json deconfliction")
    )


def _echo_sorties(sm: Any) -> None:
    if sm.split is None:
        typer.echo(
            f"the mission fits one battery: {sm.whole_s:.0f} s of {sm.budget_s:.0f} s usable "
            f"(--endurance-s {sm.endurance_s:g} less {sm.reserve_pct:g} % reserve)"
        )
        return
    times = ", ".join(f"{t:.0f}" for t in sm.times_s)
    typer.echo(
        f"{len(sm.missions)} sorties of at most {sm.budget_s:.0f} s (--endurance-s {sm.endurance_s:g} less "
        f"{sm.reserve_pct:g} % reserve): {times} s, {sum(sm.times_s):.0f} s in all "
        f"(one mission: {sm.whole_s:.0f} s)"
    )


def drop_stale_missions(output: Path, written: tuple[str, ...]) -> list[str]:
    """Remove mission.plan / mission-<k>.plan files a previous plan left that this one did not
    write: a sortie file of an older split must not be flown with the new ones."""
    import re

    stale = []
    for p in sorted(output.glob("mission*.plan")):
        if re.fullmatch(r"mission(-v?\d+)*\.plan", p.name) and p.name not in written and p.is_file():
            p.unlink()
            stale.append(p.name)
    return stale


@app.command()
@reports_errors
@with_options(PLANNING, AUTOPILOT, MISSION_BUILD, SORTIES, FLEET, FIELD_VALUES)
def export(
    field: FieldArg,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="File to write: .plan, .waypoints, .geojson or .kml.")
    ],
    **opts: Any,
) -> None:
    """Dry run: plan the field and write the mission in the format the extension names
    (with sorties: X-<k>.plan per sortie for -o X.plan)."""
    from gcs_planner.errors import OptionError
    from gcs_planner.mission import build_mission
    from gcs_planner.mission.export import EXPORT_FORMATS, export_mission, export_sorties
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
    fm = fleet_from_args(planned, mopts, autopilot, opts)
    sm = None if fm is not None else sorties_from_args(planned, mopts, autopilot, opts)
    if fm is not None:
        names = fm.file_names(output.stem, output.suffix)
        flat = [r for rs in fm.routes for r in rs]
        many = any(len(rs) > 1 for rs in fm.routes)
        tags = [
            {"vehicle": v, "sortie": s} if many else {"vehicle": v}
            for v, rs in enumerate(fm.routes, 1)
            for s in range(1, len(rs) + 1)
        ]
        written = export_sorties(flat, output, mopts, autopilot, names=names, tags=tags)
    elif sm is not None and sm.split is not None:
        written = export_sorties(sm.routes, output, mopts, autopilot)
    else:
        written = [export_mission(sm.routes[0] if sm else planned.route, output, mopts, autopilot)]
    _echo_plan(field, planned, len(mission.items), opts["end"])
    if sm is not None:
        _echo_sorties(sm)
    if fm is not None:
        _echo_fleet(fm)
    typer.echo(f"wrote {', '.join(str(p) for p in written)}")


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
    from gcs_planner.mission.files import check_set, write_set
    from gcs_planner.plan.pipeline import planner_grid
    from gcs_planner.plan.reachability import coverable_scene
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
    grid = planner_grid(scene, options.path_planner)
    scene, dropped, notes = coverable_scene(scene, opts["strict"])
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
