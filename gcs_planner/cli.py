"""`gcs-plan`: the command line. It parses options, calls the planners and prints; no planning here."""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from gcs_planner.errors import FieldError, GcsError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Plan safe, short UAV monitoring missions over agricultural fields (Hawary & Chipperfield).",
)

F = TypeVar("F", bound=Callable[..., Any])

FieldArg = Annotated[Path, typer.Argument(help="Field GeoJSON (see README: the field format).")]
FixOpt = Annotated[bool, typer.Option("--fix", help="Repair invalid polygons with shapely's make_valid.")]
AltOpt = Annotated[float | None, typer.Option("--altitude-m", help="Flight altitude above the start, m.")]
SpeedOpt = Annotated[float | None, typer.Option("--speed-m-s", help="Cruise speed, m/s.")]
CellOpt = Annotated[
    float | None, typer.Option("--cell-m", help="Grid cell size, m (default 1, coarsened to fit).")
]
MarginOpt = Annotated[float | None, typer.Option("--safety-margin-m", help="Obstacle inflation, m.")]
CovOpt = Annotated[
    float | None, typer.Option("--coverage-radius-m", help="Target coverage circle radius, m.")
]
SearchOpt = Annotated[
    float | None, typer.Option("--search-radius-m", help="Coverage Planner search radius R, m.")
]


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
def validate(
    field: FieldArg,
    fix: FixOpt = False,
    altitude_m: AltOpt = None,
    speed_m_s: SpeedOpt = None,
    cell_m: CellOpt = None,
    safety_margin_m: MarginOpt = None,
    coverage_radius_m: CovOpt = None,
    search_radius_m: SearchOpt = None,
) -> None:
    """Check a field and print a summary; exit 2 with one line per problem if it is bad."""
    from gcs_planner.grid import build_grid
    from gcs_planner.summary import field_summary

    _fld, scene = _load(
        field,
        fix,
        altitude_m=altitude_m,
        speed_m_s=speed_m_s,
        cell_m=cell_m,
        safety_margin_m=safety_margin_m,
        coverage_radius_m=coverage_radius_m,
        search_radius_m=search_radius_m,
    )
    grid = build_grid(scene)
    typer.echo(field_summary(field, scene, grid))


@app.command()
@reports_errors
def show(
    field: FieldArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")] = Path("field.png"),
    fix: FixOpt = False,
    cell_m: CellOpt = None,
    safety_margin_m: MarginOpt = None,
    coverage_radius_m: CovOpt = None,
) -> None:
    """Draw the field in metres: obstacles, margins, blocked grid, boundary, start/finish, checkpoints."""
    from gcs_planner.grid import build_grid
    from gcs_planner.plots import plot_field

    _fld, scene = _load(
        field, fix, cell_m=cell_m, safety_margin_m=safety_margin_m, coverage_radius_m=coverage_radius_m
    )
    grid = build_grid(scene)
    plot_field(scene, grid, output)
    typer.echo(f"wrote {output}")


def main() -> None:
    """Console-script entry point."""
    app(prog_name="gcs-plan")


if __name__ == "__main__":
    sys.exit(main())
