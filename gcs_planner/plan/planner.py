"""RP + PP + CP: the planning pipeline from a projected field to a collision-free route (ENU).

The Route Planner runs directly on the obstacle-aware distance matrix, so a detour that passes
nearer another checkpoint re-sequences the route by itself (paper Fig. 4d, Fig. 12). The paper's
own sequence — a straight-line TSP first, then A* detours for the colliding legs only — is kept as
`paper_mode_length_m` so the gain is visible. Checkpoints inside obstacles are relocated by the
Coverage Planner, alternating with the Route Planner until the route is stable.
"""

from __future__ import annotations

import hashlib
import itertools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Generic, Literal, TypeVar

import numpy as np

from gcs_planner.coverage.candidates import FieldCache
from gcs_planner.coverage.lens import coverage_loss_pct
from gcs_planner.coverage.metric import ExactMetric, GridMetric, Metric
from gcs_planner.coverage.rounds import nearest_visits, relocate_pass, relocation_candidates
from gcs_planner.errors import PlanningError
from gcs_planner.field.grid import Grid
from gcs_planner.field.nodes import node_points
from gcs_planner.field.scene import Scene
from gcs_planner.path.legs import LegCache, Legs, compute_legs, pair_lengths
from gcs_planner.plan.result import Plan
from gcs_planner.route import Route, RouteOptions, refine_route, solve_route

PathPlanner = Literal["grid", "visibility"]
T = TypeVar("T")


@dataclass(frozen=True)
class PlanOptions:
    """Planning knobs; `search_radius_m` None means the field's mission value."""

    seed: int = 0
    time_limit_s: float = 10.0
    path_planner: PathPlanner = "visibility"
    search_radius_m: float | None = None
    d_weight: float = 1.0  # weight on the offset d in a + b + w * d (1: the paper's rule)
    cp_rounds: int = 4  # bound on CP <-> RP alternations
    route: RouteOptions = field(default_factory=RouteOptions)
    paper_mode: bool = True  # also compute the paper's straight-line-first sequence


class PlanCache:
    """What repeated plans of one scene share: legs (per pair or per point), the Coverage Planner's
    metric (distance fields or the same exact legs), routes by matrix."""

    def __init__(self) -> None:
        self.legs = LegCache()
        self.fields = FieldCache()
        self._metric: Metric | None = None
        self._routes: dict[bytes, Route] = {}

    def metric(self, scene: Scene, grid: Grid | None, planner: PathPlanner) -> Metric:
        """The Coverage Planner's metric for the Path Planner in use (built once)."""
        if self._metric is None:
            if planner == "visibility":
                self._metric = ExactMetric(scene, self.legs.exact_legs(scene, grid))
            else:
                assert grid is not None, "the grid planner needs a grid"
                self._metric = GridMetric(scene, grid, self.fields)
        return self._metric

    def leg_lengths(
        self, scene: Scene, grid: Grid | None, planner: PathPlanner, a: np.ndarray, b: np.ndarray
    ):
        """Lengths of the legs a[k] -> b[k] the Path Planner would fly (no matrix)."""
        return pair_lengths(scene, grid, a, b, self.legs, planner)

    def route(
        self, dist: np.ndarray, finish: int, options: RouteOptions, initial: np.ndarray | None = None
    ) -> Route:
        """solve_route, memoised on the matrix: sweep candidates often arrive at the same points."""
        h = hashlib.blake2b(np.ascontiguousarray(dist, dtype=np.float64).data, digest_size=16)
        h.update(repr((finish, options)).encode())
        if initial is not None:
            h.update(np.asarray(initial, dtype=np.int64).tobytes())
        key = h.digest()
        got = self._routes.get(key)
        if got is None:
            got = self._routes[key] = solve_route(dist, 0, finish, options, initial)
        return got


def euclidean(points: np.ndarray) -> np.ndarray:
    return np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))


def route_checkpoints(route: Route, first: int) -> np.ndarray:
    """Checkpoint indices in visiting order from a node route."""
    order = np.asarray(route.order)
    return order[(order >= first)] - first


def assemble(legs: Legs, node_order: np.ndarray, first: int) -> tuple[np.ndarray, np.ndarray, float]:
    """The whole polyline along a node order, and where each checkpoint sits on it."""
    pieces = [legs.points[node_order[0]][None]]
    where: dict[int, int] = {}
    count = 1
    for a, b in itertools.pairwise(node_order):
        leg = legs.path(int(a), int(b))
        pieces.append(leg[1:])
        count += len(leg) - 1
        if b >= first:
            where[int(b) - first] = count - 1
    path = np.vstack(pieces)
    length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
    n = len(legs.points) - first
    return path, np.array([where[i] for i in range(n)], dtype=np.int64), length


