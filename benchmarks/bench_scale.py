"""Scale benchmark of `gcs-plan`, driven only through the CLI: `python benchmarks/bench_scale.py [--quick]`.

Standalone on purpose (it imports nothing from gcs_planner, so it survives a restructuring of the
package): it writes seeded GeoJSON fields of its own, runs `gcs-plan` in a fresh process per run,
and reads back summary.json / route.geojson / pareto.json. It needs numpy and shapely (both are
dependencies of the tool) and, for the optional Euclidean LKH figure (--lkh), elkai (the bench extra).

Targets (the scaling issue), 2-core machine, numba cache warm, whole command wall time:
  300 checkpoints / 25 obstacles / 1.5 km    plan <= 3 s
  1000 / 100 / 4 km                          plan <= 15 s
  3000 / 300 / 8 km                          plan <= 60 s and peak memory <= 4 GiB
  route within 1 % of the best route the tool finds with no time limit, every leg exactly clear
  pareto on the 300-checkpoint field with 30 checkpoints under obstacles    <= 20 s
  plan missions/scenario2.geojson <= 1.0 s; validate missions/scenario1.geojson <= 0.4 s

The "best route with no time limit" reference: the tool itself with the visibility planner (exact
legs), `--time-limit-s` large and `--stall-generations` several times the default, over several
seeds; the shortest route of those runs and of every other visibility run of the same field.
Every route written is also checked here, independently of the tool, with shapely against the raw
obstacles of the field file (clearance >= safety margin - 1 cm), the boundary, and the visit of
every checkpoint ("every leg exactly clear").

Peak memory: `os.wait4` rusage of the run, i.e. ru_maxrss of the largest process of the run's
process tree (pareto's forked workers included; forked pages are shared, so not a sum).

Examples:
  python benchmarks/bench_scale.py --grid-timeout-s 300 # everything; today ~1.5 h on 2 cores (3000-point
                                                       # visibility run ~5-11 min, the reference at 3000 more)
  python benchmarks/bench_scale.py --quick              # 300-checkpoint fields, bundled, a small sweep
  python benchmarks/bench_scale.py --only plan3000 --planners visibility --repeats 1
  python benchmarks/bench_scale.py --write-fields DIR   # just write the fields (e.g. for profiling)
Names for --only (comma-separated): plan300, plan1000, plan3000, pareto300, bundled, reference,
sweep-obstacles, sweep-checkpoints.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import json
import math
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

# ---------------------------------------------------------------------------------------------------
# Field generator (metres in a local tangent plane around an oil-palm estate near lat 2.8, lon 101.5)
# ---------------------------------------------------------------------------------------------------

LAT0, LON0 = 2.8, 101.5
MARGIN_M = 2.0  # the tool's default safety margin; the fields set it explicitly
COVERAGE_M = 15.0
SEARCH_M = 20.0
WGS84_A, WGS84_E2 = 6378137.0, 6.69437999014e-3
_S = math.sin(math.radians(LAT0))
M_RAD = WGS84_A * (1 - WGS84_E2) / (1 - WGS84_E2 * _S * _S) ** 1.5  # metres per radian of latitude
N_RAD = WGS84_A / math.sqrt(1 - WGS84_E2 * _S * _S) * math.cos(math.radians(LAT0))  # ... of longitude


def to_lonlat(xy: np.ndarray) -> np.ndarray:
    """Local metres (east, north) -> (lon, lat) degrees; relative scale error ~3e-5 within 4 km."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.column_stack([LON0 + np.degrees(xy[:, 0] / N_RAD), LAT0 + np.degrees(xy[:, 1] / M_RAD)])


def to_xy(lonlat: np.ndarray) -> np.ndarray:
    ll = np.asarray(lonlat, dtype=float).reshape(-1, 2)
    return np.column_stack([np.radians(ll[:, 0] - LON0) * N_RAD, np.radians(ll[:, 1] - LAT0) * M_RAD])


@dataclass(frozen=True)
class FieldSpec:
    name: str
    checkpoints: int
    obstacles: int
    size_m: float
    seed: int
    under: int = 0  # checkpoints placed under obstacles (the Coverage Planner relocates them)

    def label(self) -> str:
        u = f", {self.under} under obstacles" if self.under else ""
        return f"{self.checkpoints} cp / {self.obstacles} obst / {self.size_m / 1000:g} km{u}"


@dataclass
class Generated:
    spec: FieldSpec
    geojson: dict
    obstacles: list[Polygon]  # raw, metres
    boundary: Polygon
    start: np.ndarray
    points: np.ndarray
    kinds: dict[str, int]


def _circle(c, r, nv=64, phase=0.0):
    a = phase + np.linspace(0, 2 * np.pi, nv, endpoint=False)
    return Polygon(np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)]))


def _rect(c, w, h, ang):
    pts = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    ca, sa = math.cos(ang), math.sin(ang)
    rot = pts @ np.array([[ca, sa], [-sa, ca]])
    return Polygon(rot + c)


def _blob(rng, c, r):
    k = int(rng.integers(6, 13))
    a = (np.arange(k) + rng.uniform(-0.3, 0.3, k)) * (2 * np.pi / k)  # star-shaped: always simple
    rad = r * rng.uniform(0.55, 1.0, k)
    return Polygon(np.column_stack([c[0] + rad * np.cos(a), c[1] + rad * np.sin(a)]))


