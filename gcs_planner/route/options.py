"""Route planner options and result, plain frozen data shared by the memetic GA and the paper baseline."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs_planner.errors import OptionError


@dataclass(frozen=True)
class RouteOptions:
    """Knobs of the route GA.

    The stop is deterministic for a given seed: no better route for `stall_generations` generations
    (None: max(500, 6 n), at most 6000) or `max_generations`.  `time_limit_s` is only a safety cap: a
    run that hits it (see `Route.stopped_by`) may differ from run to run.

    population / group_size: groups are drawn at random every `regroup_every` generations; each group's
    best survives and its other members are replaced by its mutated children (swap, flip, slide, double
    bridge, or with `crossover_rate` a single-point crossover).  mutation_window: how far apart the two
    points of a mutation may be (0 = anywhere, as in the paper).  neighbours: candidate list size of the
    local search (2-opt, plus Or-opt if `or_opt`).  restarts: times a stalled population is rebuilt from
    copies of its best kicked by `restart_kicks` double bridges (None: n/30).  exact_max_middle: up to
    this many middle genes the answer is enumerated exactly instead (0 forces the GA).
    """

    seed: int = 0
    time_limit_s: float = 10.0
    population: int = 20
    group_size: int = 5
    stall_generations: int | None = None
    max_generations: int | None = None
    neighbours: int = 10
    local_search: bool = True
    or_opt: bool = True
    mutation_window: int = 0
    crossover_rate: float = 0.03
    regroup_every: int = 1
    restarts: int = 1
    restart_kicks: int | None = None
    exact_max_middle: int = 8

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> OptionError:
            return OptionError(f"route option {name}={getattr(self, name)!r} {why}")

        if not 0 <= self.seed < 2**32:
            raise bad("seed", "must be within [0, 2**32)")
        if not self.time_limit_s > 0:
            raise bad("time_limit_s", "must be positive")
        if self.group_size < 2:
            raise bad("group_size", "must be at least 2")
        if self.population < self.group_size or self.population % self.group_size:
            raise bad("population", f"must be a positive multiple of group_size={self.group_size}")
        if self.stall_generations is not None and self.stall_generations < 1:
            raise bad("stall_generations", "must be at least 1")
        if self.max_generations is not None and self.max_generations < 0:
            raise bad("max_generations", "must be non-negative")
        if self.neighbours < 1:
            raise bad("neighbours", "must be at least 1")
        if 0 < self.mutation_window < 3:
            raise bad("mutation_window", "must be 0 (anywhere) or at least 3")
        if self.restarts < 0:
            raise bad("restarts", "must be non-negative")
        if self.restart_kicks is not None and self.restart_kicks < 1:
            raise bad("restart_kicks", "must be at least 1")
        if self.regroup_every < 1:
            raise bad("regroup_every", "must be at least 1")
        if not 0.0 <= self.crossover_rate <= 1.0:
            raise bad("crossover_rate", "must be within [0, 1]")


@dataclass(frozen=True, eq=False)
class Route:
    """`order` runs start..finish (a closed tour repeats the start); `length` sums its matrix edges."""

    order: np.ndarray
    length: float
    generations: int = 0
    stopped_by: str = "exact"
