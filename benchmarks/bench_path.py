"""Path Planner benchmark: distance-matrix timings, smoothed-leg accuracy vs the visibility graph,
the LegCache re-plan, the cold numba compile and scenario1 end to end, each against its target.

Seeded random agricultural-like fields: tree crowns (circles 3-15 m) and buildings (rectangles)
inside a square boundary, checkpoints uniform in free space, 2 m margin, 1 m cells.

    python benchmarks/bench_path.py            # full (a few minutes on 2 loaded cores)
    python benchmarks/bench_path.py --quick    # CI-sized: small fields, 1 repeat, no CLI run
    python benchmarks/bench_path.py --repeats 5

Timings are medians over the repeats (each a fresh compute_legs call, numba warm).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from gcs_planner.field.geojson import MissionParams
from gcs_planner.field.grid import build_grid
from gcs_planner.field.scene import Scene
from gcs_planner.path import legs as legs_mod
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.legs import LegCache, compute_legs
from gcs_planner.path.smoothing import polyline_length

ROOT = Path(__file__).resolve().parents[1]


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


def timed(fn, repeats: int) -> tuple[float, list[float], object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), times, out


def free_points(scene: Scene, k: int, seed: int) -> np.ndarray:
    clear = Clearance.from_scene(scene)
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = scene.boundary.bounds  # type: ignore[union-attr]
    out = np.zeros((0, 2))
    while len(out) < k:
        cand = rng.uniform([xmin + 1, ymin + 1], [xmax - 1, ymax - 1], (8 * k, 2))
        out = np.vstack([out, cand[clear.points_free(cand)]])
    return out[:k]


def run_case(name: str, size_m: float, trees: int, bld: int, n: int, seed: int, repeats: int) -> dict:
    scene = random_scene(size_m, trees, bld, n, seed)
    grid = build_grid(scene, cell_m=1.0)
    pts = all_points(scene)

    def fresh(planner: str):  # forget the per-scene preparation (and visibility graph): time it too
        legs_mod._last[:] = [None, None, None]
        legs_mod._last_exact[:] = [None, None]
        return compute_legs(scene, grid, pts, planner=planner)  # type: ignore[arg-type]

    t_grid, all_grid, legs = timed(lambda: fresh("grid"), repeats)
    t_vis, all_vis, ref = timed(lambda: fresh("visibility"), repeats)
    iu, ju = np.triu_indices(n, k=1)
    obst = ~legs.straight[iu, ju]  # type: ignore[union-attr]
    excess = (legs.dist[iu, ju] / ref.dist[iu, ju] - 1.0)[obst] * 100  # type: ignore[union-attr]
    lens = np.array([polyline_length(legs.path(int(i), int(j))) for i, j in zip(iu, ju, strict=True)])  # type: ignore[union-attr]
    assert np.allclose(lens, legs.dist[iu, ju])  # type: ignore[union-attr]
    nverts = [len(legs.path(int(i), int(j))) for i, j in zip(iu[obst], ju[obst], strict=True)]  # type: ignore[union-attr]
    # the Coverage Planner's re-plan: 3 points moved, the rest cached
    cache = LegCache()
    compute_legs(scene, grid, pts, cache=cache, planner="grid")
    moved = pts.copy()
    moved[[1, n // 2, n - 1]] = free_points(scene, 3, seed + 100)

    def replan() -> object:
        c = LegCache()
        c.__dict__.update({k: (dict(v) if isinstance(v, dict) else v) for k, v in cache.__dict__.items()})
        return compute_legs(scene, grid, moved, cache=c, planner="grid")

    t_cache, _, cached = timed(replan, repeats)
    np.testing.assert_array_equal(cached.dist, compute_legs(scene, grid, moved, planner="grid").dist)  # type: ignore[union-attr]
    return dict(
        name=name,
        grid=f"{grid.shape[0]}x{grid.shape[1]}",
        n=n,
        obst=int(obst.sum()),
        pairs=len(iu),
        t_grid=t_grid,
        all_grid=all_grid,
        t_vis=t_vis,
        all_vis=all_vis,
        t_cache=t_cache,
        med=float(np.median(excess)) if len(excess) else 0.0,
        p95=float(np.percentile(excess, 95)) if len(excess) else 0.0,
        max=float(excess.max()) if len(excess) else 0.0,
        verts=float(np.mean(nverts)) if nverts else 0.0,
    )


def cold_compile() -> float:
    """compute_legs on a tiny field in a fresh process with an empty numba cache (seconds)."""
    code = (
        "import sys, time; sys.path.insert(0, 'benchmarks'); t = time.perf_counter();"
        "from bench_path import random_scene, all_points; from gcs_planner.field.grid import build_grid;"
        "from gcs_planner.path.legs import compute_legs; s = random_scene(60, 4, 1, 6, 0);"
        "g = build_grid(s, cell_m=1.0); compute_legs(s, g, all_points(s), planner='grid');"
        "compute_legs(s, g, all_points(s), planner='visibility'); print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def scenario1(repeats: int) -> tuple[float, list[float]]:
    """`gcs-plan plan missions/scenario1.geojson -o DIR`, wall time after a warm-up run."""
    exe = Path(sys.executable).with_name("gcs-plan")
    cmd = [str(exe), "plan", str(ROOT / "missions" / "scenario1.geojson"), "-o"]
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([*cmd, tmp], check=True, capture_output=True)  # warm-up (numba cache)
        for _ in range(repeats):
            t = time.perf_counter()
            subprocess.run([*cmd, tmp], check=True, capture_output=True)
            times.append(time.perf_counter() - t)
    return statistics.median(times), times


def scenario1_legs(repeats: int) -> tuple[float, list[float]]:
    """compute_legs alone on scenario1's start + checkpoints (its grid, default planner)."""
    from gcs_planner.field.geojson import load_field
    from gcs_planner.field.scene import build_scene

    fld = load_field(ROOT / "missions" / "scenario1.geojson")
    scene = build_scene(fld, fld.mission)
    grid = build_grid(scene)
    pts = np.vstack([scene.start, scene.points])

    def fresh():
        legs_mod._last[:] = [None, None, None]
        return compute_legs(scene, grid, pts, planner="grid")

    med, times, _ = timed(fresh, repeats)
    return med, times


