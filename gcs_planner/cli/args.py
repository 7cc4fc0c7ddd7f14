"""From a command's options to the values the stages take: option checks, then one planning path
for plan, export and upload. No planning here; the pipeline is gcs_planner.plan.pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gcs_planner.cli.options import mission_values


def load_scene(field: Path, fix: bool, **overrides: float | None):
    """Read, validate and project a field with the CLI's overrides: the same path for every command."""
    from gcs_planner.field.geojson import load_field
    from gcs_planner.field.scene import build_scene

    fld = load_field(field, fix=fix)
    mission = fld.mission.overridden(**overrides)
    return fld, build_scene(fld, mission)


def check_options(opts: dict[str, Any]) -> None:
    """Every planning and mission-value option a command takes, before any work starts."""
    from gcs_planner.cli import checks
    from gcs_planner.field.geojson import MissionParams

    if "seed" in opts:
        checks.planning(opts)
    if "endurance_s" in opts:
        checks.sorties(opts)
    if "vehicles" in opts:
        checks.fleet(opts)
    MissionParams().overridden(**mission_values(opts))


def plan_options(opts: dict[str, Any]):
    """PlanOptions from a command's route-GA options and --d-weight (checked)."""
    from gcs_planner.cli import checks
    from gcs_planner.plan.planner import PlanOptions
    from gcs_planner.route import RouteOptions

    checks.planning(opts)
    seed, time_limit_s, path_planner = opts["seed"], opts["time_limit_s"], opts["path_planner"]
    d_weight = opts["d_weight"]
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
        path_planner=path_planner,
        d_weight=1.0 if d_weight is None else d_weight,
        route=route,
    )


def mission_options(
    hold_s: float,
    acceptance_radius_m: float | None,
    end: str,
    camera: str,
    gimbal_pitch_deg: float | None,
    fence: bool,
    autopilot: str,
):
    from gcs_planner.cli import checks
    from gcs_planner.errors import OptionError
    from gcs_planner.mission import MissionOptions

    checks.mission_build(
        {
            "hold_s": hold_s,
            "acceptance_radius_m": acceptance_radius_m,
            "end": end,
            "camera": camera,
            "gimbal_pitch_deg": gimbal_pitch_deg,
        }
    )
    if autopilot not in ("px4", "ardupilot"):
        raise OptionError(f"--autopilot: {autopilot!r} is not one of px4, ardupilot")
    try:
        return MissionOptions(
            hold_s=hold_s,
            acceptance_radius_m=acceptance_radius_m,
            end=end,  # type: ignore[arg-type]
            camera=camera,  # type: ignore[arg-type]
            gimbal_pitch_deg=gimbal_pitch_deg,
            fence=fence,
        )
    except OptionError as exc:
        raise OptionError(f"mission option: {exc}") from None


def plan_from_args(field: Path, args: dict[str, Any], only: list[str] | None = None, start: Any = None):
    """Plan a field from a command's planning options (its `locals()`): one path for plan, export,
    upload; `only`: plan these checkpoints of the field (resume)."""
    from gcs_planner.plan.pipeline import plan_field

    options = plan_options(args)
    return plan_field(
        field,
        options,
        only=only,
        start=start,
        fix=args["fix"],
        pick=args["pick"],
        max_coverage_loss=args["max_coverage_loss"],
        sweep_weight=args["d_weight"] is None,
        strict=args["strict"],
        **mission_values(args),
    )


def echo_warnings(warnings: tuple[str, ...] | list[str]) -> None:
    """The field's warnings, worded as `validate` words them, on stderr."""
    import typer

    for line in warnings:
        typer.echo(f"warning: {line}", err=True)


def mission_from_args(args: dict[str, Any], autopilot: str):
    """MissionOptions from a command's mission-building options (its `locals()`)."""
    return mission_options(
        args["hold_s"],
        args["acceptance_radius_m"],
        args["end"],
        args["camera"],
        args["gimbal_pitch_deg"],
        args["fence"],
        autopilot,
    )


def fleet_from_args(planned, mopts, autopilot: str, opts: dict[str, Any]):
    """The fleet's missions when --vehicles is above 1 (else None)."""
    if opts.get("vehicles", 1) <= 1:
        return None
    from gcs_planner.mission.fleet import plan_fleet_missions

    return plan_fleet_missions(
        planned,
        mopts,
        autopilot,  # type: ignore[arg-type]
        opts["vehicles"],
        opts["endurance_s"],
        opts["reserve_pct"],
        opts["path_planner"],
    )


def sorties_from_args(planned, mopts, autopilot: str, opts: dict[str, Any]):
    """The sortie missions when --endurance-s is given (else None): one mission when it all fits."""
    if opts.get("endurance_s") is None:
        return None
    from gcs_planner.mission.sorties import plan_sortie_missions

    return plan_sortie_missions(
        planned,
        mopts,
        autopilot,  # type: ignore[arg-type]
        opts["endurance_s"],
        opts["reserve_pct"],
        opts["path_planner"],
    )
