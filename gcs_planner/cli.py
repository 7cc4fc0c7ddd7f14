"""`gcs-plan`: the command line. It parses options, calls the planners and prints; no planning here."""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from gcs_planner.cli_options import (
    AUTOPILOT,
    FIELD_VALUES,
    FIX,
    GRID_VALUES,
    MISSION_BUILD,
    PICKING,
    PLANNING,
    ROUTE_GA,
    SEARCH,
    FieldArg,
    mission_values,
    with_options,
)
from gcs_planner.errors import FieldError, GcsError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Plan safe, short UAV monitoring missions over agricultural fields (Hawary & Chipperfield).",
)

F = TypeVar("F", bound=Callable[..., Any])


def reports_errors(func: F) -> F:
    """Turn the tool's errors into `error: ...` lines and an exit code, never a traceback."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except FieldError as exc:
            for line in exc.problems:
                typer.echo(f"error: {line}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except GcsError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("error: interrupted", err=True)
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]


def _load(field: Path, fix: bool, **overrides: float | None):
    """Read, validate and project a field with the CLI's overrides: the same path for every command."""
    from gcs_planner.field import load_field
    from gcs_planner.scene import build_scene

    fld = load_field(field, fix=fix)
    mission = fld.mission.overridden(**overrides)
    return fld, build_scene(fld, mission)


@app.command()
@reports_errors
@with_options(FIX, FIELD_VALUES)
def validate(field: FieldArg, **opts: Any) -> None:
    """Check a field (format, geometry, every checkpoint reachable) and print a summary; exit 2 with
    one line per problem if it is bad."""
    from gcs_planner.errors import FieldError
    from gcs_planner.grid import build_grid
    from gcs_planner.reachability import reachability_problems
    from gcs_planner.summary import field_summary

    _fld, scene = _load(field, opts["fix"], **mission_values(opts))
    grid = build_grid(scene)
    problems = reachability_problems(scene, grid)
    if problems:
        raise FieldError(problems)
    typer.echo(field_summary(field, scene, grid))


@app.command()
@reports_errors
@with_options(FIX, GRID_VALUES)
def show(
    field: FieldArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")] = Path("field.png"),
    **opts: Any,
) -> None:
    """Draw the field in metres: obstacles, margins, blocked grid, boundary, start/finish, checkpoints."""
    from gcs_planner.grid import build_grid
    from gcs_planner.plots import plot_field

    _fld, scene = _load(field, opts["fix"], **mission_values(opts))
    grid = build_grid(scene)
    plot_field(scene, grid, output)
    typer.echo(f"wrote {output}")


def _plan_options(opts: dict[str, Any]):
    """PlanOptions from a command's route-GA options and --d-weight (checked)."""
    from gcs_planner.errors import OptionError
    from gcs_planner.plan import PlanOptions
    from gcs_planner.route import RouteOptions

    seed, time_limit_s, path_planner = opts["seed"], opts["time_limit_s"], opts["path_planner"]
    d_weight = opts["d_weight"]
    if path_planner not in ("grid", "visibility"):
        raise OptionError(f"--path-planner: {path_planner!r} is not one of grid, visibility")
    if d_weight is not None and not d_weight >= 0:
        raise OptionError(f"--d-weight: must be >= 0, got {d_weight}")
    if not time_limit_s > 0:
        raise OptionError(f"--time-limit-s: must be positive, got {time_limit_s}")
    route = RouteOptions(
        seed=seed,
        time_limit_s=time_limit_s,
        population=opts["population"],
        group_size=opts["group_size"],
        stall_generations=opts["stall_generations"],
    )
    return PlanOptions(
        seed=seed,
        time_limit_s=time_limit_s,
        path_planner=path_planner,  # type: ignore[arg-type]
        d_weight=1.0 if d_weight is None else d_weight,
        route=route,
    )