def verdict(ok: bool) -> str:
    return "MET" if ok else "NOT MET"


def main() -> None:
    quick = "--quick" in sys.argv
    repeats = (
        int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else (1 if quick else 3)
    )
    warm = random_scene(60, 4, 1, 6, 0)
    wg = build_grid(warm, cell_m=1.0)
    compute_legs(warm, wg, all_points(warm), planner="grid")  # numba compile / cache load
    compute_legs(warm, wg, all_points(warm), planner="visibility")
    if quick:
        cases = [("20 on 200 m", 200, 8, 2, 20, 1, None), ("50 on 500 m", 500, 20, 4, 50, 1, 0.5)]
    else:
        cases = [("50 on 500 m", 500, 20, 4, 50, 1, 0.5), ("200 on 2 km", 2000, 200, 30, 200, 2, 20.0)]
    rows = [
        dict(run_case(name, s, t, b, n, seed, repeats), target=tg) for name, s, t, b, n, seed, tg in cases
    ]
    head = (
        f"{'case':<13}{'grid':>11}{'pairs':>7}{'obstr':>7}{'grid s':>8}{'vis s':>7}{'cache s':>8}"
        f"{'med %':>7}{'p95 %':>7}{'max %':>7}{'verts':>7}"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['name']:<13}{r['grid']:>11}{r['pairs']:>7}{r['obst']:>7}{r['t_grid']:>8.2f}{r['t_vis']:>7.2f}"
            f"{r['t_cache']:>8.2f}{r['med']:>7.2f}{r['p95']:>7.2f}{r['max']:>7.2f}{r['verts']:>7.1f}"
        )
    lines.append("")
    lines.append("targets:")
    for r in rows:
        runs = ", ".join(f"{t:.2f}" for t in r["all_grid"])
        if r["target"] is not None:
            lines.append(
                f"  matrix {r['name']}: {r['t_grid']:.2f} s (runs {runs}) <= {r['target']:g} s: "
                f"{verdict(r['t_grid'] <= r['target'])}"
            )
        if r["target"] is None:
            lines.append(
                f"  accuracy {r['name']} (info, no target): median {r['med']:.2f} %, max {r['max']:.2f} %"
            )
        else:
            lines.append(
                f"  accuracy {r['name']}: median {r['med']:.2f} % <= 1 %: {verdict(r['med'] <= 1.0)}; "
                f"max {r['max']:.2f} % <= 3 %: {verdict(r['max'] <= 3.0)}"
            )
        vis_ref = {"50 on 500 m": 0.54, "200 on 2 km": 1.3}.get(r["name"])
        vruns = ", ".join(f"{t:.2f}" for t in r["all_vis"])
        if vis_ref is not None:
            lines.append(
                f"  visibility {r['name']}: {r['t_vis']:.2f} s (runs {vruns}; reference {vis_ref} s): "
                f"{verdict(r['t_vis'] <= vis_ref)}"
            )
        lines.append(
            f"  re-plan with 3 moved points, LegCache: {r['t_cache']:.3f} s (full: {r['t_grid']:.2f} s)"
        )
    cold = cold_compile()
    lines.append(f"  cold numba compile (tiny field, grid + visibility, empty cache): {cold:.1f} s")
    if not quick:
        med, times = scenario1(repeats)
        runs = ", ".join(f"{t:.2f}" for t in times)
        lines.append(
            f"  scenario1, a fresh `gcs-plan plan` process (imports and numba cache loads included; "
            f"info: the <= 1 s target is timed warm by bench_plan.py): {med:.2f} s (runs {runs})"
        )
        legs_s, legs_runs = scenario1_legs(repeats)
        runs = ", ".join(f"{t:.2f}" for t in legs_runs)
        lines.append(f"  scenario1 compute_legs alone (51 points): {legs_s:.2f} s (runs {runs})")
    text = "\n".join(lines)
    print(text)


if __name__ == "__main__":
    main()