def _courtyard(c, w, ang):
    """A square building with a courtyard (a polygon with a hole: an enclosed pocket)."""
    outer = _rect(c, w, w, ang)
    inner = _rect(c, w * 0.5, w * 0.5, ang)
    return Polygon(outer.exterior.coords, [inner.exterior.coords[::-1]])


def _rot(v, ang):
    ca, sa = math.cos(ang), math.sin(ang)
    return np.array([v[0] * ca - v[1] * sa, v[0] * sa + v[1] * ca])


def _obstacle_group(rng, kind: str, smin: float, smax: float, margin: float) -> list[Polygon]:
    """One obstacle or a small group (touching, or with a narrow passage), centred at the origin."""

    def size() -> float:  # uniform over smin .. smax (5-60 m at 1.5 km)
        return float(rng.uniform(smin, smax))

    o = np.zeros(2)
    ang = float(rng.uniform(0, np.pi))
    if kind == "round":
        return [_circle(o, size() / 2, 64, float(rng.uniform(0, 0.1)))]
    if kind == "rect":
        return [_rect(o, size(), max(smin, size() * rng.uniform(0.3, 1.0)), ang)]
    if kind == "blob":
        return [_blob(rng, o, size() / 2)]
    if kind == "courtyard":
        return [_courtyard(o, max(20.0, size()), ang)]
    if kind == "touching":
        w1, h1 = size(), max(smin, size() * 0.6)
        a = _rect(o, w1, h1, ang)
        if rng.random() < 0.5:  # a second building sharing part of an edge
            w2, h2 = size(), max(smin, min(h1, size()))
            shift = float(rng.uniform(-(h1 - h2) / 2, (h1 - h2) / 2)) if h1 > h2 else 0.0
            b = _rect(_rot([w1 / 2 + w2 / 2, shift], ang), w2, h2, ang)
        else:  # a round crown touching the building's edge at one of its vertices
            r = size() / 2
            c = _rot([w1 / 2 + r, 0.0], ang)
            b = _circle(c, r, 64, ang + np.pi)  # vertex 0 points back at the edge
        return [a, b]
    if kind == "passage":  # two (or three) obstacles in a row with gaps a bit over 2 x margin
        parts = []
        x = 0.0
        for _ in range(int(rng.integers(2, 4))):
            s = size()
            if rng.random() < 0.5:
                r = s / 2
                parts.append((x + r, "c", r))
                x += 2 * r
            else:
                parts.append((x + s / 2, "r", s))
                x += s
            x += 2 * margin + float(rng.uniform(0.3, 1.5))  # inflated gap 0.3 .. 1.5 m
        x -= 2 * margin
        out = []
        for cx, t, s in parts:
            c = _rot([cx - x / 2, 0.0], ang)
            out.append(_circle(c, s, 64) if t == "c" else _rect(c, s, max(smin, s * 0.7), ang))
        return out
    raise ValueError(kind)


KINDS = ("round", "rect", "blob", "touching", "passage", "courtyard")
KIND_P = (0.40, 0.25, 0.13, 0.09, 0.09, 0.04)