def _mission_options(
    hold_s: float,
    acceptance_radius_m: float,
    end: str,
    camera: str,
    gimbal_pitch_deg: float | None,
    fence: bool,
    autopilot: str,
):
    from gcs_planner.errors import OptionError
    from gcs_planner.mission import MissionOptions

    if autopilot not in ("px4", "ardupilot"):
        raise OptionError(f"--autopilot: {autopilot!r} is not one of px4, ardupilot")
    try:
        return MissionOptions(
            hold_s=hold_s,
            acceptance_radius_m=acceptance_radius_m,
            end=end,  # type: ignore[arg-type]
            camera=camera,
            gimbal_pitch_deg=gimbal_pitch_deg,
            fence=fence,
        )  # type: ignore[arg-type]
    except OptionError as exc:
        raise OptionError(f"mission option: {exc}") from None


def _plan_from_args(field: Path, args: dict[str, Any]):
    """Plan a field from a command's planning options (its `locals()`): one path for plan, export, upload."""
    from gcs_planner.pipeline import plan_field

    options = _plan_options(args)
    return plan_field(
        field,
        options,
        fix=args["fix"],
        pick=args["pick"],
        max_coverage_loss=args["max_coverage_loss"],
        sweep_weight=args["d_weight"] is None,
        **mission_values(args),
    )


def _mission_from_args(args: dict[str, Any], autopilot: str):
    """MissionOptions from a command's mission-building options (its `locals()`)."""
    return _mission_options(
        args["hold_s"],
        args["acceptance_radius_m"],
        args["end"],
        args["camera"],
        args["gimbal_pitch_deg"],
        args["fence"],
        autopilot,
    )


def _echo_plan(field: Path, planned, items: int, end: str = "auto") -> None:
    p = planned.plan
    if end == "rtl" and not planned.route.finish_is_start:
        typer.echo(
            "warning: --end rtl flies straight from the finish back to the start, a leg the safety "
            "check did not see; --end land (the default for an open path) lands at the finish",
            err=True,
        )
    paper = f"{p.paper_mode_length_m:.1f} m" if p.paper_mode_length_m is not None else "n/a"
    typer.echo(
        f"{field}: {len(p.order)} checkpoints, path {p.length_m:.1f} m (paper mode {paper}, straight-line "
        f"tour {p.straight_line_tour_m:.1f} m), {int(p.relocated.sum())} relocated, mean coverage loss "
        f"{p.mean_coverage_loss_pct:.2f} %, {items} mission items, planned in {planned.elapsed_s:.2f} s"
    )


@app.command()
@reports_errors
@with_options(PLANNING, AUTOPILOT, MISSION_BUILD, FIELD_VALUES)
def plan(
    field: FieldArg,
    output: Annotated[
        Path,
        typer.Option(
            "-o", "--output", help="Directory for route.geojson, summary.json, route.png, mission.plan."
        ),
    ] = Path("out"),
    **opts: Any,
) -> None:
    """Plan a collision-free route; write route.geojson, summary.json, route.png and mission.plan."""
    import json

    from gcs_planner.mission import build_mission, write_plan
    from gcs_planner.mission.export import write_atomic
    from gcs_planner.mission.route_geojson import write_route_geojson
    from gcs_planner.plots import plot_route
    from gcs_planner.report import plan_summary

    autopilot = opts["autopilot"]
    mopts = _mission_from_args(opts, autopilot)
    planned = _plan_from_args(field, opts)
    mission = build_mission(planned.route, mopts, autopilot)
    summary = plan_summary(planned.plan, planned.safety, waypoints=len(mission.items), extra=planned.choice)
    texts = {
        "route.geojson": write_route_geojson(planned.route, choice=planned.choice),
        "summary.json": json.dumps(summary, indent=2) + "\n",
        "mission.plan": write_plan(mission),
    }
    output.mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        write_atomic(output / name, text)
    plot_route(planned.plan, output / "route.png")
    _echo_plan(field, planned, len(mission.items), opts["end"])
    typer.echo(f"wrote {output}/route.geojson, summary.json, route.png, mission.plan")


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

    if output.suffix.lower() not in EXPORT_FORMATS:
        raise OptionError(
            f"-o: cannot export to {output.suffix or 'a file without extension'!r}; "
            f"supported: {', '.join(EXPORT_FORMATS)}"
        )
    if not output.parent.is_dir():
        raise OptionError(f"-o: directory {str(output.parent)!r} does not exist")
    autopilot = opts["autopilot"]
    mopts = _mission_from_args(opts, autopilot)
    planned = _plan_from_args(field, opts)
    export_mission(planned.route, output, mopts, autopilot)
    _echo_plan(field, planned, len(build_mission(planned.route, mopts, autopilot).items), opts["end"])
    typer.echo(f"wrote {output}")


