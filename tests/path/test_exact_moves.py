"""Exact moves near obstacles: every added move is clear (shapely), narrow gaps are threaded."""

from __future__ import annotations

import numpy as np
import shapely
from fieldkit import make_scene
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Point, box

from gcs_planner.field.grid import build_grid
from gcs_planner.path import legs as legs_mod
from gcs_planner.path.astar import astar
from gcs_planner.path.clearance import Clearance
from gcs_planner.path.exact_moves import refine
from gcs_planner.path.kernel import PaddedGrid, reverse
from gcs_planner.path.legs import compute_legs


def _moves_of(pg: PaddedGrid) -> tuple[np.ndarray, np.ndarray]:
    """Every allowed move as (from, to) padded flat indices."""
    v = np.flatnonzero(pg.mm)
    k = np.arange(len(pg.off))
    bits = (pg.mm[v][:, None] >> k[None, :]) & 1
    vi, ki = np.nonzero(bits)
    return v[vi], v[vi] + pg.off[ki]


def _centres(pg: PaddedGrid, grid, idx: np.ndarray) -> np.ndarray:
    rc = pg.rc(idx)
    return grid.centers(rc)


@st.composite
def crowded(draw):
    """A 60 m field of circles and rotated boxes that often leave gaps under two cells."""
    n = draw(st.integers(2, 9))
    parts = []
    for _ in range(n):
        x, y = draw(st.floats(5, 55)), draw(st.floats(5, 55))
        if draw(st.booleans()):
            parts.append(Point(x, y).buffer(draw(st.floats(1.0, 8.0)), quad_segs=draw(st.integers(2, 8))))
        else:
            w, h = draw(st.floats(1.0, 15.0)), draw(st.floats(1.0, 15.0))
            parts.append(affinity.rotate(box(x, y, x + w, y + h), draw(st.floats(0, 90)), origin="center"))
    return parts, draw(st.floats(0.3, 1.5))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded())
def test_every_move_is_exactly_clear_and_symmetric(case) -> None:
    parts, cell = case
    boundary = box(0, 0, 60, 60)
    scene = make_scene(parts, boundary, np.array([[1.0, 1.0]]))
    grid = build_grid(scene, cell_m=cell)
    clear = Clearance.from_scene(scene)
    pg = PaddedGrid(grid.blocked, 16)
    band = refine(pg, grid, clear)
    a, b = _moves_of(pg)
    # symmetric: move k from v is move reverse(k) from v + off[k]
    n = len(pg.off)
    for k in range(n):
        v = np.flatnonzero((pg.mm >> k) & 1)
        assert np.all((pg.mm[v + pg.off[k]] >> reverse(n, k)) & 1)
    # every move, old or added, is clear of the inflated obstacles and inside the boundary (shapely)
    lines = shapely.linestrings(np.stack([_centres(pg, grid, a), _centres(pg, grid, b)], axis=1))
    inflated = scene.inflated
    assert not shapely.intersects(inflated, lines).any()
    assert shapely.covers(boundary, lines).all()
    # band cells were blocked by the conservative raster, and their centres are free
    if len(band):
        rc = pg.rc(band)
        assert grid.blocked[rc[:, 0], rc[:, 1]].all()
        assert clear.points_free(grid.centers(rc)).all()
    # unrefined grids keep the corner rule: no move has a blocked target or side
    plain = PaddedGrid(grid.blocked, 16)
    for k in range(n):
        v = np.flatnonzero((plain.mm >> k) & 1)
        hit = plain.flat[v + plain.off[k]] | plain.flat[v + plain.s1[k]] | plain.flat[v + plain.s2[k]]
        assert not hit.any()


def test_a_gap_the_raster_closes_is_threaded() -> None:
    """Two crowns 2.2 m apart on a diagonal: no free cell path at 1 m, but the leg goes through."""
    d = np.array([1.0, 1.0]) / np.sqrt(2.0)
    r = 10.0
    c1 = np.array([50.0, 50.0]) - d * (r + 1.1)
    c2 = np.array([50.0, 50.0]) + d * (r + 1.1)
    wall = [Point(*c1).buffer(r, quad_segs=16), Point(*c2).buffer(r, quad_segs=16)]
    # the wall runs along the diagonal; close it off beyond the two crowns
    wall += [Point(*(c1 - d * 14)).buffer(6, quad_segs=16), Point(*(c2 + d * 14)).buffer(6, quad_segs=16)]
    n = np.array([-1.0, 1.0]) / np.sqrt(2.0)
    pts = np.array([[50, 50] + n * 12, [50, 50] - n * 12])
    boundary = box(0, 0, 100, 100)
    scene = make_scene(wall, boundary, pts)
    grid = build_grid(scene, cell_m=1.0)
    rc = grid.cells(pts)
    free = ~grid.blocked
    assert free[rc[0, 0], rc[0, 1]] and free[rc[1, 0], rc[1, 1]]
    _, conservative = astar(grid.blocked, rc[0], rc[1])
    legs_mod._last[:] = [None, None, None]
    legs = compute_legs(scene, grid, pts, planner="grid")
    ref = compute_legs(scene, grid, pts, planner="visibility")
    assert ref.dist[0, 1] < 25.0  # through the gap (24 m straight); round the wall is > 40 m
    assert conservative * grid.cell_m > 40.0  # the conservative cells only go round
    assert legs.dist[0, 1] <= ref.dist[0, 1] * 1.03
    path = legs.path(0, 1)
    assert Clearance.from_scene(scene).polyline_clear(path)
    assert not shapely.intersects(scene.inflated, shapely.linestrings(path))
