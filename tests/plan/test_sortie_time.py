"""Sortie times by parts equal the flight-time model's figure for the whole sortie flown as one
profile, written out here as build_mission writes the mission (corners, stops, the end)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.plan.flight_time import FlightProfile, VehicleLimits, Waypoint, estimate, stop_leg_s
from gcs_planner.plan.sortie_time import SortieTimes, StopRule


class FakeLegs:
    """Legs between random points, each with random corners (a detour round something)."""

    def __init__(self, rng: np.random.Generator, n: int):
        self.points = rng.uniform(-400, 400, size=(n, 2))
        self.points[0] = 0.0
        self._paths: dict[tuple[int, int], np.ndarray] = {}
        for i in range(n):
            for j in range(i + 1, n):
                k = int(rng.integers(0, 3))
                mid = self.points[i] + rng.uniform(0.2, 0.8, (k, 1)) * (self.points[j] - self.points[i])
                mid = mid + rng.uniform(-30, 30, (k, 2))
                self._paths[(i, j)] = np.vstack([self.points[i], np.sort(mid, axis=0), self.points[j]])

    def path(self, i: int, j: int) -> np.ndarray:
        return self._paths[(i, j)].copy() if i < j else self._paths[(j, i)][::-1].copy()

    def prefetch(self, i: int, js: list[int]) -> None:
        """Every path is made up front."""


def whole_profile(legs: FakeLegs, nodes: list[int], rule: StopRule, finish: int) -> FlightProfile:
    """The sortie as one mission: takeoff at home, corners hold 0, checkpoints hold, then RTL from
    the last corner (home itself gets no waypoint), or fly to the finish and land there."""
    wps: list[Waypoint] = []
    for a, b in itertools.pairwise(nodes):
        for p in legs.path(a, b)[1:-1]:
            wps.append(Waypoint((float(p[0]), float(p[1])), 0.0, rule.speed_m_s, rule.accept_m))
        end = legs.points[b]
        if b not in (0, finish):
            wps.append(Waypoint((float(end[0]), float(end[1])), rule.hold_s, rule.speed_m_s, rule.accept_m))
    last = legs.points[nodes[-1]]
    if nodes[-1] == 0 and rule.end == "rtl":
        return FlightProfile(rule.altitude_m, rule.altitude_m, tuple(wps), "rtl")
    wps.append(Waypoint((float(last[0]), float(last[1])), 0.0, rule.speed_m_s, rule.accept_m))
    return FlightProfile(
        rule.altitude_m, rule.altitude_m, tuple(wps), "land", (float(last[0]), float(last[1]))
    )


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.sampled_from(["px4", "ardupilot"]),
    st.sampled_from(["rtl", "land"]),
    st.integers(1, 5),
    st.booleans(),
    st.floats(2.0, 12.0),
)
def test_parts_sum_to_the_model_of_the_whole_sortie(
    seed: int, dialect: str, end: str, k: int, to_finish: bool, speed: float
) -> None:
    rng = np.random.default_rng(seed)
    n = 8
    legs = FakeLegs(rng, n)
    finish = 1 if to_finish else 0
    first = 2 if to_finish else 1
    hold = float(rng.integers(1, 4))
    rule = StopRule(VehicleLimits(dialect), 30.0, speed, hold, 2.0 if dialect == "px4" else 0.0, end)  # type: ignore[arg-type]
    times = SortieTimes(legs, finish, first, rule)  # type: ignore[arg-type]
    seq = [int(c) for c in rng.permutation(np.arange(first, n))[:k]]
    nodes = [0, *seq, finish]
    expected = estimate(whole_profile(legs, nodes, rule, finish), rule.limits).total_s
    assert times.sortie(nodes) == pytest.approx(expected, rel=1e-9, abs=1e-6)


def test_the_matrix_is_zero_between_home_nodes_and_out_differs_from_back() -> None:
    legs = FakeLegs(np.random.default_rng(1), 5)
    times = SortieTimes(legs, 1, 2, StopRule(VehicleLimits("px4"), 30.0, 5.0, 2.0, 2.0))  # type: ignore[arg-type]
    m = times.matrix([0, 1, 2, 3])
    assert m[0, 1] == m[1, 0] == 0.0
    assert m[0, 2] != m[2, 0]  # the takeoff is in the out leg, the landing in the way back
    with pytest.raises(ValueError):
        times(2, 2)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.sampled_from(["px4", "ardupilot"]),
    st.sampled_from(["rtl", "land"]),
    st.booleans(),
    st.floats(2.0, 12.0),
    st.sampled_from([0.0, 1.0, 3.0]),
    st.floats(3.0, 15.0),
)
def test_the_floor_is_never_above_a_leg(
    seed: int, dialect: str, end: str, to_finish: bool, speed: float, hold: float, cruise: float
) -> None:
    """`floor` lets the sortie moves pass over a candidate unpriced, so it must be below every
    leg the model prices: out, back, to the finish, between checkpoints; any hold (0: the stops
    become corners PX4 may merge), any mission speed, and a vehicle cruise / RTL speed that may be
    faster than the mission's."""
    rng = np.random.default_rng(seed)
    n = 7
    legs = FakeLegs(rng, n)
    finish = 1 if to_finish else 0
    first = 2 if to_finish else 1
    params = {"MPC_XY_CRUISE": cruise} if dialect == "px4" else {"RTL_SPEED": cruise * 100.0}
    limits = VehicleLimits(dialect, params)  # type: ignore[arg-type]
    rule = StopRule(limits, 30.0, speed, hold, 2.0 if dialect == "px4" else 0.0, end)  # type: ignore[arg-type]
    times = SortieTimes(legs, finish, first, rule)  # type: ignore[arg-type]
    for a, b in itertools.permutations(range(n), 2):
        if max(a, b) < first:
            continue
        assert times.floor(a, b) <= times(a, b) + 1e-9, (a, b)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(["px4", "ardupilot"]),
    st.floats(-300, 300),
    st.floats(-300, 300),
    st.floats(0.5, 400),
    st.floats(0, 6.28),
    st.sampled_from([0.0, 0.5, 1.0, 2.5]),
    st.floats(2.0, 12.0),
)
def test_a_straight_leg_is_the_piece_the_model_adds_for_it(
    dialect: str, x: float, y: float, length: float, heading: float, hold: float, speed: float
) -> None:
    """`stop_leg_s` against the model itself: a mission to A, and the same going on to B, differ
    by it whenever both are full stops; where the hold makes them none (0; under a second on
    ArduCopter, which keeps whole seconds) there is no such piece and it says so."""
    limits = VehicleLimits(dialect)  # type: ignore[arg-type]
    a = Waypoint((x, y), hold, speed, 0.0)
    b = Waypoint((x + length * np.cos(heading), y + length * np.sin(heading)), hold, speed, 0.0)
    piece = stop_leg_s(a.xy, b, limits)
    if hold == 0.0 or (dialect == "ardupilot" and hold < 1.0):
        assert piece is None
        return
    on = estimate(FlightProfile(30.0, 30.0, (a, b), "land", b.xy), limits).total_s
    there = estimate(FlightProfile(30.0, 30.0, (a,), "land", a.xy), limits).total_s
    assert piece == pytest.approx(on - there, rel=1e-9, abs=1e-9)
