"""Memetic GA: the paper's group-elitist GA whose mutated offspring are repaired by 2-opt/Or-opt.

Each generation splits the population into random groups; a group's best survives unchanged and the
rest are replaced by its children (swap, flip, slide, double bridge, or an order-preserving
single-point crossover with another member).  Local search then runs only around the changed edges,
so the mutations act as the kicks of an iterated local search and the population is its driver.
"""

from __future__ import annotations

import time

import numba
import numpy as np
from numba import njit

from gcs_planner.route.exact import brute_force
from gcs_planner.route.local_search import local_search, neighbour_lists, tour_length
from gcs_planner.route.matrix_check import checked_matrix
from gcs_planner.route.operators import BRIDGE, N_OPERATORS, mutate, order_crossover
from gcs_planner.route.options import Route, RouteOptions

CHUNK_SECONDS = 0.05
NN_NOISE = 0.1


@njit(inline="always")
def _nn_tour(dist, start, finish, noise, tour, pos, used):
    """Randomised nearest neighbour from the start; an open path keeps its finish for last."""
    n = dist.shape[0]
    used[:] = False
    cur = start
    used[cur] = True
    tour[0] = cur
    last = n
    if finish >= 0:
        used[finish] = True
        tour[n - 1] = finish
        last = n - 1
    for step in range(1, last):
        best = -1
        second = -1
        for j in range(n):
            if used[j]:
                continue
            if best < 0 or dist[cur, j] < dist[cur, best]:
                second = best
                best = j
            elif second < 0 or dist[cur, j] < dist[cur, second]:
                second = j
        if second >= 0 and np.random.random() < noise:
            best = second
        used[best] = True
        tour[step] = best
        cur = best
    used[:] = False
    for i in range(n):
        pos[tour[i]] = i


@njit(inline="always")
def _restart(pop, pos, lens, exact, dist, neigh, best, lo, hi, kicks, touched, queue, in_queue, eps, use_ls,
             or_opt, tmp):  # fmt: skip
    """A stalled population restarts from copies of its best, each kicked by several double bridges."""
    for m in range(pop.shape[0]):
        if m == best:
            continue
        pop[m][:] = pop[best]
        pos[m][:] = pos[best]
        # np.int64 rather than literals: a literal argument makes numba compile another specialization
        count = np.int64(0)
        for _ in range(kicks):
            c, _d = mutate(pop[m], pos[m], np.int64(BRIDGE), lo, hi, np.int64(0), touched[count:], tmp, dist)
            count += c
        if use_ls:
            local_search(pop[m], pos[m], dist, neigh, touched, count, queue, in_queue, eps, or_opt)
        lens[m] = tour_length(pop[m], dist)
        exact[m] = True


