"""A fleet as missions: per vehicle its altitude layer and its sortie missions, the takeoffs
sequenced and the separation checked (plan/deconflict.py), the makespan by the flight-time model."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gcs_planner.errors import OptionError, PlanningError
from gcs_planner.mission.build import build_mission
from gcs_planner.mission.items import Dialect, Mission, MissionOptions
from gcs_planner.mission.sorties import RETRIES, mission_time_s, stop_rule, usable_s
from gcs_planner.plan.deconflict import SEPARATION_M, Deconfliction, deconflict, layers, timeline
from gcs_planner.plan.fleet_plans import FleetPlan, plan_fleet
from gcs_planner.plan.flight_time import VehicleLimits
from gcs_planner.plan.georoute import GeoRoute
from gcs_planner.plan.pipeline import Planned
from gcs_planner.route import RouteOptions


@dataclass(frozen=True, eq=False)
class FleetMissions:
    """Per vehicle (1..K): its sorties' routes (at its layer), missions and model times."""

    routes: tuple[tuple[GeoRoute, ...], ...]
    missions: tuple[tuple[Mission, ...], ...]
    times_s: tuple[tuple[float, ...], ...]
    lengths_m: tuple[tuple[float, ...], ...]
    deconfliction: Deconfliction
    plan: FleetPlan
    endurance_s: float | None
    reserve_pct: float

    @property
    def makespan_s(self) -> float:
        """Until the last vehicle is down: its takeoff delay, its sorties, the battery changes."""
        from gcs_planner.plan.deconflict import BATTERY_CHANGE_S

        return max(
            off + sum(ts) + BATTERY_CHANGE_S * (len(ts) - 1)
            for off, ts in zip(self.deconfliction.takeoff_at_s, self.times_s, strict=True)
        )

    def route_tags(self) -> list[dict[str, int]]:
        """Per route in flying order (vehicle by vehicle): its vehicle and, when any vehicle flies
        sorties, its sortie."""
        many = any(len(rs) > 1 for rs in self.routes)
        return [
            {"vehicle": v, "sortie": s} if many else {"vehicle": v}
            for v, rs in enumerate(self.routes, 1)
            for s in range(1, len(rs) + 1)
        ]

    def route_labels(self) -> list[str]:
        """'vehicle 2' or 'vehicle 2 sortie 3' per route, as `route_tags` orders them."""
        return [" ".join(f"{k} {v}" for k, v in tag.items()) for tag in self.route_tags()]

    def file_names(self, stem: str = "mission", suffix: str = ".plan") -> list[str]:
        """mission-v<k>.plan per vehicle, or mission-v<k>-<s>.plan when any vehicle flies sorties."""
        many = any(len(m) > 1 for m in self.missions)
        return [
            f"{stem}-v{v}-{s}{suffix}" if many else f"{stem}-v{v}{suffix}"
            for v, ms in enumerate(self.missions, 1)
            for s in range(1, len(ms) + 1)
        ]


def plan_fleet_missions(
    planned: Planned,
    options: MissionOptions,
    autopilot: Dialect,
    vehicles: int,
    endurance_s: float | None = None,
    reserve_pct: float = 20.0,
    path_planner: str = "visibility",
    route_options: RouteOptions | None = None,
) -> FleetMissions:
    """K vehicles from the start together, the last landing as early as the model finds."""
    if options.end == "loiter":
        raise OptionError("--end loiter: a fleet's vehicles must come down; use rtl or land")
    limits = VehicleLimits(autopilot)
    rule = stop_rule(planned.route, options, autopilot, limits)
    budget = None if endurance_s is None else usable_s(endurance_s, reserve_pct)
    target = budget
    for _ in range(RETRIES + 1):  # a higher layer climbs and descends longer: re-split if over
        fp = plan_fleet(planned, rule, vehicles, target, path_planner, route_options)
        alts = layers(planned.route.altitude_m, len(fp.routes))
        routes = tuple(
            tuple(dataclasses.replace(r, altitude_m=alt) for r in rs)
            for rs, alt in zip(fp.routes, alts, strict=True)
        )
        missions = tuple(tuple(build_mission(r, options, autopilot) for r in rs) for rs in routes)
        times = tuple(tuple(mission_time_s(m, limits) for m in ms) for ms in missions)
        excess = 0.0 if budget is None else max(t for ts in times for t in ts) - budget
        if excess <= 0 or target is None:
            break
        target -= excess + 1.0
    else:
        raise PlanningError(
            f"the fleet's sorties fly longer than the {budget:.0f} s budget after {RETRIES} re-splits"
        )
    lines = [
        timeline([(p.path, p.visit_vertex) for p in plans], alt, planned.route.speed_m_s, rule.hold_s, limits)
        for plans, alt in zip(fp.plans, alts, strict=True)
    ]
    up = limits.get("WPNAV_SPEED_UP") / 100.0 if autopilot == "ardupilot" else limits.get("MPC_Z_V_AUTO_UP")
    gap = alts[-1] / up + 2 * SEPARATION_M / planned.route.speed_m_s
    dec = deconflict(lines, alts, gap)
    lengths = tuple(tuple(p.length_m for p in plans) for plans in fp.plans)
    return FleetMissions(routes, missions, times, lengths, dec, fp, endurance_s, reserve_pct)
