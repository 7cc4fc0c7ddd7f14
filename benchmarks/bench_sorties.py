"""Sorties and fleets on the bundled estate (300 checkpoints, 32 km): the issue's targets.

    python benchmarks/bench_sorties.py [--endurance-s 1500] [--vehicles 4]

Sorties (25-minute batteries, 20 % reserve: 1200 s usable per sortie):
- total flight time against the single tour plus the trips home it cannot avoid: the tool's tour
  cut at the best places (the exact DP split of that tour, before any move) -- within 3 %;
- number of sorties against ceil(total / usable) -- at most one more;
- against an independent floor: the Held-Karp-style lower bound of plan/sortie_bound.py on any
  set of that many sorties over the same leg times (no tour of the tool's in it);
- planning time (the route, then the sorties and their missions) against the single-tour plan
  (the route and its one mission, as `plan` makes them), each repeat's ratio and their median --
  at most 1.5x; `--cli` also times the
  whole `gcs-plan plan` command with and without --endurance-s.
Fleet of 4 (no endurance): makespan against the best the tool finds with no time limit (the
route GA with 10x its stall budget and no cap) -- within 5 %.
Times are the flight-time model's (PX4 defaults, arm to disarm), vehicle seconds; planning times
wall seconds on this machine.
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gcs_planner.field.nodes import node_points  # noqa: E402
from gcs_planner.mission import MissionOptions, build_mission  # noqa: E402
from gcs_planner.mission.fleet import plan_fleet_missions  # noqa: E402
from gcs_planner.mission.sorties import plan_sortie_missions, stop_rule, usable_s  # noqa: E402
from gcs_planner.plan.flight_time import VehicleLimits  # noqa: E402
from gcs_planner.plan.pipeline import plan_field  # noqa: E402
from gcs_planner.plan.planner import PlanOptions  # noqa: E402
from gcs_planner.plan.sortie_bound import sortie_lower_bound  # noqa: E402
from gcs_planner.plan.sortie_plans import leg_table  # noqa: E402
from gcs_planner.plan.sortie_time import SortieTimes  # noqa: E402
from gcs_planner.plan.sorties import sortie_cost, split_tour  # noqa: E402
from gcs_planner.route import RouteOptions  # noqa: E402


def met(ok: bool) -> str:
    return "MET" if ok else "NOT MET"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--field", default=str(ROOT / "missions" / "estate.geojson"))
    ap.add_argument("--endurance-s", type=float, default=1500.0)
    ap.add_argument("--reserve-pct", type=float, default=20.0)
    ap.add_argument("--vehicles", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cli", action="store_true", help="also time the whole `plan` command both ways")
    args = ap.parse_args()
    field = Path(args.field)
    opts = MissionOptions()
    # the single-tour plan as `plan` makes it: the route and its one mission (fence included);
    # each figure the median of --repeats runs (the machine is shared)
    plan_runs, single_runs, sortie_runs = [], [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        planned = plan_field(field, PlanOptions())
        plan_runs.append(time.perf_counter() - t0)
        build_mission(planned.route, opts, "px4")
        single_runs.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        sm = plan_sortie_missions(planned, opts, "px4", args.endurance_s, args.reserve_pct)
        sortie_runs.append(time.perf_counter() - t0)
    plan_s, single_s, sortie_s = (statistics.median(r) for r in (plan_runs, single_runs, sortie_runs))
    print(
        f"{field.name}: {len(planned.plan.order)} checkpoints, path {planned.plan.length_m:.0f} m, "
        f"plan {plan_s:.2f} s"
    )

    usable = usable_s(args.endurance_s, args.reserve_pct)
    total = sum(sm.times_s)
    # the reference: the single tour cut at its best places, priced by the same model
    legs = leg_table(planned)
    _, finish, first = node_points(planned.plan.scene, planned.plan.visit_xy)
    rule = stop_rule(planned.route, opts, "px4", VehicleLimits("px4"))
    times = SortieTimes(legs, finish, first, rule)
    tour = [int(i) + first for i in planned.plan.order]
    budget = sm.split.budget_s if sm.split else usable
    cut = split_tour(tour, times, budget, 0, finish)
    reference = sum(sortie_cost(s, times, 0, finish if k == len(cut) - 1 else 0) for k, s in enumerate(cut))
    planned_total = sum(sm.split.times_s) if sm.split else total  # same basis as the reference
    bound = math.ceil(total / usable)
    print(
        f"\nsorties, endurance {args.endurance_s:g} s, reserve {args.reserve_pct:g} % ({usable:.0f} s usable)"
    )
    print(f"  single tour as one mission          {sm.whole_s:8.0f} s")
    print(f"  tour + unavoidable trips home (DP)  {reference:8.0f} s  ({len(cut)} sorties)")
    print(f"  sorties planned (legs, same model)  {planned_total:8.0f} s")
    print(f"  sorties' missions (their own items) {total:8.0f} s  ({len(sm.missions)} sorties: "
          f"{', '.join(f'{t:.0f}' for t in sm.times_s)})")  # fmt: skip
    rel = 100 * (planned_total / reference - 1)
    print(f"  total vs reference                  {rel:+8.2f} %  (<= +3 %: {met(rel <= 3)})")
    # an independent floor: no split of any tour into that many sorties is shorter
    nodes = [0, *tour]
    mat = np.array([[times(a, b) if a != b else 0.0 for b in nodes] for a in nodes])
    to_finish = None if finish == 0 else np.array([times(c, finish) for c in tour])
    floor = min(sortie_lower_bound(mat, m, to_finish) for m in range(bound, len(sm.missions) + 1))
    print(
        f"  lower bound, any {bound}-{len(sm.missions)} sorties   {floor:8.0f} s  "
        f"(planned {100 * (planned_total / floor - 1):+.2f} % above it)"
    )
    print(
        f"  sorties vs ceil(total / usable)     {len(sm.missions)} vs {bound}  "
        f"(<= +1: {met(len(sm.missions) <= bound + 1)})"
    )
    print(
        f"  longest sortie                      {max(sm.times_s):8.0f} s  "
        f"(<= {usable:.0f}: {met(max(sm.times_s) <= usable)})"
    )
    # each repeat's own ratio, then their median: the host is shared, and a slow spell that falls
    # on one repeat slows both sides of its ratio (the medians of the parts mix repeats)
    ratios = sorted((p + s) / one for p, s, one in zip(plan_runs, sortie_runs, single_runs, strict=True))
    ratio = statistics.median(ratios)
    print(
        f"  planning: route {plan_s:.2f} s + sorties and their missions {sortie_s:.2f} s against the "
        f"single-tour plan with its mission ({single_s:.2f} s): {ratio:.2f}x, the median of the "
        f"repeats' ratios ({', '.join(f'{r:.2f}' for r in ratios)})  (<= 1.5x: {met(ratio <= 1.5)}); "
        f"of the parts' medians {(plan_s + sortie_s) / single_s:.2f}x"
    )
    if args.cli:
        cmd = [sys.executable, "-m", "gcs_planner", "plan", str(field), "-o"]
        extra = ["--endurance-s", f"{args.endurance_s:g}", "--reserve-pct", f"{args.reserve_pct:g}"]
        walls: tuple[list[float], list[float]] = ([], [])
        for _ in range(args.repeats):  # the two side by side in each repeat, as above
            for runs, more in zip(walls, ([], extra), strict=True):
                with tempfile.TemporaryDirectory() as out:
                    t0 = time.perf_counter()
                    subprocess.run([*cmd, out, *more], check=True, capture_output=True)
                    runs.append(time.perf_counter() - t0)
        cli = sorted(b / a for a, b in zip(*walls, strict=True))
        print(
            f"  the whole command: `gcs-plan plan` {statistics.median(walls[0]):.2f} s, with --endurance-s "
            f"{statistics.median(walls[1]):.2f} s: {statistics.median(cli):.2f}x, the median of "
            f"({', '.join(f'{r:.2f}' for r in cli)}) (wall, every output written)"
        )

    t0 = time.perf_counter()
    fm = plan_fleet_missions(planned, opts, "px4", args.vehicles)
    fleet_s = time.perf_counter() - t0
    deep = RouteOptions(time_limit_s=86_400.0, stall_generations=5000)
    t0 = time.perf_counter()
    best = plan_fleet_missions(planned, opts, "px4", args.vehicles, route_options=deep)
    deep_s = time.perf_counter() - t0
    gap = 100 * (fm.makespan_s / min(fm.makespan_s, best.makespan_s) - 1)
    print(f"\nfleet of {args.vehicles}, no endurance")
    per = ", ".join(f"{sum(t):.0f}" for t in fm.times_s)
    print(f"  makespan {fm.makespan_s:.0f} s (per vehicle {per} s), "
          f"planned in {fleet_s:.2f} s")  # fmt: skip
    print(
        f"  no time limit: {best.makespan_s:.0f} s in {deep_s:.2f} s; gap {gap:.2f} %  "
        f"(<= 5 %: {met(gap <= 5)})"
    )
    print(f"  single vehicle {sm.whole_s:.0f} s; fleet speed-up {sm.whole_s / fm.makespan_s:.2f}x; "
          f"deconfliction ok: {fm.deconfliction.ok}, "
          f"min separation {fm.deconfliction.min_separation_m:.1f} m")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
