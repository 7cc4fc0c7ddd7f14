"""Pictures of fields and routes (matplotlib, headless)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from gcs_planner.field.grid import Grid
from gcs_planner.field.scene import Scene
from gcs_planner.mission.files import write_atomic

LABEL_MAX = 150  # checkpoints labelled (names, visit order) up to this many; beyond, text would hide the map


def _polys(ax: Axes, geoms, **style) -> None:
    """Polygon exteriors as one collection (one artist, not one patch per obstacle)."""
    from matplotlib.collections import PolyCollection

    rings = []
    for geom in geoms if isinstance(geoms, (list, tuple)) else [geoms]:
        for part in getattr(geom, "geoms", [geom]):
            if not part.is_empty:
                rings.append(np.asarray(part.exterior.coords))
    if rings:
        ax.add_collection(PolyCollection(rings, closed=True, **style), autolim=True)


def draw_field(ax: Axes, scene: Scene, grid: Grid | None = None, label_points: bool = True) -> None:
    """Obstacles (raw filled, margin outlined), blocked cells, boundary, start/finish, checkpoints."""
    if grid is not None:
        rows, cols = grid.shape
        extent = (grid.x0, grid.x0 + cols * grid.cell_m, grid.y0, grid.y0 + rows * grid.cell_m)
        ax.imshow(
            np.where(grid.blocked, 1.0, np.nan),
            origin="lower",
            extent=extent,
            cmap="Greys",
            vmin=0,
            vmax=2.5,
            interpolation="nearest",
            zorder=0,
        )
    _polys(ax, scene.inflated, facecolor="none", edgecolor="tab:orange", linestyle="--", linewidth=0.8)
    _polys(ax, list(scene.obstacles), facecolor="tab:green", alpha=0.55, edgecolor="darkgreen", linewidth=0.8)
    if scene.boundary is not None:
        x, y = scene.boundary.exterior.xy
        ax.plot(x, y, color="black", linewidth=1.2)
    pts = scene.points
    bad = scene.unreachable
    ax.scatter(pts[~bad, 0], pts[~bad, 1], s=14, color="tab:blue", zorder=3)
    ax.scatter(pts[bad, 0], pts[bad, 1], s=22, color="tab:red", marker="x", zorder=3)
    if label_points and len(pts) <= LABEL_MAX:
        for (x, y), name in zip(pts, scene.names, strict=True):
            ax.annotate(name, (x, y), textcoords="offset points", xytext=(3, 3), fontsize=6)
    ax.scatter([scene.start[0]], [scene.start[1]], s=70, marker="^", color="black", zorder=4, label="start")
    if not scene.finish_is_start:
        ax.scatter(
            [scene.finish[0]], [scene.finish[1]], s=70, marker="s", color="black", zorder=4, label="finish"
        )
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")


def _figure(size: tuple[float, float]) -> tuple[Figure, Axes]:
    """An Agg figure without pyplot: no backend resolution or figure manager (a quarter of a
    second of `plan`'s start), and nothing to close."""
    fig = Figure(figsize=size, dpi=110)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def new_figure() -> tuple[Figure, Axes]:
    # fixed margins: bbox_inches="tight" would draw the figure twice (a third of `plan`'s output time)
    fig, ax = _figure((9, 9))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.95)
    return fig, ax