@app.command()
@reports_errors
@with_options(FIX, PICKING, ROUTE_GA, GRID_VALUES, SEARCH)
def pareto(
    field: FieldArg,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Directory for pareto.json and pareto.png.")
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

    import numpy as np

    from gcs_planner.coverage.sweep import DEFAULT_WEIGHTS, choose, default_radii, sweep
    from gcs_planner.errors import OptionError
    from gcs_planner.grid import build_grid
    from gcs_planner.mission.export import write_atomic
    from gcs_planner.plots import plot_pareto
    from gcs_planner.progress import progress_printer

    if r_steps < 1:
        raise OptionError(f"--r-steps: must be at least 1, got {r_steps}")
    try:
        wlist = tuple(float(w) for w in weights.split(",")) if weights.strip() else DEFAULT_WEIGHTS
    except ValueError:
        raise OptionError(f"--weights: {weights!r} is not a comma-separated list of numbers") from None
    if any(not w >= 0 for w in wlist):
        raise OptionError(f"--weights: weights must be >= 0, got {weights!r}")
    options = _plan_options({**opts, "d_weight": None})
    pick, max_coverage_loss = opts["pick"], opts["max_coverage_loss"]
    _fld, scene = _load(field, opts["fix"], **mission_values(opts))
    grid = build_grid(scene)
    radii = default_radii(scene, r_max_m, r_steps)
    with progress_printer("sweep") as progress:
        cands = sweep(scene, grid, options, radii, wlist, workers=workers, progress=progress)
    k = choose(cands, pick, max_coverage_loss)
    doc = {
        "field": str(field),
        "pick": pick,
        "max_coverage_loss_pct": max_coverage_loss,
        "chosen": k,
        "candidates": [
            {
                "R": c.radius_m,
                "weight": c.d_weight,
                "path_length_m": round(c.path_length_m, 3),
                "coverage_loss_pct": round(c.coverage_loss_pct, 4),
                "worst_coverage_loss_pct": round(c.worst_coverage_loss_pct, 4),
                "dominated": c.dominated,
            }
            for c in cands
        ],
        "front": [
            {
                "index": i,
                "R": c.radius_m,
                "weight": c.d_weight,
                "path_length_m": round(c.path_length_m, 3),
                "coverage_loss_pct": round(c.coverage_loss_pct, 4),
                "route_enu": [[round(float(x), 3), round(float(y), 3)] for x, y in c.plan.path],
                "route_latlon": [[float(a), float(b)] for a, b in scene.frame.latlon(c.plan.path)],
                "visiting_order": [scene.names[j] for j in c.plan.order],
                "relocations": {
                    scene.names[j]: [float(v) for v in scene.frame.latlon(c.plan.visit_xy[j])[0]]
                    for j in np.flatnonzero(c.plan.relocated)
                },
            }
            for i, c in enumerate(cands)
            if not c.dominated and c.plan is not None
        ],
    }
    output.mkdir(parents=True, exist_ok=True)
    write_atomic(output / "pareto.json", json.dumps(doc, indent=1) + "\n")
    plot_pareto(cands, k, output / "pareto.png")
    best = cands[k]
    typer.echo(
        f"{field}: {len(cands)} candidates, {sum(not c.dominated for c in cands)} non-dominated; "
        f"{pick}: R {best.radius_m:.1f} m, w {best.d_weight:g}, path {best.path_length_m:.1f} m, "
        f"mean coverage loss {best.coverage_loss_pct:.2f} %"
    )
    typer.echo(f"wrote {output}/pareto.json, pareto.png")


def _register_flight_commands() -> None:
    """`upload` and `sitl` live in cli_fly (they import MAVSDK lazily, so planning starts fast)."""
    from gcs_planner import cli_fly

    cli_fly.register(app)


_register_flight_commands()


def main() -> None:
    """Console-script entry point."""
    app(prog_name="gcs-plan")


if __name__ == "__main__":
    sys.exit(main())
