"""The paper's plain GA (random chromosomes; swap, flip, slide; group elitism; no local search) baseline."""

from __future__ import annotations

import numpy as np

from gcs_planner.route.ga import solve_with
from gcs_planner.route.options import Route, RouteOptions

PAPER_OPTIONS = RouteOptions(
    population=200,
    group_size=4,
    stall_generations=2000,
    local_search=False,
    mutation_window=0,
    crossover_rate=0.1,
)


def paper_ga(dist: np.ndarray, start: int, finish: int, options: RouteOptions = PAPER_OPTIONS) -> Route:
    """Same stop rules and validation as `solve_route`; local search and the double bridge are never used."""
    return solve_with(dist, start, finish, options, paper=True)
