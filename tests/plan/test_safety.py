"""The safety re-check fed hand-made bad routes: each names its violation, and the CLI exits 3
writing nothing.

The routes are drawn here in metres and converted with the test frame, never taken from the
planners: a re-check that never reports anything, or reports the wrong thing, fails these.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from fieldkit import SITE, make_field, rect

from gcs_planner.errors import SafetyError
from gcs_planner.field.frame import Frame
from gcs_planner.plan.georoute import GeoRoute, Uncoverable, Visit
from gcs_planner.plan.safety import MARGIN_TOLERANCE_M, check_route, ensure_safe

FRAME = Frame(*SITE)
MARGIN = 2.0
OBSTACLE = rect(40, 40, 60, 60)
BOUNDARY = rect(-50, -50, 150, 150)
CHECKPOINTS = [(100, 0), (0, 100)]
CROWN = rect(-30, 60, -10, 80)  # C3 sits under it at (-20, 70)


def args(with_crown: bool = False) -> tuple:
    pts = [*CHECKPOINTS, (-20, 70)] if with_crown else CHECKPOINTS
    obstacles = [OBSTACLE, CROWN] if with_crown else [OBSTACLE]
    return pts, obstacles, BOUNDARY


@pytest.fixture(scope="module")
def fld():
    pts, obstacles, boundary = args()
    return make_field(pts, obstacles, boundary, mission={"safety_margin_m": MARGIN})


def ll(x: float, y: float) -> tuple[float, float]:
    lat, lon = FRAME.latlon(np.asarray([[x, y]], dtype=float))[0]
    return float(lat), float(lon)


def route(fld, corners: list[tuple[float, float]], visits: dict[int, str] | None = None, **kw) -> GeoRoute:
    """start -> corners -> start; `visits`: path index -> checkpoint name (flown at the field's
    own lat/lon unless the corner is elsewhere)."""
    visits = {1: "C1", 3: "C2"} if visits is None else visits
    by_name = {c.name: c for c in fld.checkpoints}
    path = [(fld.start.lat, fld.start.lon)]
    for i, xy in enumerate(corners, start=1):
        cp = by_name.get(visits.get(i, ""))
        here = ll(*xy)
        if cp is not None and np.hypot(*(np.array(FRAME.xy(cp.lat, cp.lon)[0]) - xy)) < 1e-6:
            here = (cp.lat, cp.lon)
        path.append(here)
    path.append((fld.start.lat, fld.start.lon))
    visit_at = [-1] * len(path)
    vs = []
    for order, (i, name) in enumerate(sorted(visits.items())):
        visit_at[i] = order
        vs.append(Visit(order, name, *path[i]))
    return GeoRoute(
        home_lat=fld.start.lat,
        home_lon=fld.start.lon,
        home_amsl_m=0.0,
        path=tuple(path),
        visit_at=tuple(visit_at),
        visits=tuple(vs),
        **kw,
    )


GOOD = [(100, 0), (100, 100), (0, 100)]  # C1, a corner, C2: 40 m off the obstacle


def test_a_good_route_passes(fld) -> None:
    rep = ensure_safe(route(fld, GOOD), fld, MARGIN)
    assert rep.violations == () and rep.inside_boundary
    assert rep.min_clearance_m == pytest.approx(40.0, abs=1e-3)


def test_into_an_obstacle(fld) -> None:
    bad = route(fld, [(100, 0), (50, 50), (0, 100)])
    with pytest.raises(SafetyError, match=r"route segment 1 enters obstacle 'O1'") as err:
        ensure_safe(bad, fld, MARGIN)
    assert err.value.exit_code == 3 and "nothing was written" in str(err.value)
    assert check_route(bad, fld, MARGIN).min_clearance_m == 0.0


@pytest.mark.parametrize("gap", [0.5, 1.0, 1.9, MARGIN - 2 * MARGIN_TOLERANCE_M])
def test_inside_the_margin(fld, gap: float) -> None:
    """A corner `gap` m east of the obstacle's east side, the legs square to it."""
    bad = route(
        fld, [(100, 0), (100, 50), (60 + gap, 50), (100, 50.5), (100, 100), (0, 100)], {1: "C1", 6: "C2"}
    )
    rep = check_route(bad, fld, MARGIN)
    assert rep.min_clearance_m == pytest.approx(gap, abs=1e-3)
    assert rep.violations == (
        f"route segment 2 passes {gap:.2f} m from obstacle 'O1', inside the {MARGIN:g} m safety margin",
    )


def test_at_the_margin_passes(fld) -> None:
    ok = route(
        fld, [(100, 0), (100, 50), (60 + MARGIN, 50), (100, 50.5), (100, 100), (0, 100)], {1: "C1", 6: "C2"}
    )
    assert check_route(ok, fld, MARGIN).violations == ()
    # the same route against a larger margin is refused
    assert "inside the 2.5 m safety margin" in check_route(ok, fld, 2.5).violations[0]


