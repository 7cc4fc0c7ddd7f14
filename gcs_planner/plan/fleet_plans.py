"""A planned field flown by K vehicles: min-max routes (fleet.py), each a Plan, safety-checked.

Each vehicle flies the start -> its checkpoints -> the tour's end; with a battery budget its route
is split into sorties the way one vehicle's is (sorties.py). Deconfliction is by altitude layer
and sequenced takeoffs (deconflict.py). Times: the flight-time model (sortie_time.py), vehicle s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from gcs_planner.field.nodes import node_points
from gcs_planner.path.legs import Legs
from gcs_planner.plan.fleet import improve_minmax, split_minmax
from gcs_planner.plan.flyable import flyable
from gcs_planner.plan.georoute import GeoRoute, to_georoute
from gcs_planner.plan.pipeline import Planned
from gcs_planner.plan.planner import Plan
from gcs_planner.plan.sortie_plans import (
    _check_reach,
    _near,
    _reorderer,
    ensure_safe_sorties,
    leg_table,
    sortie_subplan,
)
from gcs_planner.plan.sortie_time import SortieTimes, StopRule
from gcs_planner.plan.sorties import improve, sortie_cost, split_tour
from gcs_planner.route import RouteOptions


@dataclass(frozen=True, eq=False)
class FleetPlan:
    """Per vehicle (1..K) its sorties in flying order (one sortie without a battery budget)."""

    plans: tuple[tuple[Plan, ...], ...]
    routes: tuple[tuple[GeoRoute, ...], ...]
    times_s: tuple[tuple[float, ...], ...]
    elapsed_s: float

    @property
    def vehicle_s(self) -> tuple[float, ...]:
        return tuple(sum(t) for t in self.times_s)


def plan_fleet(
    planned: Planned,
    rule: StopRule,
    vehicles: int,
    budget_s: float | None = None,
    path_planner: str = "visibility",
    route_options: RouteOptions | None = None,
    legs: Legs | None = None,
) -> FleetPlan:
    """K routes minimising the longest; each within `budget_s` per sortie when given."""
    t0 = time.perf_counter()
    plan = planned.plan
    legs = legs or leg_table(planned, path_planner)
    _, finish, first = node_points(plan.scene, plan.visit_xy)
    times = SortieTimes(legs, finish, first, rule)
    tour = [int(i) + first for i in plan.order]
    if budget_s is not None:
        _check_reach(plan, times, tour, budget_s, finish, first)
    near = _near(legs, tour)
    reorder = _reorderer(times, route_options or RouteOptions(), finish)
    routes = split_minmax(tour, times, vehicles, 0, finish)
    routes = improve_minmax(routes, times, near, reorder, 0, finish)
    plans, geo, secs = [], [], []
    for seq in routes:
        sorties = [seq]
        if budget_s is not None and sortie_cost(seq, times, 0, finish) > budget_s:
            sorties = split_tour(seq, times, budget_s, 0, finish)
            sorties = improve(sorties, times, budget_s, {c: near[c] for c in seq}, reorder, 0, finish)
        ends = [finish if k == len(sorties) - 1 else 0 for k in range(len(sorties))]
        subs = tuple(
            flyable(sortie_subplan(plan, legs, s, e, first)) for s, e in zip(sorties, ends, strict=True)
        )
        plans.append(subs)
        geo.append(tuple(to_georoute(p, uncoverable=planned.route.uncoverable) for p in subs))
        secs.append(tuple(sortie_cost(s, times, 0, e) for s, e in zip(sorties, ends, strict=True)))
    ensure_safe_sorties([r for v in geo for r in v], planned)
    return FleetPlan(tuple(plans), tuple(geo), tuple(secs), time.perf_counter() - t0)
