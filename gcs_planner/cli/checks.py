"""Option checks, run before any work starts: a bad value costs the user no planning time.

Each message names the option as typed (`--d-weight`) and says what is wrong. The stages check
their own inputs again (RouteOptions, MissionOptions, MissionParams); these checks exist so the
CLI fails first, with the flag's name, for every value a user can type: inf, nan, negatives,
numbers too large for the memory they would allocate.
"""

from __future__ import annotations

import math
from typing import Any

from gcs_planner.errors import OptionError

MAX_TIME_LIMIT_S = 86_400.0  # a day: a cap beyond that caps nothing
MAX_POPULATION = 10_000  # x n nodes x 16 bytes: 48 MB at 300 checkpoints
MAX_STALL_GENERATIONS = 10_000_000
MAX_SEED = 2**32 - 1  # numpy and the numba kernels seed with 32 bits
MAX_R_STEPS = 1_000
MAX_WEIGHTS = 100
MAX_WORKERS = 256


def number(flag: str, value: float, low: float, high: float, low_open: bool = False) -> None:
    """A finite float within [low, high] (or (low, high] with `low_open`)."""
    if not math.isfinite(value):
        raise OptionError(f"{flag}: must be a finite number, got {value}")
    if value < low or (low_open and value == low) or value > high:
        bracket = "(" if low_open else "["
        raise OptionError(f"{flag}: {value:g} is outside {bracket}{low:g}, {high:g}]")


def integer(flag: str, value: int, low: int, high: int) -> None:
    if not low <= value <= high:
        shown = str(value) if abs(value) < 10**30 else f"a {len(str(abs(value)))}-digit number"
        raise OptionError(f"{flag}: {shown} is outside [{low}, {high}]")


def pick_rule(rule: str) -> None:
    """--pick: knee, shortest, min-loss or weight=W with W in [0, 1]."""
    from gcs_planner.coverage.pareto import check_rule

    check_rule(rule)


def planning(opts: dict[str, Any]) -> None:
    """The route-GA, path-planner and picking options shared by plan, export, upload and pareto."""
    integer("--seed", opts["seed"], 0, MAX_SEED)
    number("--time-limit-s", opts["time_limit_s"], 0.0, MAX_TIME_LIMIT_S, low_open=True)
    if opts["path_planner"] not in ("grid", "visibility"):
        raise OptionError(f"--path-planner: {opts['path_planner']!r} is not one of grid, visibility")
    integer("--group-size", opts["group_size"], 2, MAX_POPULATION)
    integer("--population", opts["population"], opts["group_size"], MAX_POPULATION)
    if opts["population"] % opts["group_size"]:
        raise OptionError(
            f"--population: {opts['population']} is not a multiple of --group-size {opts['group_size']}"
        )
    if opts["stall_generations"] is not None:
        integer("--stall-generations", opts["stall_generations"], 1, MAX_STALL_GENERATIONS)
    if opts.get("d_weight") is not None:
        number("--d-weight", opts["d_weight"], 0.0, 1e6)
    if "pick" in opts:
        pick_rule(opts["pick"])
    if opts.get("max_coverage_loss") is not None:
        number("--max-coverage-loss", opts["max_coverage_loss"], 0.0, 100.0)


def mission_build(opts: dict[str, Any]) -> None:
    """--hold-s, --acceptance-radius-m, --end, --camera, --gimbal-pitch-deg (plan, export, upload)."""
    number("--hold-s", opts["hold_s"], 0.0, 3600.0)
    if opts["acceptance_radius_m"] is not None:  # None: the vehicle's own radius
        number("--acceptance-radius-m", opts["acceptance_radius_m"], 0.0, 100.0, low_open=True)
    if opts["end"] not in ("auto", "rtl", "land", "loiter"):
        raise OptionError(f"--end: {opts['end']!r} is not one of auto, rtl, land, loiter")
    if opts["camera"] not in ("none", "photo"):
        raise OptionError(f"--camera: {opts['camera']!r} is not one of none, photo")
    if opts["gimbal_pitch_deg"] is not None:
        number("--gimbal-pitch-deg", opts["gimbal_pitch_deg"], -90.0, 90.0)


def pareto_sweep(r_max_m: float | None, r_steps: int, weights: str, workers: int | None) -> tuple[float, ...]:
    """pareto's own options; returns the weights parsed (empty: the default set)."""
    if r_max_m is not None:
        number("--r-max-m", r_max_m, 0.0, 1000.0)
    integer("--r-steps", r_steps, 1, MAX_R_STEPS)
    if workers is not None:
        integer("--workers", workers, 1, MAX_WORKERS)
    if not weights.strip():
        return ()
    try:
        parsed = tuple(float(w) for w in weights.split(","))
    except ValueError:
        raise OptionError(f"--weights: {weights!r} is not a comma-separated list of numbers") from None
    if len(parsed) > MAX_WEIGHTS:
        raise OptionError(f"--weights: {len(parsed)} weights, at most {MAX_WEIGHTS}")
    for w in parsed:
        if not (math.isfinite(w) and 0 <= w <= 1e6):
            raise OptionError(f"--weights: each weight must be a finite number in [0, 1e6], got {w:g}")
    return parsed


MAX_ENDURANCE_S = 86_400.0


MAX_VEHICLES = 32


def fleet(opts: dict[str, Any]) -> None:
    integer("--vehicles", opts["vehicles"], 1, MAX_VEHICLES)


def sorties(opts: dict[str, Any]) -> None:
    """--endurance-s (positive, at most a day) and --reserve-pct (in [0, 100))."""
    number("--reserve-pct", opts["reserve_pct"], 0.0, 100.0)
    if opts["reserve_pct"] >= 100.0:
        raise OptionError(
            f"--reserve-pct: {opts['reserve_pct']:g} is outside [0, 100): nothing would be left to fly"
        )
    if opts["endurance_s"] is not None:
        number("--endurance-s", opts["endurance_s"], 0.0, MAX_ENDURANCE_S, low_open=True)