def test_out_of_the_boundary(fld) -> None:
    bad = route(fld, [(100, 0), (100, 160), (0, 100)])
    rep = check_route(bad, fld, MARGIN)
    assert rep.violations == ("the route leaves the boundary",) and not rep.inside_boundary
    edge = route(fld, [(100, 0), (100, 149.9), (0, 100)])  # inside, near the edge
    assert check_route(edge, fld, MARGIN).inside_boundary


def test_a_checkpoint_skipped(fld) -> None:
    bad = route(fld, GOOD, {1: "C1"})  # flies over C2's place without visiting it
    assert check_route(bad, fld, MARGIN).violations == (
        "the route does not visit every checkpoint once (missing: C2)",
    )
    twice = route(fld, [*GOOD, (0, 100)], {1: "C1", 3: "C2", 4: "C2"})
    assert check_route(twice, fld, MARGIN).violations == (
        "the route does not visit every checkpoint once (missing: )",
    )


def test_a_relocation_not_reported(fld) -> None:
    moved = route(fld, [(100, 3), (100, 100), (0, 100)])  # C1 flown 3 m north, relocated=False
    assert check_route(moved, fld, MARGIN).violations == (
        "checkpoint 'C1' is flown at a moved position but not reported relocated",
    )
    v = moved.visits[0]
    reported = dataclasses.replace(
        moved,
        visits=(
            dataclasses.replace(v, relocated=True, original_lat=fld.checkpoints[0].lat, original_lon=0),
            moved.visits[1],
        ),
    )
    assert check_route(reported, fld, MARGIN).violations == ()


def test_a_visit_off_the_route_and_a_wrong_start(fld) -> None:
    good = route(fld, GOOD)
    off = dataclasses.replace(good, visit_at=(-1, -1, 0, 1, -1))  # C1 marked at the corner
    assert "checkpoint 'C1' is not on the route" in check_route(off, fld, MARGIN).violations
    shifted = dataclasses.replace(good, path=(ll(0, 1), *good.path[1:]))
    assert check_route(shifted, fld, MARGIN).violations == ("the route does not begin at the start",)


def test_uncoverable_must_lie_under_an_obstacle() -> None:
    pts, obstacles, boundary = args(with_crown=True)
    fld = make_field(pts, obstacles, boundary, mission={"safety_margin_m": MARGIN})
    c3 = fld.checkpoints[2]
    ok = route(fld, GOOD, uncoverable=(Uncoverable("C3", c3.lat, c3.lon),))
    assert check_route(ok, fld, MARGIN).violations == ()
    c1 = fld.checkpoints[0]
    around = [(100, -10), (100, 100), (0, 100)]  # C1 left out
    open_ = route(fld, around, {3: "C2"}, uncoverable=(Uncoverable("C1", c1.lat, c1.lon),))
    assert "the route does not visit" in check_route(open_, fld, MARGIN).violations[0]  # C3 not reported
    lying = route(
        fld, around, {3: "C2"},
        uncoverable=(Uncoverable("C1", c1.lat, c1.lon), Uncoverable("C3", c3.lat, c3.lon)),
    )  # fmt: skip
    assert check_route(lying, fld, MARGIN).violations == (
        "checkpoint 'C1' is reported uncoverable but lies in the open",
    )
    both = dataclasses.replace(ok, uncoverable=(Uncoverable("C1", c1.lat, c1.lon), *ok.uncoverable))
    assert (
        "checkpoint 'C1' is both visited and reported uncoverable"
        in check_route(both, fld, MARGIN).violations
    )
    stranger = dataclasses.replace(ok, uncoverable=(*ok.uncoverable, Uncoverable("Z9", c1.lat, c1.lon)))
    assert (
        "uncoverable checkpoint 'Z9' is not a checkpoint of the field"
        in check_route(stranger, fld, MARGIN).violations
    )
    elsewhere = dataclasses.replace(ok, uncoverable=(Uncoverable("C3", c1.lat, c1.lon),))
    assert check_route(elsewhere, fld, MARGIN).violations == (
        "uncoverable checkpoint 'C3' is not a checkpoint of the field",
    )
    # within the margin of the crown counts as under it
    near = make_field([*CHECKPOINTS, (-31.5, 70)], obstacles, boundary, mission={"safety_margin_m": MARGIN})
    c3n = near.checkpoints[2]
    assert (
        check_route(
            route(near, GOOD, uncoverable=(Uncoverable("C3", c3n.lat, c3n.lon),)), near, MARGIN
        ).violations
        == ()
    )
    far = make_field([*CHECKPOINTS, (-32.5, 70)], obstacles, boundary, mission={"safety_margin_m": MARGIN})
    c3f = far.checkpoints[2]
    assert check_route(
        route(far, GOOD, uncoverable=(Uncoverable("C3", c3f.lat, c3f.lon),)), far, MARGIN
    ).violations == ("checkpoint 'C3' is reported uncoverable but lies in the open",)


def test_several_violations_are_all_named(fld) -> None:
    bad = route(fld, [(100, 3), (50, 50), (100, 160)], {1: "C1"})
    with pytest.raises(SafetyError) as err:
        ensure_safe(bad, fld, MARGIN)
    msg = str(err.value)
    for part in ("enters obstacle 'O1'", "leaves the boundary", "missing: C2", "not reported relocated"):
        assert part in msg, part
    assert msg.startswith("safety check failed (this is a bug; nothing was written): ")