def plan_route(
    scene: Scene, grid: Grid | None, options: PlanOptions = PlanOptions(), cache: PlanCache | None = None
) -> Plan:
    """Plan the field: RP on obstacle-aware distances, PP legs, CP relocations until stable."""
    t0 = time.perf_counter()
    cache = cache or PlanCache()
    ropts = replace(options.route, seed=options.seed, time_limit_s=options.time_limit_s)
    n = len(scene.points)
    radius = scene.mission.search_radius_m if options.search_radius_m is None else options.search_radius_m
    metric = cache.metric(scene, grid, options.path_planner)

    base, finish, first = node_points(scene, scene.points)
    # the straight-line tour (the paper's first step, and a figure of the summary) is searched beside
    # the legs and the obstacle-aware route: the GA runs without the GIL, and it is needed last
    straight = _Beside(cache.route, euclidean(base), finish, ropts)

    cands = relocation_candidates(scene, metric, radius)
    visit = nearest_visits(scene, cands)

    legs = _legs(scene, grid, visit, options.path_planner, cache)
    route = _route(legs, finish, ropts, cache)
    rounds = 0
    for rounds in range(1, options.cp_rounds + 1):
        if not cands:
            rounds = 0
            break
        moved = relocate_pass(scene, metric, np.asarray(route.order), first, visit, cands, options.d_weight)
        if not moved:
            break
        # only the relocated points moved (by at most R): the order is repaired around them by the
        # GA's own local search rather than searched again from scratch
        legs = _legs(scene, grid, visit, options.path_planner, cache)
        route = _route(legs, finish, ropts, cache, repair=route.order)

    # The paper's sequence (straight-line TSP, then detours) on the same matrix: the GA can stall
    # above it on large obstacle-aware matrices (the estate field), so it is then run again with that
    # order in its population; the tool never flies a longer route than the paper's method would.
    # (Sweep candidates skip it: only their objectives count; the pick is planned again with it.)
    sl_route = straight.result()
    sl_order = route_checkpoints(sl_route, first)
    node_order = np.asarray(route.order)
    paper_nodes = None
    if options.paper_mode:
        paper_nodes = np.asarray(cache.route(euclidean(node_points(scene, visit)[0]), finish, ropts).order)
        legs.resolve(paper_nodes[:-1], paper_nodes[1:])
        paper_matrix_len = float(legs.dist[paper_nodes[:-1], paper_nodes[1:]].sum())
        if paper_matrix_len < route.length - 1e-9:
            route = _route(legs, finish, ropts, cache, initial=paper_nodes)
        node_order = np.asarray(route.order)
        if paper_matrix_len < route.length - 1e-9:
            node_order = paper_nodes  # a guard: the seeded GA never returns worse than its seed
    path, vertex, length = assemble(legs, node_order, first)
    paper_len = assemble(legs, paper_nodes, first)[2] if paper_nodes is not None else None
    offset = np.hypot(*(visit - scene.points).T)
    relocated = np.zeros(n, dtype=bool)
    relocated[list(cands)] = True
    widened = np.zeros(n, dtype=bool)
    for i, c in cands.items():
        widened[i] = c.widened
    loss = np.where(relocated, coverage_loss_pct(scene.radii, offset), 0.0) if n else np.zeros(0)
    return Plan(
        scene=scene,
        grid=grid,
        order=node_order[node_order >= first] - first,
        visit_xy=visit,
        relocated=relocated,
        widened=widened,
        offset_m=np.where(relocated, offset, 0.0),
        coverage_loss_pct=loss,
        path=path,
        visit_vertex=vertex,
        length_m=length,
        straight_line_tour_m=float(sl_route.length),
        straight_line_order=sl_order,
        paper_mode_length_m=paper_len,
        search_radius_m=radius,
        d_weight=options.d_weight,
        cp_rounds_used=rounds,
        planning_time_s=time.perf_counter() - t0,
        seed=options.seed,
    )


class _Beside(Generic[T]):
    """fn(*args) on a daemon thread (an interrupted command exits without waiting for it)."""

    def __init__(self, fn: Callable[..., T], *args: object):
        self._out: list[tuple[bool, Any]] = []
        self._thread = threading.Thread(target=self._run, args=(fn, args), daemon=True)
        self._thread.start()

    def _run(self, fn: Callable[..., T], args: tuple[object, ...]) -> None:
        try:
            self._out.append((True, fn(*args)))
        except BaseException as exc:  # handed to the caller's thread
            self._out.append((False, exc))

    def result(self) -> T:
        self._thread.join()
        ok, value = self._out[0]
        if not ok:
            raise value
        return value


def _route(
    legs: Legs,
    finish: int,
    options: RouteOptions,
    cache: PlanCache,
    initial: np.ndarray | None = None,
    repair: np.ndarray | None = None,
) -> Route:
    """The GA's route on the matrix (or `repair`, an order 2-opt / Or-opt improve), then every leg it
    flies made exact: where one was only a lower bound (Legs.known) its true length goes in and the
    local search repairs the order, until the route uses exact legs only; its length is then what
    it flies."""
    if repair is None:
        route = cache.route(legs.dist, finish, options, initial)
    else:
        route = refine_route(legs.dist, repair, 0, finish, options)
    while legs.resolve(route.order[:-1], route.order[1:]):
        route = refine_route(legs.dist, route.order, 0, finish, options)
    return route


def _legs(scene: Scene, grid: Grid | None, visit: np.ndarray, planner: PathPlanner, cache: PlanCache) -> Legs:
    points, _finish, first = node_points(scene, visit)
    try:
        return compute_legs(scene, grid, points, planner, cache=cache.legs)
    except PlanningError as exc:
        bad = [int(i) for i in getattr(exc, "unreachable", [])]
        if not bad:
            raise
        names = [("start" if i == 0 else "finish") if i < first else scene.names[i - first] for i in bad]
        raise PlanningError(
            f"cannot reach {', '.join(repr(n) for n in names)}: enclosed by obstacles or the boundary"
        ) from None
