"""Path Planner benchmark: distance matrix timings and smoothed-leg accuracy vs the visibility graph.

Seeded random agricultural-like fields: tree crowns (circles 3-15 m) and buildings (rectangles)
inside a square boundary, checkpoints uniform in free space. Run: python benchmarks/bench_path.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from gcs_planner.field import MissionParams
from gcs_planner.grid import build_grid
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.legs import compute_legs
from gcs_planner.path.smoothing import polyline_length
from gcs_planner.scene import Scene


def random_scene(
    size_m: float, n_trees: int, n_buildings: int, n_points: int, seed: int, margin: float = 2.0
) -> Scene:
    rng = np.random.default_rng(seed)
    obs: list[Polygon] = []
    for _ in range(n_trees):
        obs.append(Point(rng.uniform(0, size_m, 2)).buffer(rng.uniform(3, 15), quad_segs=8))
    for _ in range(n_buildings):
        w, h = rng.uniform(8, 40, 2)
        x, y = rng.uniform(0, size_m, 2)
        obs.append(affinity.rotate(box(x, y, x + w, y + h), rng.uniform(0, 90), origin="center"))
    inflated = shapely.union_all([o.buffer(margin, quad_segs=8) for o in obs])
    boundary = box(0, 0, size_m, size_m)
    clear = Clearance.build(inflated, boundary)
    pts = np.zeros((0, 2))
    while len(pts) < n_points:
        cand = rng.uniform(1, size_m - 1, (4 * n_points, 2))
        pts = np.vstack([pts, cand[clear.points_free(cand)]])
    pts = pts[:n_points]
    mission = MissionParams(safety_margin_m=margin, cell_m=1.0, search_radius_m=0.0)
    return Scene(
        frame=None,
        start=pts[0],
        finish=pts[0],
        finish_is_start=True,
        points=pts[1:],  # type: ignore[arg-type]
        names=tuple(f"c{i}" for i in range(1, n_points)),
        radii=np.full(n_points - 1, 5.0),
        obstacles=tuple(obs),
        obstacle_names=tuple("o" for _ in obs),
        inflated=inflated,
        boundary=boundary,
        mission=mission,
        field=None,
    )  # type: ignore[arg-type]


def all_points(scene: Scene) -> np.ndarray:
    return np.vstack([scene.start, scene.points])


def run_case(name: str, size_m: float, trees: int, buildings: int, n: int, seed: int) -> dict:
    scene = random_scene(size_m, trees, buildings, n, seed)
    grid = build_grid(scene, cell_m=1.0)
    pts = all_points(scene)
    t = time.perf_counter()
    legs = compute_legs(scene, grid, pts, planner="grid")
    t_grid = time.perf_counter() - t
    t = time.perf_counter()
    ref = compute_legs(scene, grid, pts, planner="visibility")
    t_vis = time.perf_counter() - t
    iu, ju = np.triu_indices(n, k=1)
    obst = ~legs.straight[iu, ju]
    excess = (legs.dist[iu, ju] / ref.dist[iu, ju] - 1.0)[obst] * 100
    nverts = [len(legs.path(int(i), int(j))) for i, j in zip(iu[obst], ju[obst], strict=True)]
    lens = np.array(
        [polyline_length(legs.path(int(i), int(j))) for i, j in zip(iu[obst], ju[obst], strict=True)]
    )
    assert np.allclose(lens, legs.dist[iu, ju][obst])
    return dict(
        name=name,
        grid=f"{grid.shape[0]}x{grid.shape[1]}",
        n=n,
        obst=int(obst.sum()),
        pairs=len(iu),
        t_grid=t_grid,
        t_vis=t_vis,
        med=float(np.median(excess)) if len(excess) else 0.0,
        p95=float(np.percentile(excess, 95)) if len(excess) else 0.0,
        max=float(excess.max()) if len(excess) else 0.0,
        verts=float(np.mean(nverts)) if nverts else 0.0,
    )


def main() -> None:
    warm = random_scene(60, 4, 1, 6, 0)
    compute_legs(warm, build_grid(warm, cell_m=1.0), all_points(warm))  # numba compile / cache load
    cases = [
        ("50 on 500 m", 500, 20, 4, 50, 1, 0.5),
        ("200 on 2 km", 2000, 200, 30, 200, 2, 20.0),
    ]
    rows = []
    for name, size, trees, bld, n, seed, target in cases:
        r = run_case(name, size, trees, bld, n, seed)
        r["target"] = target
        rows.append(r)
    head = (
        f"{'case':<13}{'grid':>11}{'pairs':>7}{'obstr':>7}{'grid s':>8}{'target':>8}{'vis s':>7}"
        f"{'med %':>7}{'p95 %':>7}{'max %':>7}{'verts':>7}"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['name']:<13}{r['grid']:>11}{r['pairs']:>7}{r['obst']:>7}{r['t_grid']:>8.2f}"
            f"{r['target']:>8.1f}{r['t_vis']:>7.2f}{r['med']:>7.2f}{r['p95']:>7.2f}{r['max']:>7.2f}"
            f"{r['verts']:>7.1f}"
        )
    text = "\n".join(lines)
    print(text)
    if "--write" in sys.argv:
        out = Path(__file__).with_name("path_results.md")
        out.write_text(
            "# Path Planner benchmark\n\n`python benchmarks/bench_path.py --write` (2 threads, numba warm).\n"
            "Excess = smoothed grid leg / visibility-graph shortest length - 1, over obstructed pairs.\n\n"
            "```\n" + text + "\n```\n"
        )


if __name__ == "__main__":
    main()