# -- from the mutation run of plan/safety.py: the edges of every test ----------------------------


def test_the_last_segment_and_a_repeated_vertex_are_checked(fld) -> None:
    last = route(fld, [*GOOD, (80, 80)])  # ... C2 -> (80, 80) -> start: the way home crosses O1
    assert check_route(last, fld, MARGIN).violations == ("route segment 4 enters obstacle 'O1'",)
    # a repeated vertex is no segment: the numbering skips it
    dup = route(fld, [(100, 0), (100, 0), (50, 50), (0, 100)], {1: "C1", 4: "C2"})
    assert check_route(dup, fld, MARGIN).violations == ("route segment 1 enters obstacle 'O1'",)


def test_half_a_metre_out_of_the_boundary_is_out(fld) -> None:
    out = route(fld, [(100, 0), (100, 150.5), (0, 100)])
    assert check_route(out, fld, MARGIN).violations == ("the route leaves the boundary",)


def test_a_stranger_visit_and_the_second_visit_off_the_route(fld) -> None:
    good = route(fld, GOOD)
    extra = dataclasses.replace(good, visits=(*good.visits, Visit(2, "Z9", *good.path[2])))
    assert check_route(extra, fld, MARGIN).violations == (
        "the route does not visit every checkpoint once (missing: )",
    )
    off = dataclasses.replace(good, visit_at=(-1, 0, 1, -1, -1))  # C2 marked at the corner
    assert "checkpoint 'C2' is not on the route" in check_route(off, fld, MARGIN).violations


def test_moved_south_and_half_a_metre_off_are_caught(fld) -> None:
    south = route(fld, [(100, -3), (100, 100), (0, 100)])  # smaller latitude than the checkpoint
    assert check_route(south, fld, MARGIN).violations == (
        "checkpoint 'C1' is flown at a moved position but not reported relocated",
    )
    good = route(fld, GOOD)
    v = dataclasses.replace(good.visits[0], lat=ll(100, 0.5)[0], relocated=True)  # the photo point
    apart = dataclasses.replace(good, visits=(v, good.visits[1]))  # 0.5 m from its path vertex
    assert check_route(apart, fld, MARGIN).violations == ("checkpoint 'C1' is not on the route",)


def test_a_start_within_a_millimetre_is_the_start(fld) -> None:
    good = route(fld, GOOD)
    near = dataclasses.replace(good, path=(ll(0, 0.0005), *good.path[1:]))
    assert check_route(near, fld, MARGIN).violations == ()


def test_uncoverable_at_exactly_the_margin_is_under_the_obstacle() -> None:
    _pts, obstacles, boundary = args(with_crown=True)
    at = make_field([*CHECKPOINTS, (-32.0, 70)], obstacles, boundary, mission={"safety_margin_m": MARGIN})
    c3 = at.checkpoints[2]
    ok = route(at, GOOD, uncoverable=(Uncoverable("C3", c3.lat, c3.lon),))
    assert check_route(ok, at, MARGIN).violations == ()


def test_a_two_vertex_route_across_a_notch_leaves_the_boundary() -> None:
    """Start to finish in one straight leg, across the notch of an L-shaped boundary."""
    notch = BOUNDARY.difference(rect(-50, 40, 60, 150))
    two = make_field([(100, 0)], [], notch, finish=(100, 100), mission={"safety_margin_m": MARGIN})
    r = GeoRoute(
        home_lat=two.start.lat, home_lon=two.start.lon, home_amsl_m=0.0,
        path=((two.start.lat, two.start.lon), (two.finish.lat, two.finish.lon)), visit_at=(-1, -1), visits=(),
    )  # fmt: skip
    assert check_route(r, two, MARGIN).violations == (
        "the route leaves the boundary",
        "the route does not visit every checkpoint once (missing: C1)",
    )


def test_every_reported_uncoverable_is_checked() -> None:
    pts, obstacles, boundary = args(with_crown=True)
    fld = make_field(pts, obstacles, boundary, mission={"safety_margin_m": MARGIN})
    c1, c2, c3 = fld.checkpoints
    # C3 reported at C2's place (north of it): not the field's C3
    north = route(fld, GOOD, uncoverable=(Uncoverable("C3", c2.lat, c2.lon),))
    assert check_route(north, fld, MARGIN).violations == (
        "uncoverable checkpoint 'C3' is not a checkpoint of the field",
    )
    # a stranger first does not stop the check of the next one
    around = [(100, -10), (100, 100), (0, 100)]
    two = route(
        fld, around, {3: "C2"},
        uncoverable=(Uncoverable("Z9", c1.lat, c1.lon), Uncoverable("C1", c1.lat, c1.lon),
                     Uncoverable("C3", c3.lat, c3.lon)),
    )  # fmt: skip
    assert check_route(two, fld, MARGIN).violations == (
        "uncoverable checkpoint 'Z9' is not a checkpoint of the field",
        "checkpoint 'C1' is reported uncoverable but lies in the open",
    )
