"""The best route with no time limit, on the all-pairs exact matrix: `python benchmarks/ref_route.py FIELD`.

`gcs-plan plan` at more than exact_legs.DENSE_MAX_POINTS points computes exact legs for each
point's nearest pairs only and makes every leg its route flies exact before accepting it. The
reference here does not rely on that: it computes the exact shortest path between *every* pair
(visibility planner, `all_pairs=True`), then runs the Route Planner with no time limit and a stall
budget `--stall-factor` times the default, over `--seeds` seeds, and (with `--lkh`) LKH-3 through
elkai on the same matrix (metres x 1000, rounded). It prints each result and the best; a plan's
`path_length_m` (summary.json) divided by it is the "within 1 %" figure of the scaling issue.
Checkpoints under obstacles stay where the Coverage Planner's first guess puts them (nearest free
point): use it on fields without relocations, where the plan's nodes are the checkpoints.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from pathlib import Path

import numpy as np

from gcs_planner.field.geojson import load_field
from gcs_planner.field.nodes import node_points
from gcs_planner.field.scene import build_scene
from gcs_planner.path.legs import compute_legs
from gcs_planner.route import RouteOptions, solve_route
from gcs_planner.route.ga import default_stall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("field", type=Path)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--stall-factor", type=float, default=4.0)
    ap.add_argument("--lkh", action="store_true", help="also LKH-3 (elkai) on the exact matrix")
    ap.add_argument("--json", default="", help="write the figures here")
    args = ap.parse_args()
    scene = build_scene(load_field(args.field))
    pts, finish, _ = node_points(scene, scene.points)
    t0 = time.perf_counter()
    legs = compute_legs(scene, None, pts, all_pairs=True)
    out: dict = {"field": str(args.field), "nodes": len(pts), "matrix_s": round(time.perf_counter() - t0, 2)}
    print(f"{args.field}: {len(pts)} nodes, all-pairs exact matrix in {out['matrix_s']} s", flush=True)
    stall = int(args.stall_factor * default_stall(len(pts)))
    runs = []
    for seed in range(args.seeds):
        t = time.perf_counter()
        r = solve_route(
            legs.dist, 0, finish, RouteOptions(seed=seed, time_limit_s=1e9, stall_generations=stall)
        )
        runs.append(
            {"seed": seed, "length_m": r.length, "generations": r.generations, "s": time.perf_counter() - t}
        )
        print(f"  GA seed {seed}, stall {stall}: {r.length:.1f} m ({r.generations} generations, "
              f"{runs[-1]['s']:.0f} s)", flush=True)  # fmt: skip
    out["ga"] = runs
    best = min(r["length_m"] for r in runs)
    if args.lkh:
        import elkai

        if finish != 0:
            raise SystemExit("--lkh: closed tours only (the bench fields)")
        t = time.perf_counter()
        d = np.rint(legs.dist * 1000).astype(np.int64)
        tour = [int(k) for k in elkai.DistanceMatrix(d.tolist()).solve_tsp()]
        if tour[-1] != tour[0]:
            tour.append(tour[0])
        length = float(sum(legs.dist[a, b] for a, b in itertools.pairwise(tour)))
        out["lkh"] = {"length_m": length, "s": time.perf_counter() - t}
        print(f"  LKH-3: {length:.1f} m ({out['lkh']['s']:.0f} s)", flush=True)
        best = min(best, length)
    out["best_m"] = best
    print(f"  best: {best:.1f} m")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