@njit(cache=True, nogil=True)
def _ga(pop, pos, lens, exact, dist, neigh, ints, reals, state, order):
    """The one compiled entry point (fewer entries, shorter cold start).

    ints = [start, finish or -1, lo, hi, group, window, n_ops, use_ls, or_opt, seed, max_gens,
    stall_limit, nn_init, regroup_every, restart_every, restart_kicks, seeded, members to initialise in this
    call]; reals = [crossover rate, eps, nn noise]; state = [generation, stall, best member, started,
    members initialised], `order` (the grouping) and `exact` (lens[m] summed over the tour rather than
    carried from its parent by the changed edges) persist between calls, so splitting a run into
    chunks never changes its result.
    """
    n = dist.shape[0]
    n_pop = pop.shape[0]
    start, finish, lo, hi = ints[0], ints[1], ints[2], ints[3]
    group, window, n_ops = ints[4], ints[5], ints[6]
    use_ls, or_opt, max_gens, stall_limit = ints[7] != 0, ints[8] != 0, ints[10], ints[11]
    cross_rate, eps, noise = reals[0], reals[1], reals[2]
    queue = np.empty(n, dtype=np.int64)
    tmp = np.empty(n, dtype=np.int64)
    in_queue = np.zeros(n, dtype=np.bool_)
    touched = np.empty(2 * n + 24, dtype=np.int64)
    if state[3] == 0:
        # the first population, ints[17] members per call (a huge population stays under the time cap)
        if state[4] == 0:
            np.random.seed(ints[9])
        all_nodes = np.arange(n)
        stop = min(n_pop, state[4] + max(1, ints[17]))
        for p in range(state[4], stop):
            if ints[16] != 0 and p == n_pop - 1:
                pass  # the caller's tour, already in place
            elif ints[12] != 0:
                _nn_tour(dist, start, finish, 0.0 if p == 0 else noise, pop[p], pos[p], in_queue)
            if use_ls:
                local_search(pop[p], pos[p], dist, neigh, all_nodes, n, queue, in_queue, eps, or_opt)
            lens[p] = tour_length(pop[p], dist)
        state[4] = stop
        if stop < n_pop:
            return
        state[2] = np.argmin(lens)
        state[3] = 1
    for _ in range(max_gens):
        if state[1] >= stall_limit:
            break
        best_before = lens[state[2]]
        if ints[14] > 0 and state[1] > 0 and state[1] % ints[14] == 0:
            _restart(pop, pos, lens, exact, dist, neigh, state[2], lo, hi, ints[15], touched, queue, in_queue,
                     eps, use_ls, or_opt, tmp)  # fmt: skip
        if state[0] % ints[13] == 0:
            order[:] = np.random.permutation(n_pop)
        for g in range(n_pop // group):
            members = order[g * group : (g + 1) * group]
            b = members[0]
            for m in members:
                if lens[m] < lens[b]:
                    b = m
            kid = 0
            for m in members:
                if m == b:
                    continue
                crossed = cross_rate > 0.0 and np.random.random() < cross_rate
                if crossed:
                    other = np.random.randint(n_pop - 1)
                    if other >= m:
                        other += 1
                    order_crossover(pop[m], pos[m], pop[b], pop[other], lo, hi, in_queue)
                    in_queue[:] = False
                    count = np.int64(0)
                    for i in range(n):
                        u = pop[m][i]
                        v = pop[m][(i + 1) % n]
                        pb = pos[b][u]
                        po = pos[other][u]
                        if (
                            pop[b][(pb + 1) % n] != v
                            and pop[b][(pb - 1) % n] != v
                            and pop[other][(po + 1) % n] != v
                            and pop[other][(po - 1) % n] != v
                        ):
                            touched[count] = u
                            touched[count + 1] = v
                            count += 2
                    length = 0.0
                else:
                    pop[m][:] = pop[b]
                    pos[m][:] = pos[b]
                    count, delta = mutate(pop[m], pos[m], kid % n_ops, lo, hi, window, touched, tmp, dist)
                    length = lens[b] + delta
                if use_ls:
                    length -= local_search(
                        pop[m], pos[m], dist, neigh, touched, count, queue, in_queue, eps, or_opt
                    )
                if crossed:
                    lens[m] = tour_length(pop[m], dist)
                    exact[m] = True
                else:  # the parent's length and the edges the kick and the repair changed
                    lens[m] = length
                    exact[m] = False
                kid += 1
        # the best by carried lengths, summed again before it counts (rounding must not fake progress)
        while True:
            best = state[2]
            for m in range(n_pop):
                if lens[m] < lens[best]:
                    best = m
            if exact[best]:
                break
            lens[best] = tour_length(pop[best], dist)
            exact[best] = True
        if lens[best] < best_before - eps:
            state[1] = 0
        else:
            state[1] += 1
        state[2] = best
        state[0] += 1


STALL_PER_NODE = 6
STALL_CAP = 6000  # idle generations at most (reached at 1000 nodes)


def default_stall(n: int) -> int:
    """Stall budget in generations: growing with n because each improvement gets rarer per kick, up to
    STALL_CAP, so that at thousands of nodes the run ends on this deterministic rule in seconds rather
    than on the wall-clock cap (a generation costs O(n) there; 6000 idle ones put a 3000-node route
    within ~0.3 % of the best the GA finds with no limit)."""
    return int(max(500, min(STALL_PER_NODE * n, STALL_CAP)))


def _working_matrix(dist: np.ndarray, start: int, finish: int) -> tuple[np.ndarray, float]:
    """Open paths become closed tours whose finish->start edge is so cheap no move will break it."""
    d = dist.copy()
    scale = float(d.max(initial=0.0))
    if start != finish:
        forced = 4.0 * scale + 1.0
        d[start, finish] = d[finish, start] = -forced
    return d, 1e-9 * max(scale, 1e-300)


def _as_route(dist: np.ndarray, order: np.ndarray, generations: int, stopped_by: str) -> Route:
    order = np.ascontiguousarray(order, dtype=np.int64)
    order.setflags(write=False)
    length = float(dist[order[:-1], order[1:]].sum()) if order.size > 1 else 0.0
    return Route(order=order, length=length, generations=generations, stopped_by=stopped_by)


def trivial_route(dist: np.ndarray, start: int, finish: int) -> np.ndarray | None:
    """Orders with at most one middle gene have a single answer."""
    n = dist.shape[0]
    middle = [i for i in range(n) if i not in (start, finish)]
    if len(middle) > 1:
        return None
    return np.array([start, *middle, finish], dtype=np.int64)


DEFAULT_OPTIONS = RouteOptions()


def solve_route(
    dist: np.ndarray,
    start: int,
    finish: int,
    options: RouteOptions = DEFAULT_OPTIONS,
    initial: np.ndarray | None = None,
) -> Route:
    """Shortest start..finish order visiting every other index once (closed tour when start == finish).

    `initial`, an order found some other way (start..finish), joins the first population, so the
    result is never longer than it.
    """
    return solve_with(dist, start, finish, options, paper=False, initial=initial)


def solve_with(
    dist: np.ndarray,
    start: int,
    finish: int,
    options: RouteOptions,
    paper: bool,
    initial: np.ndarray | None = None,
) -> Route:
    """Shared driver: `paper` starts from random chromosomes with only the paper's three mutations."""
    d, start, finish = checked_matrix(dist, start, finish)
    n = d.shape[0]
    simple = trivial_route(d, start, finish)
    if simple is not None:
        return _as_route(d, simple, 0, "exact")
    n_middle = n - (1 if start == finish else 2)
    if n_middle <= options.exact_max_middle:
        return _as_route(d, brute_force(d, start, finish), 0, "exact")
    seed_tour = None if initial is None or paper else _seed_tour(initial, n, start, finish)
    tour, generations, stopped_by = _run_ga(d, start, finish, options, paper, seed_tour)
    order = np.concatenate((tour, [start])) if start == finish else tour
    if order[0] != start or order[-1] != finish or np.unique(order[:n]).size != n:
        raise AssertionError(f"route planner bug: invalid order {order.tolist()}")
    return _as_route(d, order, generations, stopped_by)


def refine_route(
    dist: np.ndarray, order: np.ndarray, start: int, finish: int, options: RouteOptions = DEFAULT_OPTIONS
) -> Route:
    """`order` (start..finish) improved by 2-opt and Or-opt on `dist` until no move in the neighbour
    lists gains: the repair after some matrix entries the order uses turned out longer."""
    d, start, finish = checked_matrix(dist, start, finish)
    n = d.shape[0]
    if (
        trivial_route(d, start, finish) is not None
        or n - (1 if start == finish else 2) <= options.exact_max_middle
    ):
        return solve_with(d, start, finish, options, paper=False)
    tour = _seed_tour(order, n, start, finish).copy()
    pos = np.empty(n, dtype=np.int64)
    pos[tour] = np.arange(n)
    work_d, eps = _working_matrix(d, start, finish)
    neigh = neighbour_lists(work_d, options.neighbours)
    local_search(
        tour, pos, work_d, neigh, np.arange(n, dtype=np.int64), np.int64(n), np.empty(n, dtype=np.int64),
        np.zeros(n, dtype=np.bool_), eps, options.or_opt,
    )  # fmt: skip
    out = np.concatenate((tour, [start])) if start == finish else tour
    if out[0] != start or out[-1] != finish:
        raise AssertionError(f"route planner bug: invalid refined order {out.tolist()}")
    return _as_route(d, out, 0, "refined")


def _random_population(pop: np.ndarray, pos: np.ndarray, start: int, finish: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = pop.shape[1]
    middle = np.array([i for i in range(n) if i not in (start, finish)], dtype=np.int64)
    for p in range(pop.shape[0]):
        pop[p, 0] = start
        pop[p, 1 : 1 + middle.size] = rng.permutation(middle)
        if start != finish:
            pop[p, -1] = finish
        pos[p, pop[p]] = np.arange(n)


def _seed_tour(initial: np.ndarray, n: int, start: int, finish: int) -> np.ndarray:
    """A start..finish order as a GA chromosome (a closed tour drops its repeated start)."""
    order = np.asarray(initial, dtype=np.int64).ravel()
    if start == finish and len(order) == n + 1 and order[-1] == start:
        order = order[:-1]
    if len(order) != n or order[0] != start or (start != finish and order[-1] != finish):
        raise ValueError(f"initial order must run from {start} to {finish} over all {n} indices")
    if not np.array_equal(np.sort(order), np.arange(n)):
        raise ValueError("initial order must visit every index exactly once")
    return order


def _run_ga(
    dist: np.ndarray,
    start: int,
    finish: int,
    options: RouteOptions,
    paper: bool,
    seed_tour: np.ndarray | None = None,
) -> tuple[np.ndarray, int, str]:
    n = dist.shape[0]
    work_d, eps = _working_matrix(dist, start, finish)
    use_ls = options.local_search and not paper
    neigh = neighbour_lists(work_d, options.neighbours if use_ls else 1)
    closed = start == finish
    lo, hi = 1, (n - 1 if closed else n - 2)
    n_ops = 3 if paper else N_OPERATORS
    stall_limit = options.stall_generations or default_stall(n)
    restart_every = 0 if paper or options.restarts == 0 else max(1, stall_limit // (options.restarts + 1))
    restart_kicks = max(1, min(options.restart_kicks or max(2, n // 30), (2 * n) // 12))
    max_gens = options.max_generations if options.max_generations is not None else 1 << 40
    pop = np.empty((options.population, n), dtype=np.int64)
    pos = np.empty_like(pop)
    lens = np.empty(options.population, dtype=np.float64)
    exact = np.ones(options.population, dtype=np.bool_)
    if paper:
        _random_population(pop, pos, start, finish, options.seed)
    if seed_tour is not None:
        pop[-1] = seed_tour
        pos[-1, seed_tour] = np.arange(n)
    ints = np.array(
        [start, -1 if closed else finish, lo, hi, options.group_size, options.mutation_window, n_ops, use_ls,
         options.or_opt, options.seed, 0, stall_limit, not paper, options.regroup_every, restart_every,
         restart_kicks, seed_tour is not None, 1],
        dtype=np.int64,
    )  # fmt: skip
    reals = np.array([options.crossover_rate, eps, NN_NOISE], dtype=np.float64)
    state = np.zeros(5, dtype=np.int64)
    order = np.arange(options.population, dtype=np.int64)
    args = (pop, pos, lens, exact, work_d, neigh, ints, reals, state, order)
    _compiled(_ga, args)
    t0 = time.perf_counter()
    chunk = 0
    while True:
        if state[3] and state[1] >= stall_limit:
            stopped_by = "stall"
            break
        if state[3] and state[0] >= max_gens:
            stopped_by = "generations"
            break
        if state[4] and time.perf_counter() - t0 >= options.time_limit_s:
            stopped_by = "time"
            break
        ints[10] = min(chunk, max_gens - state[0])
        c0 = time.perf_counter()
        _ga(*args)
        spent = time.perf_counter() - c0
        left = options.time_limit_s - (time.perf_counter() - t0)
        budget = max(min(CHUNK_SECONDS, left), 1e-3)
        scale = min(4.0, budget / max(spent, 1e-6))
        if state[3]:
            chunk = max(1, int(max(chunk, 1) * scale))
        else:
            ints[17] = max(1, int(ints[17] * scale))
    if not state[3]:  # the cap struck while the first population was being built: its best so far
        return _best_initialised(pop, lens, int(state[4]), work_d, seed_tour), 0, stopped_by
    return pop[int(state[2])].copy(), int(state[0]), stopped_by


def _compiled(kernel, args: tuple) -> None:
    """Compile `kernel` for these arguments (or load it from numba's cache) before the clock
    starts: on a cold cache that takes seconds, which must not count against the time cap (it cut
    the first route after an install short: 300 points, 13 629 m after 0 generations instead of
    13 044 m)."""
    kernel.compile(tuple(numba.typeof(a) for a in args))


def _best_initialised(
    pop: np.ndarray, lens: np.ndarray, count: int, dist: np.ndarray, seed_tour: np.ndarray | None
) -> np.ndarray:
    """The shortest of the first `count` members, or the caller's tour when that is shorter."""
    k = int(np.argmin(lens[:count]))
    best = pop[k].copy()
    if seed_tour is not None:
        closed = np.concatenate((seed_tour, seed_tour[:1]))
        seed_len = float(dist[closed[:-1], closed[1:]].sum())
        if seed_len < lens[k]:
            best = seed_tour.copy()
    return best
