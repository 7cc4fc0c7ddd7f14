"""Route planner: the visiting order of the checkpoints (a TSP / open-path TSP over a distance matrix)."""

from gcs_planner.route.ga import refine_route, solve_route
from gcs_planner.route.options import Route, RouteOptions
from gcs_planner.route.paper_ga import paper_ga

__all__ = ["Route", "RouteOptions", "paper_ga", "refine_route", "solve_route"]
