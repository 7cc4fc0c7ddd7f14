"""The options `gcs-plan` commands share, declared once and added to each command's signature.

Typer builds a command's options from its signature, so commands that plan (plan, export, upload)
would otherwise repeat some twenty parameters each. A command names the groups it takes with
`with_options`, declares only its own parameters plus `**opts`, and receives the group values in
`opts` by parameter name.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

F = TypeVar("F", bound=Callable[..., Any])

FieldArg = Annotated[Path, typer.Argument(help="Field GeoJSON (see README: the field format).")]
FixOpt = Annotated[bool, typer.Option("--fix", help="Repair invalid polygons with shapely's make_valid.")]
StrictOpt = Annotated[
    bool,
    typer.Option(
        "--strict", help="A checkpoint no photo can cover is an error (default: a warning, not flown)."
    ),
]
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
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the route GA (same seed, same route).")]
TimeOpt = Annotated[float, typer.Option("--time-limit-s", help="Safety cap on each route GA run, s.")]
PlannerOpt = Annotated[
    str,
    typer.Option(
        "--path-planner", help="visibility (exact shortest paths, the default) or grid (A*, the paper's)."
    ),
]
WeightOpt = Annotated[
    float | None,
    typer.Option(
        "--d-weight", help="Fix the weight w on d in a + b + w*d (default: swept with R, then picked)."
    ),
]
PopOpt = Annotated[int, typer.Option("--population", help="GA population (a multiple of --group-size).")]
GroupOpt = Annotated[int, typer.Option("--group-size", help="GA parent group size (elitism per group).")]
StallOpt = Annotated[
    int | None, typer.Option("--stall-generations", help="GA stops after K idle generations.")
]
PickOpt = Annotated[
    str, typer.Option("--pick", help="Solution from the Pareto front: knee, shortest, min-loss or weight=W.")
]
MaxLossOpt = Annotated[
    float | None,
    typer.Option("--max-coverage-loss", help="Only solutions whose mean coverage loss is at most this, %."),
]
AutopilotOpt = Annotated[str, typer.Option("--autopilot", help="Mission dialect: px4 or ardupilot.")]
HoldOpt = Annotated[
    float, typer.Option("--hold-s", help="Stop at each checkpoint this long for the photo, s.")
]
AcceptOpt = Annotated[
    float | None,
    typer.Option(
        "--acceptance-radius-m",
        help="Waypoint acceptance radius, m (default: the vehicle's; ArduCopter always uses WPNAV_RADIUS).",
    ),
]
EndOpt = Annotated[
    str,
    typer.Option("--end", help="At the finish: auto (rtl on a closed tour, else land), rtl, land or loiter."),
]
CameraOpt = Annotated[str, typer.Option("--camera", help="At each checkpoint: none or photo.")]
GimbalOpt = Annotated[
    float | None, typer.Option("--gimbal-pitch-deg", help="Gimbal pitch after takeoff, deg.")
]
EnduranceOpt = Annotated[
    float | None,
    typer.Option(
        "--endurance-s",
        help="Flight time one battery allows, s: a longer mission is split into sorties that each fit.",
    ),
]
ReserveOpt = Annotated[
    float, typer.Option("--reserve-pct", help="Share of --endurance-s kept in reserve, % (0 to <100).")
]
VehiclesOpt = Annotated[
    int,
    typer.Option(
        "--vehicles", help="Split the checkpoints among K vehicles taking off together (min-max time)."
    ),
]
FenceOpt = Annotated[bool, typer.Option("--fence/--no-fence", help="Boundary and obstacles as geofence.")]


def _opt(name: str, annotation: Any, default: Any) -> inspect.Parameter:
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, annotation=annotation, default=default)


FIX = (_opt("fix", FixOpt, False),)
STRICT = (_opt("strict", StrictOpt, False),)
ROUTE_GA = (
    _opt("seed", SeedOpt, 0),
    _opt("time_limit_s", TimeOpt, 10.0),
    _opt("path_planner", PlannerOpt, "visibility"),
    _opt("population", PopOpt, 20),
    _opt("group_size", GroupOpt, 5),
    _opt("stall_generations", StallOpt, None),
)
PICKING = (_opt("pick", PickOpt, "knee"), _opt("max_coverage_loss", MaxLossOpt, None))
WEIGHT = (_opt("d_weight", WeightOpt, None),)
AUTOPILOT = (_opt("autopilot", AutopilotOpt, "px4"),)
MISSION_BUILD = (
    _opt("hold_s", HoldOpt, 2.0),
    _opt("acceptance_radius_m", AcceptOpt, None),
    _opt("end", EndOpt, "auto"),
    _opt("camera", CameraOpt, "none"),
    _opt("gimbal_pitch_deg", GimbalOpt, None),
    _opt("fence", FenceOpt, True),
)
SORTIES = (_opt("endurance_s", EnduranceOpt, None), _opt("reserve_pct", ReserveOpt, 20.0))
FLEET = (_opt("vehicles", VehiclesOpt, 1),)
FLIGHT_VALUES = (_opt("altitude_m", AltOpt, None), _opt("speed_m_s", SpeedOpt, None))
GRID_VALUES = (
    _opt("cell_m", CellOpt, None),
    _opt("safety_margin_m", MarginOpt, None),
    _opt("coverage_radius_m", CovOpt, None),
)
SEARCH = (_opt("search_radius_m", SearchOpt, None),)
FIELD_VALUES = FLIGHT_VALUES + GRID_VALUES + SEARCH  # every mission value a field file may set
PLANNING = FIX + STRICT + ROUTE_GA + PICKING + WEIGHT  # what `plan_from_args` reads, with FIELD_VALUES

MISSION_VALUES = tuple(p.name for p in FIELD_VALUES)


def with_options(*groups: tuple[inspect.Parameter, ...]) -> Callable[[F], F]:
    """Add the option groups to the command's signature; their values arrive in its `**opts`."""

    def deco(func: F) -> F:
        sig = inspect.signature(func, eval_str=True)
        own = [p for p in sig.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
        names = {p.name for p in own}
        extra = [p for g in groups for p in g]
        clash = names & {p.name for p in extra}
        if clash:
            raise TypeError(f"{func.__name__}: options declared twice: {sorted(clash)}")

        @wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            return func(*args, **kwargs)

        wrapper.__signature__ = sig.replace(parameters=own + extra)  # type: ignore[attr-defined]
        return wrapper  # type: ignore[return-value]

    return deco


def mission_values(opts: dict[str, Any]) -> dict[str, float | None]:
    """The field-value overrides among a command's options (those it declares)."""
    return {k: opts[k] for k in MISSION_VALUES if k in opts}


def defaults(*groups: tuple[inspect.Parameter, ...]) -> dict[str, Any]:
    """The groups' option values when none is given on the command line."""
    return {p.name: p.default for g in groups for p in g}