def generate(spec: FieldSpec, margin: float = MARGIN_M) -> Generated:
    rng = np.random.default_rng(spec.seed)
    L = spec.size_m
    h = L / 2
    # the boundary: the estate's square with a notch (two reflex corners)
    notch = box(0.10 * L, h - 0.08 * L, 0.25 * L, h + 1)
    boundary = box(-h, -h, h, h).difference(notch)
    boundary = Polygon(shapely.get_coordinates(boundary.exterior))
    start = np.array([-h + 25.0, -h + 25.0])
    scale = math.sqrt(L / 1500.0)
    smin, smax = 5.0, 60.0 * scale
    # the tool's default grid at this size (1 m coarsened to fit 4 M cells); checkpoints must be
    # reachable through corridors the grid planner can see too
    cell = 1.0
    while math.ceil(L / cell) ** 2 > 4_000_000:
        cell += 0.25
    sep = margin + 4.0  # groups keep >= 2 * sep apart: no accidental passages or pockets
    inner = boundary.buffer(-(margin + 10.0))
    obstacles: list[Polygon] = []
    footprints: list[Polygon] = []
    kinds = dict.fromkeys(KINDS, 0)
    tries = 0
    while len(obstacles) < spec.obstacles:
        tries += 1
        if tries > 200_000:
            raise RuntimeError(f"{spec.name}: cannot place {spec.obstacles} obstacles")
        kind = str(rng.choice(KINDS, p=KIND_P))
        group = _obstacle_group(rng, kind, smin, smax, margin)
        if len(obstacles) + len(group) > spec.obstacles:
            continue
        c = rng.uniform(-h, h, 2)
        group = [shapely.affinity.translate(g, c[0], c[1]) for g in group]
        foot = unary_union(group).buffer(sep, quad_segs=4)
        if not inner.contains(foot) or foot.distance(Point(start)) < 25.0:
            continue
        if any(foot.intersects(f) for f in footprints):
            continue
        obstacles.extend(group)
        footprints.append(foot)
        kinds[kind] += len(group)
    raw = unary_union(obstacles)
    # reachable free space, robustly: obstacles grown by the margin plus 1.5 grid cells (>= 2 m)
    robust = boundary.buffer(-(1.0 + 1.5 * cell)).difference(raw.buffer(margin + max(2.0, 1.5 * cell)))
    parts = list(getattr(robust, "geoms", [robust]))
    home = next(p for p in parts if p.contains(Point(start)))
    shapely.prepare(home)
    near = raw.buffer(margin + 1.0, quad_segs=8)  # checkpoints keep >= 1 m outside the margin
    shapely.prepare(near)
    inside = boundary.buffer(-5.0)
    shapely.prepare(inside)
    n_free = spec.checkpoints - spec.under
    pts: list[np.ndarray] = []
    cell_pts: dict[tuple[int, int], list[np.ndarray]] = {}

    def far_enough(p: np.ndarray, d: float = 5.0) -> bool:
        k = (int(p[0] // 10), int(p[1] // 10))
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for q in cell_pts.get((k[0] + dx, k[1] + dy), []):
                    if math.hypot(*(p - q)) < d:
                        return False
        return math.hypot(*(p - start)) >= d

    def add(p: np.ndarray) -> None:
        pts.append(p)
        cell_pts.setdefault((int(p[0] // 10), int(p[1] // 10)), []).append(p)

    while len(pts) < n_free:
        cand = rng.uniform(-h, h, (4 * n_free, 2))
        ok = shapely.contains_xy(inside, cand[:, 0], cand[:, 1]) & ~shapely.contains_xy(
            near, cand[:, 0], cand[:, 1]
        )
        ok &= shapely.contains_xy(home, cand[:, 0], cand[:, 1])
        for p in cand[ok]:
            if len(pts) >= n_free:
                break
            if far_enough(p):
                add(p)
    if spec.under:
        # checkpoints under obstacles, 0.5-8 m inside the raw polygon and near reachable free space
        big = [o for o in obstacles if o.area > 60.0]
        while len(pts) < spec.checkpoints:
            o = big[int(rng.integers(len(big)))]
            x0, y0, x1, y1 = o.bounds
            p = rng.uniform([x0, y0], [x1, y1])
            pt = Point(p)
            if not o.contains(pt):
                continue
            depth = o.exterior.distance(pt)
            if not 0.5 <= depth <= 8.0 or home.distance(pt) > 20.0 or not far_enough(p):
                continue
            add(p)
    points = np.array(pts)
    order = rng.permutation(len(points))  # the under-obstacle ones spread through the list
    points = points[order]
    geo = _geojson(spec, start, points, obstacles, boundary, margin)
    return Generated(spec, geo, obstacles, boundary, start, points, kinds)


def _ring(coords: np.ndarray) -> list[list[float]]:
    ll = to_lonlat(np.asarray(coords)[:, :2])
    return [[round(float(a), 9), round(float(b), 9)] for a, b in ll]


def _poly_coords(p: Polygon) -> list:
    return [_ring(np.asarray(p.exterior.coords))] + [_ring(np.asarray(r.coords)) for r in p.interiors]


def _geojson(spec, start, points, obstacles, boundary, margin) -> dict:
    feats = [
        {
            "type": "Feature",
            "properties": {"role": "start", "name": "gate"},
            "geometry": {"type": "Point", "coordinates": [*_ring(start[None])[0], 40.0]},
        },
        {
            "type": "Feature",
            "properties": {"role": "boundary", "name": "estate"},
            "geometry": {"type": "Polygon", "coordinates": _poly_coords(boundary)},
        },
    ]
    for k, o in enumerate(obstacles):
        feats.append(
            {
                "type": "Feature",
                "properties": {"role": "obstacle", "name": f"O{k + 1}"},
                "geometry": {"type": "Polygon", "coordinates": _poly_coords(o)},
            }
        )
    for k, ll in enumerate(_ring(points)):
        feats.append(
            {
                "type": "Feature",
                "properties": {"role": "checkpoint", "name": f"C{k + 1}"},
                "geometry": {"type": "Point", "coordinates": ll},
            }
        )
    return {
        "type": "FeatureCollection",
        "description": f"bench_scale {spec.name}: {spec.label()}, seed {spec.seed}",
        "mission": {
            "altitude_m": 30,
            "speed_m_s": 8,
            "safety_margin_m": margin,
            "coverage_radius_m": COVERAGE_M,
            "search_radius_m": SEARCH_M,
        },
        "features": feats,
    }


def write_field(gen: Generated, folder: Path) -> Path:
    path = folder / f"{gen.spec.name}.geojson"
    path.write_text(json.dumps(gen.geojson) + "\n")
    return path


# ---------------------------------------------------------------------------------------------------
# Independent route check (shapely, from the files only)
# ---------------------------------------------------------------------------------------------------


def check_route(route_path: Path, gen: Generated, margin: float = MARGIN_M, tol: float = 0.01) -> dict:
    """Clearance of every route segment to the raw obstacles, boundary, and visits, in our own frame."""
    doc = json.loads(route_path.read_text())
    line = next(f for f in doc["features"] if f["properties"].get("role") == "route")
    xy = to_xy(np.array(line["geometry"]["coordinates"])[:, :2])
    visits = [f for f in doc["features"] if f["properties"].get("role") == "visit"]
    segs = [LineString(xy[i : i + 2]) for i in range(len(xy) - 1) if not np.array_equal(xy[i], xy[i + 1])]
    tree = shapely.STRtree(gen.obstacles)
    seg_arr = np.array(segs, dtype=object)
    si, oi = tree.query(seg_arr, predicate="dwithin", distance=margin + 1.0)
    dist = (
        shapely.distance(seg_arr[si], np.array(gen.obstacles, dtype=object)[oi]) if len(si) else np.zeros(0)
    )
    min_clear = float(dist.min()) if len(dist) else math.inf
    too_close = int((dist < margin - tol).sum())
    inside = bool(gen.boundary.buffer(tol).covers(LineString(xy))) if len(xy) > 1 else True
    names = sorted(v["properties"]["name"] for v in visits)
    expected = sorted(f"C{k + 1}" for k in range(len(gen.points)))
    starts_home = bool(np.hypot(*(xy[0] - gen.start)) < 0.05)
    ok = too_close == 0 and inside and names == expected and starts_home
    return {
        "ok": ok,
        "min_clearance_m": round(min_clear, 3),
        "segments_inside_margin": too_close,
        "inside_boundary": inside,
        "visits_all": names == expected,
        "segments": len(segs),
    }


# ---------------------------------------------------------------------------------------------------
# Running the CLI
# ---------------------------------------------------------------------------------------------------


@dataclass
class Run:
    cmd: list[str]
    wall_s: float
    maxrss_mib: float
    rc: int | None  # None: killed at the timeout
    stdout: str
    stderr: str
    out_dir: Path | None = None
    timeout_s: float = 0.0
    cpu_s: float = 0.0  # user + system CPU of the run's process tree (less sensitive to a loaded machine)
    load: float = 0.0  # 1-min load average when the run ended

    @property
    def ok(self) -> bool:
        return self.rc == 0

    def planned_s(self) -> float | None:
        m = re.search(r"planned in ([0-9.]+) s", self.stdout)
        return float(m.group(1)) if m else None

    def summary(self) -> dict | None:
        if self.out_dir is None or not (self.out_dir / "summary.json").exists():
            return None
        return json.loads((self.out_dir / "summary.json").read_text())


def run_cli(gcs: list[str], args: list[str], timeout_s: float, out_dir: Path | None = None) -> Run:
    """One fresh `gcs-plan` process; wall time and peak RSS (largest process of its tree) via wait4."""
    cmd = [*gcs, *args]
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=fo, stderr=fe, stdin=subprocess.DEVNULL, start_new_session=True)
        killed = threading.Event()

        def kill() -> None:
            killed.set()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)

        timer = threading.Timer(timeout_s, kill)
        timer.start()
        try:
            _, status, ru = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        if not killed.is_set():  # leftover pool workers of a finished run, if any
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read().decode(errors="replace"), fe.read().decode(errors="replace")
    rc = None if killed.is_set() else proc.returncode
    cpu = ru.ru_utime + ru.ru_stime
    return Run(cmd, wall, ru.ru_maxrss / 1024.0, rc, out, err, out_dir, timeout_s, cpu, os.getloadavg()[0])


@dataclass
class Series:
    """Repeated runs of one command; medians over the successful ones."""

    runs: list[Run] = field(default_factory=list)

    @property
    def done(self) -> list[Run]:
        return [r for r in self.runs if r.ok]

    def wall(self) -> float | None:
        d = self.done
        return statistics.median(r.wall_s for r in d) if d else None

    def planned(self) -> float | None:
        v = [r.planned_s() for r in self.done if r.planned_s() is not None]
        return statistics.median(v) if v else None

    def cpu(self) -> float | None:
        d = self.done
        return statistics.median(r.cpu_s for r in d) if d else None

    def load(self) -> float | None:
        return statistics.median(r.load for r in self.runs) if self.runs else None

    def rss(self) -> float | None:
        d = self.done
        return max(r.maxrss_mib for r in d) if d else None

    def timed_out(self) -> bool:
        return any(r.rc is None for r in self.runs)

    def failed(self) -> Run | None:
        return next((r for r in self.runs if r.rc not in (0, None)), None)

    def wall_text(self) -> str:
        w = self.wall()
        if w is not None:
            all_w = "/".join(f"{r.wall_s:.2f}" for r in self.done)
            return f"{w:.2f} ({all_w})" if len(self.done) > 1 else f"{w:.2f}"
        if self.timed_out():
            return f"> {self.runs[0].timeout_s:g}"
        f = self.failed()
        return f"failed (exit {f.rc})" if f else "-"


def repeat(gcs, args_for, n: int, timeout_s: float, tmp: Path, tag: str, long_s: float = 60.0) -> Series:
    """Up to n runs; a run over `long_s` (or killed) is not repeated."""
    s = Series()
    for k in range(n):
        out = tmp / f"{tag}-{k}"
        r = run_cli(gcs, args_for(out), timeout_s, out)
        s.runs.append(r)
        if not r.ok or r.wall_s > long_s:
            break
    return s


def verdict(ok: bool | None) -> str:
    return "-" if ok is None else ("MET" if ok else "NOT MET")


def fit_exponent(xs: list[float], ys: list[float | None]) -> float | None:
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys, strict=True) if y and y > 0]
    if len(pts) < 2:
        return None
    a = np.array(pts)
    return float(np.polyfit(a[:, 0], a[:, 1], 1)[0])


# ---------------------------------------------------------------------------------------------------
# The benchmark
# ---------------------------------------------------------------------------------------------------

MAIN = {
    "plan300": FieldSpec("plan300", 300, 25, 1500.0, 300),
    "plan1000": FieldSpec("plan1000", 1000, 100, 4000.0, 1000),
    "plan3000": FieldSpec("plan3000", 3000, 300, 8000.0, 3000),
    "pareto300": FieldSpec("pareto300", 300, 25, 1500.0, 300, under=30),
}
TARGET_S = {"plan300": 3.0, "plan1000": 15.0, "plan3000": 60.0}
TARGET_RSS_MIB = {"plan3000": 4096.0}
SWEEP_OBST = [FieldSpec(f"sweepO{k}", 300, k, 1500.0, 300) for k in (25, 100, 300)]
SWEEP_CP = [FieldSpec(f"sweepC{k}", k, 100, 4000.0, 1000) for k in (300, 1000, 3000)]
QUICK_SWEEP_OBST = [FieldSpec(f"sweepO{k}", 300, k, 1500.0, 300) for k in (25, 100)]
QUICK_SWEEP_CP = [FieldSpec(f"sweepC{k}", k, 25, 1500.0, 300) for k in (150, 300, 600)]


class Bench:
    def __init__(self, args: argparse.Namespace, tmp: Path):
        self.a = args
        self.tmp = tmp
        self.gcs = args.gcs_plan
        self.fields: dict[str, tuple[Generated, Path]] = {}
        self.results: dict = {"plans": {}, "reference": {}, "pareto": {}, "bundled": {}, "sweeps": {}}
        self.lines: list[str] = []
        self.series: dict[tuple[str, str], Series] = {}

    def out(self, text: str = "") -> None:
        print(text, flush=True)
        self.lines.append(text)

    def field(self, spec: FieldSpec) -> tuple[Generated, Path]:
        key = (spec.checkpoints, spec.obstacles, spec.size_m, spec.seed, spec.under)
        for g, p in self.fields.values():
            s = g.spec
            if (s.checkpoints, s.obstacles, s.size_m, s.seed, s.under) == key:
                return g, p
        t0 = time.perf_counter()
        gen = generate(spec)
        path = write_field(gen, self.fields_dir)
        self.fields[spec.name] = (gen, path)
        kinds = ", ".join(f"{k} {v}" for k, v in gen.kinds.items() if v)
        print(f"  field {spec.name}: {spec.label()} ({kinds}) -> {path} [{time.perf_counter() - t0:.1f} s]")
        return gen, path

    @property
    def fields_dir(self) -> Path:
        d = Path(self.a.fields_dir) if self.a.fields_dir else self.tmp / "fields"
        d.mkdir(parents=True, exist_ok=True)
        return d

    def plan_series(self, spec: FieldSpec, planner: str, repeats: int, extra: tuple[str, ...] = ()) -> Series:
        gen, path = self.field(spec)
        key = (gen.spec.name, planner, *extra)  # the same field under another name runs once
        got = self.series.get(key)
        if got is not None:
            return got
        tag = f"{spec.name}-{planner}-{len(self.series)}"
        s = repeat(
            self.gcs,
            lambda o: ["plan", str(path), "-o", str(o), "--path-planner", planner, *extra],
            repeats,
            self.a.grid_timeout_s if planner == "grid" and self.a.grid_timeout_s else self.a.timeout_s,
            self.tmp,
            tag,
        )
        for r in s.runs:
            if r.rc not in (0, None):
                print(f"    {spec.name} {planner}: exit {r.rc}: {r.stderr.strip()[-400:]}")
        self.series[key] = s
        return s

    # -- the main fields -----------------------------------------------------------------------
    def main_fields(self, names: list[str]) -> None:
        self.out("\n## plan on generated fields (fresh `gcs-plan plan` process per run, medians)\n")
        self.out(
            "| field | planner | wall s (runs) | planned s | CPU s | load | peak RSS MiB | path m | "
            "grid/vis length | vs best | legs clear (min clearance m) | time target | memory target |"
        )
        self.out("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for name in names:
            spec = MAIN[name]
            gen, _ = self.field(spec)
            rows = {}
            for planner in self.a.planners:
                s = self.plan_series(spec, planner, self.a.repeats)
                rows[planner] = s
            best = self.best_length(spec) if name in self.a.reference_for else None
            lengths = {p: self._length(s) for p, s in rows.items()}
            for planner, s in rows.items():
                summ = s.done[-1].summary() if s.done else None
                chk = check_route(s.done[-1].out_dir / "route.geojson", gen) if s.done else None
                length = lengths[planner]
                ratio = (
                    f"{lengths['grid'] / lengths['visibility']:.4f}"
                    if planner == "grid" and lengths.get("grid") and lengths.get("visibility")
                    else "-"
                )
                vs_best = (
                    f"{length / best:.4f} ({verdict(length <= 1.01 * best)})" if best and length else "-"
                )
                tgt = TARGET_S.get(name)
                w = s.wall()
                t_ok = None if tgt is None else (w is not None and w <= tgt)
                tgt_txt = f"<= {tgt:g} s {verdict(t_ok)}" if tgt else "-"
                mt = TARGET_RSS_MIB.get(name)
                rss = s.rss()
                m_ok = None if rss is None else rss <= mt if mt else None
                m_txt = f"<= {mt / 1024:g} GiB {verdict(m_ok)}" if mt else "-"
                clear = "-" if chk is None else f"{'yes' if chk['ok'] else 'NO'} ({chk['min_clearance_m']})"
                self.out(
                    f"| {spec.label()} | {planner} | {s.wall_text()} | "
                    f"{_f(s.planned())} | {_f(s.cpu())} | {_f(s.load(), 1)} | {_f(rss, 0)} | "
                    f"{_f(length, 1)} | "
                    f"{ratio} | {vs_best} | {clear} | "
                    f"{tgt_txt} | {m_txt} |"
                )
                self.results["plans"][f"{name}/{planner}"] = {
                    "wall_s": [r.wall_s for r in s.runs],
                    "cpu_s": [r.cpu_s for r in s.runs],
                    "load": [r.load for r in s.runs],
                    "rc": [r.rc for r in s.runs],
                    "planned_s": s.planned(),
                    "peak_rss_mib": rss,
                    "path_length_m": length,
                    "best_length_m": best,
                    "check": chk,
                    "cell_m": summ and summ.get("cell_m"),
                    "grid": summ and summ.get("grid"),
                }

    def _length(self, s: Series) -> float | None:
        v = [r.summary()["path_length_m"] for r in s.done if r.summary()]
        return min(v) if v else None

    # -- the reference ("best route with no time limit") ---------------------------------------
    def best_length(self, spec: FieldSpec) -> float | None:
        if spec.name in self.results["reference"]:
            return self.results["reference"][spec.name]["best_m"]
        runs = []
        stall = int(max(2000, self.a.ref_stall_factor * 6 * (spec.checkpoints + 1)))
        for seed in range(self.a.ref_seeds):
            s = self.plan_series(
                spec,
                "visibility",
                1,
                (
                    "--seed",
                    str(seed),
                    "--time-limit-s",
                    str(self.a.ref_time_limit_s),
                    "--stall-generations",
                    str(stall),
                ),
            )
            runs.append((seed, s))
        lens = [(seed, self._length(s), s.wall()) for seed, s in runs]
        others = [
            self._length(s) for k, s in self.series.items() if k[0] == spec.name and k[1] == "visibility"
        ]
        cands = [x for x in [*(ln for _, ln, _ in lens), *others] if x]
        best = min(cands) if cands else None
        self.results["reference"][spec.name] = {
            "best_m": best,
            "stall_generations": stall,
            "time_limit_s": self.a.ref_time_limit_s,
            "runs": [{"seed": a, "length_m": b, "wall_s": c} for a, b, c in lens],
        }
        return best

    def reference_table(self) -> None:
        if not self.results["reference"]:
            return
        self.out("\n## reference: best route the tool finds with no time limit (visibility planner)\n")
        self.out("| field | stall generations | per-seed length m (wall s) | best m | Euclidean LKH tour m |")
        self.out("|---|---|---|---|---|")
        for name, ref in self.results["reference"].items():
            gen, _ = self.fields[name]
            runs = "; ".join(
                f"seed {r['seed']}: {_f(r['length_m'], 1)} ({_f(r['wall_s'], 0)})" for r in ref["runs"]
            )
            lkh = self.lkh(gen) if self.a.lkh else None
            ref["euclid_lkh_m"] = lkh
            self.out(
                f"| {gen.spec.label()} | {ref['stall_generations']} | {runs} | {_f(ref['best_m'], 1)} | "
                f"{_f(lkh, 1)} |"
            )

    def lkh(self, gen: Generated) -> float | None:
        """Straight-line (obstacles ignored) LKH tour through start + checkpoints: a near lower bound."""
        try:
            import elkai
        except ImportError:
            return None
        pts = np.vstack([gen.start[None], gen.points])
        d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
        scale = 1000.0  # LKH wants integers: millimetres
        tour = elkai.DistanceMatrix(np.rint(d * scale).astype(int).tolist()).solve_tsp(runs=1)
        tour = list(tour)
        if tour[-1] != tour[0]:
            tour.append(tour[0])
        return float(sum(d[a, b] for a, b in itertools.pairwise(tour)))

    # -- pareto -----------------------------------------------------------------------------
    def pareto(self) -> None:
        spec = MAIN["pareto300"]
        gen, path = self.field(spec)
        self.out("\n## pareto (and plan) on the 300-checkpoint field with 30 checkpoints under obstacles\n")
        self.out(
            "| command | planner | wall s (runs) | CPU s | load | peak RSS MiB | candidates | front "
            "| target |"
        )
        self.out("|---|---|---|---|---|---|---|---|---|")
        for planner in self.a.planners:
            tag = f"pareto-{planner}"
            s = repeat(
                self.gcs,
                lambda o, p=planner: ["pareto", str(path), "-o", str(o), "--path-planner", p],
                self.a.repeats,
                self.a.grid_timeout_s if planner == "grid" and self.a.grid_timeout_s else self.a.timeout_s,
                self.tmp,
                tag,
            )
            cand = front = "-"
            if s.done:
                doc = json.loads((s.done[-1].out_dir / "pareto.json").read_text())
                cand, front = len(doc["candidates"]), len(doc["front"])
            w = s.wall()
            self.out(
                f"| pareto | {planner} | {s.wall_text()} | {_f(s.cpu())} | {_f(s.load(), 1)} | "
                f"{_f(s.rss(), 0)} | {cand} | {front} | "
                f"<= 20 s {verdict(w is not None and w <= 20.0)} |"
            )
            self.results["pareto"][planner] = {
                "wall_s": [r.wall_s for r in s.runs],
                "rc": [r.rc for r in s.runs],
                "peak_rss_mib": s.rss(),
                "candidates": cand,
                "front": front,
            }
        for planner in self.a.planners:
            s = self.plan_series(spec, planner, self.a.repeats)
            chk = check_route(s.done[-1].out_dir / "route.geojson", gen) if s.done else None
            summ = s.done[-1].summary() if s.done else None
            extra = ""
            if summ:
                extra = (
                    f"path {summ['path_length_m']:.1f} m, {summ['relocated']} relocated, loss "
                    f"{summ['coverage_loss_pct']:.2f} %, front {summ.get('front')}, clear "
                    f"{'yes' if chk and chk['ok'] else 'NO'}"
                )
            self.out(
                f"| plan | {planner} | {s.wall_text()} | {_f(s.cpu())} | {_f(s.load(), 1)} | "
                f"{_f(s.rss(), 0)} | {extra} | | - |"
            )
            self.results["plans"][f"pareto300/{planner}"] = {
                "wall_s": [r.wall_s for r in s.runs],
                "rc": [r.rc for r in s.runs],
                "check": chk,
                "summary_path_length_m": summ and summ["path_length_m"],
            }

    # -- bundled ----------------------------------------------------------------------------
    def bundled(self) -> None:
        missions = Path(self.a.missions)
        self.out("\n## bundled fields (fresh process, medians)\n")
        self.out("| command | wall s (runs) | CPU s | load | peak RSS MiB | target |")
        self.out("|---|---|---|---|---|---|")
        n = max(self.a.repeats, 5)
        cases = [
            ("plan scenario2 (default planner)", ["plan", str(missions / "scenario2.geojson")], 1.0, True),
            (
                "plan scenario2 --path-planner visibility",
                ["plan", str(missions / "scenario2.geojson"), "--path-planner", "visibility"],
                1.0,
                True,
            ),
            ("validate scenario1", ["validate", str(missions / "scenario1.geojson")], 0.4, False),
        ]
        for label, args, target, has_out in cases:
            s = repeat(
                self.gcs,
                lambda o, a=args, h=has_out: [*a, "-o", str(o)] if h else a,
                n,
                self.a.timeout_s,
                self.tmp,
                "bundled",
            )
            w = s.wall()
            self.out(
                f"| `gcs-plan {label}` | {s.wall_text()} | {_f(s.cpu())} | {_f(s.load(), 1)} | "
                f"{_f(s.rss(), 0)} | "
                f"<= {target:g} s {verdict(w is not None and w <= target)} |"
            )
            self.results["bundled"][label] = {
                "wall_s": [r.wall_s for r in s.runs],
                "rc": [r.rc for r in s.runs],
                "cpu_s": [r.cpu_s for r in s.runs],
                "load": [r.load for r in s.runs],
            }

    # -- sweeps -----------------------------------------------------------------------------
    def sweep(self, title: str, specs: list[FieldSpec], xname: str, xs: list[int]) -> None:
        self.out(f"\n## growth with {title} (fresh process; medians)\n")
        planners = self.a.sweep_planners
        self.out(
            f"| {xname} | field | "
            + " | ".join(f"{p} wall s | {p} planned s | {p} CPU s" for p in planners)
            + " |"
        )
        self.out("|---|---|" + "---|---|---|" * len(planners))
        walls: dict[str, list] = {p: [] for p in planners}
        plans: dict[str, list] = {p: [] for p in planners}
        cpus: dict[str, list] = {p: [] for p in planners}
        for spec, x in zip(specs, xs, strict=True):
            cells = []
            for p in planners:
                s = self.plan_series(spec, p, self.a.sweep_repeats)
                walls[p].append(s.wall())
                plans[p].append(s.planned())
                cpus[p].append(s.cpu())
                cells.append(f"{s.wall_text()} | {_f(s.planned())} | {_f(s.cpu())}")
            self.out(f"| {x} | {spec.label()} | " + " | ".join(cells) + " |")
        fits = []
        for p in planners:
            ew, ep, ec = fit_exponent(xs, walls[p]), fit_exponent(xs, plans[p]), fit_exponent(xs, cpus[p])
            fits.append(f"{p}: wall ~ {xname}^{_f(ew)}, planned ~ {xname}^{_f(ep)}, CPU ~ {xname}^{_f(ec)}")
            self.results["sweeps"][f"{title}/{p}"] = {
                "x": xs,
                "wall_s": walls[p],
                "planned_s": plans[p],
                "cpu_s": cpus[p],
                "exp_wall": ew,
                "exp_planned": ep,
                "exp_cpu": ec,
            }
        self.out("\nfitted exponent (log-log least squares): " + "; ".join(fits))


def _f(v: float | None, nd: int = 2) -> str:
    return "-" if v is None else f"{v:.{nd}f}"


def default_gcs_plan() -> str:
    here = Path(sys.executable).parent / "gcs-plan"
    return str(here) if here.exists() else (shutil.which("gcs-plan") or "gcs-plan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--quick", action="store_true", help="300-checkpoint fields, bundled, a small sweep, 1 run"
    )
    ap.add_argument(
        "--only",
        default="",
        help="comma-separated: "
        + ", ".join([*MAIN, "bundled", "reference", "sweep-obstacles", "sweep-checkpoints"]),
    )
    ap.add_argument("--timeout-s", type=float, default=600.0, help="cap on each run (reported as '> T s')")
    ap.add_argument(
        "--grid-timeout-s", type=float, default=0.0, help="cap on grid-planner runs (0: --timeout-s)"
    )
    ap.add_argument(
        "--repeats", type=int, default=3, help="runs per command (a run over 60 s is not repeated)"
    )
    ap.add_argument("--sweep-repeats", type=int, default=1)
    ap.add_argument("--planners", default="grid,visibility")
    ap.add_argument("--sweep-planners", default="visibility")
    ap.add_argument("--ref-seeds", type=int, default=3, help="seeds of the no-time-limit reference runs")
    ap.add_argument("--ref-stall-factor", type=float, default=4.0, help="reference stall = factor x 6 n")
    ap.add_argument("--ref-time-limit-s", type=float, default=1800.0, help="per GA run in the reference")
    ap.add_argument("--lkh", action="store_true", help="also the straight-line LKH tour (elkai)")
    ap.add_argument("--gcs-plan", default=default_gcs_plan(), help="the gcs-plan command (split on spaces)")
    ap.add_argument("--missions", default=str(Path(__file__).resolve().parent.parent / "missions"))
    ap.add_argument("--fields-dir", default="", help="write the fields here (default: a temp dir)")
    ap.add_argument("--write-fields", default="", metavar="DIR", help="only write every field to DIR")
    ap.add_argument("--json", default="", help="also write the raw figures to this JSON file")
    ap.add_argument("--no-warmup", action="store_true")
    args = ap.parse_args()
    args.gcs_plan = args.gcs_plan.split()
    args.planners = [p for p in args.planners.split(",") if p]
    args.sweep_planners = [p for p in args.sweep_planners.split(",") if p]
    if args.write_fields:
        d = Path(args.write_fields)
        d.mkdir(parents=True, exist_ok=True)
        for spec in [*MAIN.values(), *SWEEP_OBST, *SWEEP_CP]:
            gen = generate(spec)
            print(f"{write_field(gen, d)}: {spec.label()} {gen.kinds}")
        return
    if args.quick:
        args.repeats = min(args.repeats, 1) if "--repeats" not in sys.argv else args.repeats
        args.ref_seeds = min(args.ref_seeds, 2)
        args.ref_stall_factor = min(args.ref_stall_factor, 2.0)
        if "--timeout-s" not in sys.argv:
            args.timeout_s = 120.0
    everything = [
        "plan300",
        "plan1000",
        "plan3000",
        "pareto300",
        "bundled",
        "reference",
        "sweep-obstacles",
        "sweep-checkpoints",
    ]
    if args.quick:
        everything = ["plan300", "pareto300", "bundled", "reference", "sweep-obstacles", "sweep-checkpoints"]
    only = [s.strip() for s in args.only.split(",") if s.strip()] or everything
    unknown = set(only) - set(everything) - {"plan1000", "plan3000"}
    if unknown:
        ap.error(f"--only: unknown {sorted(unknown)}")
    plan_names = [n for n in ("plan300", "plan1000", "plan3000") if n in only]
    args.reference_for = plan_names if "reference" in only else []
    with tempfile.TemporaryDirectory(prefix="bench_scale-") as tmpd:
        tmp = Path(tmpd)
        b = Bench(args, tmp)
        b.out(
            f"# bench_scale ({time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} cores, load "
            f"{os.getloadavg()[0]:.1f}; gcs-plan: {' '.join(args.gcs_plan)})"
        )
        if not args.no_warmup:  # numba caches compiled once, outside the timings
            for p in ("grid", "visibility"):
                r = run_cli(
                    args.gcs_plan,
                    [
                        "plan",
                        str(Path(args.missions) / "scenario2.geojson"),
                        "-o",
                        str(tmp / f"warm-{p}"),
                        "--path-planner",
                        p,
                    ],
                    args.timeout_s,
                )
                print(f"  warm-up plan scenario2 {p}: {r.wall_s:.1f} s, exit {r.rc}")
        if plan_names:
            b.main_fields(plan_names)
        b.reference_table()
        if "pareto300" in only:
            b.pareto()
        if "bundled" in only:
            b.bundled()
        if "sweep-obstacles" in only:
            specs = QUICK_SWEEP_OBST if args.quick else SWEEP_OBST
            b.sweep("obstacles (300 checkpoints, 1.5 km)", specs, "obstacles", [s.obstacles for s in specs])
        if "sweep-checkpoints" in only:
            specs = QUICK_SWEEP_CP if args.quick else SWEEP_CP
            km = specs[0].size_m / 1000
            b.sweep(
                f"checkpoints ({specs[0].obstacles} obstacles, {km:g} km)",
                specs,
                "checkpoints",
                [s.checkpoints for s in specs],
            )
        b.out(f"\n(load average at the end {os.getloadavg()[0]:.1f})")
        if args.json:
            Path(args.json).write_text(json.dumps(b.results, indent=1, default=str) + "\n")


if __name__ == "__main__":
    main()
