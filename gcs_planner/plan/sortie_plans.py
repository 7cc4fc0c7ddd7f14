"""A planned field as sorties: the tool's tour split by the flight-time model, each sortie a Plan.

Route first (the pipeline's tour, the giant tour), then the exact split of that tour (sorties.py,
both directions tried), then moves between sorties and each sortie's order re-optimised by the
Route Planner on the time matrix. Each sortie becomes a Plan of its own on the scene cut down to
its checkpoints (start -> checkpoints -> start; the last ends at the finish), made flyable,
converted to lat/lon and re-checked by the safety check like any route.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, replace

import numpy as np

from gcs_planner.errors import PlanningError, SafetyError
from gcs_planner.field.nodes import node_points
from gcs_planner.path.legs import LegCache, Legs, compute_legs
from gcs_planner.plan.flyable import flyable
from gcs_planner.plan.georoute import GeoRoute, to_georoute
from gcs_planner.plan.pipeline import Planned
from gcs_planner.plan.planner import Plan
from gcs_planner.plan.safety import check_route
from gcs_planner.plan.sortie_time import SortieTimes, StopRule
from gcs_planner.plan.sorties import improve, sortie_cost, split_tour, too_long
from gcs_planner.route import RouteOptions, solve_route

NEIGHBOURS = 8  # checkpoints a relocation or swap may move next to
# generations without a better order before a sortie's re-ordering stops (unless the options set
# one): a sortie of a few dozen checkpoints, started from a good order, settles within a few; on the
# estate 60, 150, 300 and the default (500) give the same sorties, 2.7 s -> 1.6 s; 30 gives the same
# sorties as 60 on the estate and the generated 300-checkpoint field (7 endurances and dialects) and
# fleets of 2-4 within 0.25 % of their makespan (one of 12 longer, two 1 s shorter), re-orders 40 %
# faster (0.16 -> 0.10 s of the estate's sorties); 20 gives the same sorties as 30 (the estate and
# the 300-checkpoint field, both dialects, 600-2400 s endurance) and the same makespans of fleets of
# 2 and 3 (two non-critical vehicles of the 12 within 1.7 s); 15 moves two makespans by 0.8 s and
# 3.6 s
REORDER_STALL = 20


@dataclass(frozen=True, eq=False)
class SortiePlan:
    """The sorties in flying order; times by the model on the planned legs, vehicle seconds."""

    plans: tuple[Plan, ...]
    routes: tuple[GeoRoute, ...]
    times_s: tuple[float, ...]
    single_tour_s: float  # the pipeline's tour flown as one mission, same model
    budget_s: float
    elapsed_s: float

    @property
    def names(self) -> tuple[tuple[str, ...], ...]:
        return tuple(tuple(v.name for v in r.visits) for r in self.routes)


def leg_table(planned: Planned, path_planner: str = "visibility", cache: LegCache | None = None) -> Legs:
    """The obstacle-aware legs between start, finish and the visited points of the plan (the
    pipeline's leg cache makes this a look-up)."""
    plan = planned.plan
    points = node_points(plan.scene, plan.visit_xy)[0]
    if cache is None and planned.cache is not None:
        cache = planned.cache.legs
    return compute_legs(plan.scene, plan.grid, points, path_planner, cache=cache)  # type: ignore[arg-type]


def plan_sorties(
    planned: Planned,
    rule: StopRule,
    budget_s: float,
    path_planner: str = "visibility",
    route_options: RouteOptions | None = None,
    legs: Legs | None = None,
) -> SortiePlan:
    """Split the planned tour into sorties each within `budget_s`, minimising the total time.
    `legs`: the plan's leg table when the caller has it (else `leg_table`)."""
    t0 = time.perf_counter()
    plan = planned.plan
    legs = legs or leg_table(planned, path_planner)
    _, finish, first = node_points(plan.scene, plan.visit_xy)
    times = SortieTimes(legs, finish, first, rule)
    tour = [int(i) + first for i in plan.order]
    _check_reach(plan, times, tour, budget_s, finish, first)
    single = times.sortie([0, *tour, finish])
    splits = []
    for giant in (tour, tour[::-1]) if finish == 0 else (tour,):
        try:
            splits.append(split_tour(giant, times, budget_s, 0, finish))
        except PlanningError:
            continue
    if not splits:
        far = too_long(tour, times, budget_s, 0, 0)
        names = ", ".join(repr(plan.scene.names[c - first]) for c in far[:5])
        raise PlanningError(
            f"checkpoints {names}{' ...' if len(far) > 5 else ''} can only be flown on the way to the "
            f"finish, and one sortie of {budget_s:.0f} s cannot hold them all"
        )
    sorties = min(splits, key=lambda s: _total(s, times, finish))
    near = _near(legs, tour)
    ropts = route_options or RouteOptions()
    sorties = improve(
        sorties, times, budget_s, near, _reorderer(times, ropts, finish), 0, finish, floor=times.floor
    )
    plans, routes, secs = [], [], []
    for k, seq in enumerate(sorties):
        end = finish if k == len(sorties) - 1 else 0
        sub = flyable(sortie_subplan(plan, legs, seq, end, first))
        plans.append(sub)
        routes.append(to_georoute(sub, uncoverable=planned.route.uncoverable))
        secs.append(sortie_cost(seq, times, 0, end))
    ensure_safe_sorties(routes, planned)
    return SortiePlan(tuple(plans), tuple(routes), tuple(secs), single, budget_s, time.perf_counter() - t0)


def _check_reach(
    plan: Plan, times: SortieTimes, tour: list[int], budget_s: float, finish: int, first: int
) -> None:
    """A checkpoint whose out-and-back alone exceeds the budget is a user error, named."""
    bad = too_long(tour, times, budget_s, 0, finish)
    if bad:
        c = bad[0]
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise PlanningError(
            f"checkpoint {plan.scene.names[c - first]!r}{more} cannot be flown in one sortie: out and "
            f"back take {times(0, c) + times(c, 0):.0f} s, more than the {budget_s:.0f} s a battery allows "
            "(--endurance-s less --reserve-pct)"
        )


def _total(sorties: list[list[int]], t: SortieTimes, finish: int) -> float:
    return sum(sortie_cost(s, t, 0, finish if k == len(sorties) - 1 else 0) for k, s in enumerate(sorties))


def _near(legs: Legs, tour: list[int]) -> dict[int, list[int]]:
    nodes = np.array(tour, dtype=np.int64)
    if len(nodes) < 2:
        return {}
    d = legs.dist[np.ix_(nodes, nodes)].copy()
    np.fill_diagonal(d, np.inf)
    k = min(NEIGHBOURS, len(nodes) - 1)
    idx = np.argsort(d, axis=1)[:, :k]
    return {int(nodes[i]): [int(nodes[j]) for j in idx[i]] for i in range(len(nodes))}


def _reorderer(times: SortieTimes, options: RouteOptions, finish: int):
    """Re-optimise one sortie's order with the Route Planner on its leg lengths; the exact,
    asymmetric time decides the direction (and `improve` whether the order is kept). Lengths and not
    the time matrix: a stop-to-stop leg flies length / speed plus a constant every order pays once
    per leg, so the two rank orders alike but for corners and legs too short to reach the speed --
    and the time matrix prices every pair of the sortie (its polylines and the model), where the
    route needs only its own legs."""

    options = replace(options, stall_generations=options.stall_generations or REORDER_STALL)

    def reorder(seq: list[int], end: int) -> list[int]:
        nodes = [0, *seq] + ([end] if end != 0 else [])
        idx = np.array(nodes, dtype=np.int64)
        m = times.legs.dist[np.ix_(idx, idx)]
        route = solve_route(0.5 * (m + m.T), 0, len(nodes) - 1 if end != 0 else 0, options)
        order = [nodes[i] for i in route.order[1:-1]]
        cands = [order] if end != 0 else [order, order[::-1]]
        return min(cands, key=lambda s: sortie_cost(s, times, 0, end))

    return reorder


def sortie_subplan(plan: Plan, legs: Legs, seq: list[int], end: int, first: int) -> Plan:
    """One sortie as a Plan on the scene cut down to its checkpoints, in visiting order; a sortie
    that ends at home (end node 0) has no finish of its own."""
    idx = np.array([c - first for c in seq], dtype=np.int64)
    scene = plan.scene
    fld = scene.field
    home = end == 0
    sub_scene = replace(
        scene,
        points=scene.points[idx],
        names=tuple(scene.names[i] for i in idx),
        radii=scene.radii[idx],
        finish=scene.start if home else scene.finish,
        finish_is_start=True if home else scene.finish_is_start,
        field=replace(
            fld, checkpoints=tuple(fld.checkpoints[i] for i in idx), finish=None if home else fld.finish
        ),
    )
    nodes = [0, *seq, end]
    pieces = [legs.points[0][None]]
    vertex = []
    count = 1
    for a, b in itertools.pairwise(nodes):
        leg = legs.path(a, b)
        pieces.append(leg[1:])
        count += len(leg) - 1
        if b >= first:
            vertex.append(count - 1)
    path = np.vstack(pieces)
    visit = plan.visit_xy[idx]
    pts = np.vstack([scene.start[None], visit, sub_scene.finish[None]])
    return replace(
        plan,
        scene=sub_scene,
        order=np.arange(len(idx), dtype=np.int64),
        visit_xy=visit,
        relocated=plan.relocated[idx],
        widened=plan.widened[idx],
        offset_m=plan.offset_m[idx],
        coverage_loss_pct=plan.coverage_loss_pct[idx],
        path=path,
        visit_vertex=np.array(vertex, dtype=np.int64),
        length_m=float(np.hypot(*np.diff(path, axis=0).T).sum()),
        straight_line_tour_m=float(np.hypot(*np.diff(pts, axis=0).T).sum()),
        straight_line_order=np.arange(len(idx), dtype=np.int64),
        paper_mode_length_m=None,
    )


def ensure_safe_sorties(routes: list[GeoRoute], planned: Planned) -> None:
    """Every sortie passes the safety check against the field file, and together they visit every
    checkpoint the plan flies exactly once (SafetyError, a bug, otherwise)."""
    fld, margin = planned.field, planned.plan.scene.mission.safety_margin_m
    problems: list[str] = []
    seen: list[str] = []
    for k, route in enumerate(routes, 1):
        names = [v.name for v in route.visits]
        seen += names
        report = check_route(route, fld, margin, expected=names)
        problems += [f"sortie {k}: {v}" for v in report.violations]
    skipped = {u.name for u in planned.route.uncoverable}
    expected = sorted(c.name for c in fld.checkpoints if c.name not in skipped)
    if sorted(seen) != expected:
        problems.append("the sorties do not visit every checkpoint exactly once")
    if problems:
        raise SafetyError("safety check failed (this is a bug; nothing was written): " + "; ".join(problems))
