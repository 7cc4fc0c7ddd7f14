"""Sorties as missions: one Mission per battery, each within the usable endurance.

The split (plan/sortie_plans.py) prices legs on the planned polylines; the missions fly the
flyable (coarsened) paths, so every sortie's mission is estimated again by the flight-time model
from its own items. A sortie over the budget (it has never happened on the bundled fields) shrinks
the budget by the excess and the split runs again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from gcs_planner.errors import OptionError, PlanningError
from gcs_planner.mission.build import build_mission, waypoint_hold_s
from gcs_planner.mission.flight_profile import flight_profile
from gcs_planner.mission.items import DEFAULT_ACCEPTANCE_M, Dialect, Mission, MissionOptions
from gcs_planner.plan.flight_time import VehicleLimits, estimate
from gcs_planner.plan.georoute import GeoRoute
from gcs_planner.plan.pipeline import Planned
from gcs_planner.plan.sortie_plans import SortiePlan, plan_sorties
from gcs_planner.plan.sortie_time import StopRule
from gcs_planner.route import RouteOptions

RETRIES = 3
DEFAULT_RESERVE_PCT = 20.0


@dataclass(frozen=True, eq=False)
class SortieMissions:
    """The missions to fly in order; `split` is None when the whole mission fits one battery."""

    missions: tuple[Mission, ...]
    routes: tuple[GeoRoute, ...]
    times_s: tuple[float, ...]  # arm -> disarm of each mission by the model, vehicle seconds
    lengths_m: tuple[float, ...]  # each sortie's path
    whole_s: float  # the unsplit mission, same model
    endurance_s: float
    reserve_pct: float
    split: SortiePlan | None

    @property
    def budget_s(self) -> float:
        return usable_s(self.endurance_s, self.reserve_pct)


def usable_s(endurance_s: float, reserve_pct: float) -> float:
    """The flight time a sortie may take: the endurance less the reserve."""
    return endurance_s * (1.0 - reserve_pct / 100.0)


def mission_time_s(mission: Mission, limits: VehicleLimits | None = None) -> float:
    """Arm -> disarm of `mission` by the flight-time model (the dialect's defaults unless given)."""
    limits = limits or VehicleLimits(mission.dialect)
    return estimate(flight_profile(mission, limits), limits).total_s


def stop_rule(
    route: GeoRoute, options: MissionOptions, autopilot: Dialect, limits: VehicleLimits
) -> StopRule:
    """What the model needs of the mission options, written as build_mission writes them."""
    accept = 0.0 if autopilot == "ardupilot" else (options.acceptance_radius_m or DEFAULT_ACCEPTANCE_M)
    return StopRule(
        limits=limits,
        altitude_m=route.altitude_m,
        speed_m_s=route.speed_m_s,
        hold_s=waypoint_hold_s(options, autopilot),
        accept_m=accept,
        end="land" if options.end == "land" else "rtl",
    )


def plan_sortie_missions(
    planned: Planned,
    options: MissionOptions,
    autopilot: Dialect,
    endurance_s: float,
    reserve_pct: float = DEFAULT_RESERVE_PCT,
    path_planner: str = "visibility",
    limits: VehicleLimits | None = None,
    route_options: RouteOptions | None = None,
) -> SortieMissions:
    """The whole mission when it fits `endurance_s` less the reserve, else one mission per sortie."""
    if options.end == "loiter":
        raise OptionError("--end loiter: a sortie must come down for its battery change; use rtl or land")
    limits = limits or VehicleLimits(autopilot)
    # the time needs the items only: the fence (a fit of every obstacle) waits until it is kept
    whole_s = mission_time_s(build_mission(planned.route, replace(options, fence=False), autopilot), limits)
    budget = usable_s(endurance_s, reserve_pct)
    if whole_s <= budget:
        return SortieMissions(
            (build_mission(planned.route, options, autopilot),),
            (planned.route,),
            (whole_s,),
            (planned.plan.length_m,),
            whole_s,
            endurance_s,
            reserve_pct,
            None,
        )
    rule = stop_rule(planned.route, options, autopilot, limits)
    target = budget
    for _ in range(RETRIES + 1):
        split = plan_sorties(planned, rule, target, path_planner, route_options)
        missions = tuple(build_mission(r, options, autopilot) for r in split.routes)
        times = tuple(mission_time_s(m, limits) for m in missions)
        excess = max(times) - budget
        if excess <= 0 and len(missions) == 1:  # one sortie after all: the tour, re-ordered to fit
            return SortieMissions(
                missions,
                split.routes,
                times,
                (split.plans[0].length_m,),
                whole_s,
                endurance_s,
                reserve_pct,
                None,
            )
        if excess <= 0:
            lengths = tuple(p.length_m for p in split.plans)
            return SortieMissions(
                missions, split.routes, times, lengths, whole_s, endurance_s, reserve_pct, split
            )
        target -= excess + 1.0
        if not math.isfinite(target) or target <= 0:
            break
    raise PlanningError(
        f"the sorties' missions fly longer than the {budget:.0f} s budget even after {RETRIES} re-splits"
    )