def png(fig: Figure) -> bytes:
    """The figure as PNG bytes: drawn in memory, so a picture joins its command's output set whole."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def save(fig: Figure, path: Path) -> None:
    """Write atomically (regular files only) so a failed run leaves no half-written picture."""
    write_atomic(Path(path), png(fig))


def plot_field(scene: Scene, grid: Grid, path: Path) -> None:
    save(_field_figure(scene, grid), path)


def field_png(scene: Scene, grid: Grid) -> bytes:
    return png(_field_figure(scene, grid))


def _field_figure(scene: Scene, grid: Grid) -> Figure:
    fig, ax = new_figure()
    draw_field(ax, scene, grid)
    ax.set_title(
        f"{len(scene.points)} checkpoints, {len(scene.obstacles)} obstacle polygons, "
        f"grid {grid.shape[1]}x{grid.shape[0]} @ {grid.cell_m:g} m (red x: inside an obstacle)"
    )
    ax.legend(loc="upper right", fontsize=7)
    return fig


def plot_route(plan, path: Path, title: str = "") -> None:
    save(_route_figure(plan, title), path)


def route_png(plan, title: str = "", sorties: Sequence[Any] = (), labels: Sequence[str] = ()) -> bytes:
    return png(_route_figure(plan, title, sorties, labels))


def _route_figure(plan, title: str = "", sorties: Sequence[Any] = (), labels: Sequence[str] = ()) -> Figure:
    """The paper's Fig. 12 / 15 view: straight-line RP route dotted, final route solid, visit order.
    `sorties` (Plans, one per battery): each drawn in its own colour instead of the one route."""
    from matplotlib.patches import Circle

    scene = plan.scene
    fig, ax = new_figure()
    draw_field(ax, scene, None, label_points=False)
    nodes = np.vstack([scene.start[None], scene.points[plan.straight_line_order], scene.finish[None]])
    ax.plot(
        nodes[:, 0], nodes[:, 1], linestyle=":", color="grey", linewidth=1.0, label="RP only (straight lines)"
    )
    if sorties:
        colours = matplotlib.colormaps["tab10"]
        for k, sub in enumerate(sorties):
            ax.plot(
                sub.path[:, 0],
                sub.path[:, 1],
                color=colours(k % 10),
                linewidth=1.4,
                label=labels[k] if labels else f"sortie {k + 1}",
            )
            for j, i in enumerate(sub.order if len(plan.order) <= LABEL_MAX else []):
                x, y = sub.visit_xy[i]
                ax.annotate(
                    f"{k + 1}.{j + 1}:{sub.scene.names[i]}", (x, y), textcoords="offset points",
                    xytext=(3, 3), fontsize=6,
                )  # fmt: skip
    else:
        ax.plot(plan.path[:, 0], plan.path[:, 1], color="tab:blue", linewidth=1.4, label="RP + PP + CP")
        for k, i in enumerate(plan.order if len(plan.order) <= LABEL_MAX else []):
            x, y = plan.visit_xy[i]
            ax.annotate(
                f"{k + 1}:{scene.names[i]}", (x, y), textcoords="offset points", xytext=(3, 3), fontsize=6
            )
    for i in np.flatnonzero(plan.relocated):
        px, py = scene.points[i]
        ax.add_patch(
            Circle(
                (px, py), plan.search_radius_m, fill=False, linestyle="--", color="tab:purple", linewidth=0.7
            )
        )
        ax.plot([px, plan.visit_xy[i, 0]], [py, plan.visit_xy[i, 1]], color="tab:purple", linewidth=0.8)
        ax.scatter(
            [plan.visit_xy[i, 0]], [plan.visit_xy[i, 1]], s=26, marker="D", color="tab:purple", zorder=5
        )
    ax.set_title(title or f"path {plan.length_m:.0f} m, coverage loss {plan.mean_coverage_loss_pct:.1f} %")
    ax.legend(loc="upper right", fontsize=7)
    return fig


def plot_pareto(cands, chosen: int, path: Path, title: str = "") -> None:
    save(_pareto_figure(cands, chosen, title), path)


def pareto_png(cands, chosen: int, title: str = "") -> bytes:
    return png(_pareto_figure(cands, chosen, title))


def _pareto_figure(cands, chosen: int, title: str = "") -> Figure:
    """The paper's Fig. 16: every candidate, the non-dominated front highlighted, the pick marked."""
    fig, ax = _figure((8, 5.5))
    length = np.array([c.path_length_m for c in cands])
    loss = np.array([c.coverage_loss_pct for c in cands])
    front = np.array([not c.dominated for c in cands])
    radius = np.array([c.radius_m for c in cands])
    sc = ax.scatter(
        loss[~front],
        length[~front],
        c=radius[~front],
        cmap="viridis",
        s=14,
        alpha=0.6,
        label="candidates (colour: R)",
    )
    order = np.argsort(loss[front])
    ax.plot(
        loss[front][order],
        length[front][order],
        "-o",
        color="tab:red",
        markersize=4,
        linewidth=1.2,
        label="non-dominated front",
    )
    ax.scatter(
        [loss[chosen]],
        [length[chosen]],
        s=160,
        facecolors="none",
        edgecolors="black",
        linewidths=2,
        label="chosen",
        zorder=5,
    )
    fig.colorbar(sc, ax=ax, label="search radius R (m)")
    ax.set_xlabel("mean coverage loss (%)")
    ax.set_ylabel("path length (m)")
    ax.set_title(title or f"{len(cands)} candidates, {int(front.sum())} non-dominated")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig
