"""The flight-time model against flights of the real SITLs (vehicle seconds, arm to disarm, the
tool's own missions as `gcs-plan upload --sitl px4|ardupilot` flew them) and against the physics
of a jerk-limited speed change."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.cli.args import plan_options
from gcs_planner.cli.options import PLANNING, defaults
from gcs_planner.mission import MissionOptions, build_mission
from gcs_planner.mission.flight_profile import flight_profile
from gcs_planner.plan import flight_time as ft
from gcs_planner.plan.pipeline import plan_field

MISSIONS = Path(__file__).resolve().parents[2] / "missions"

# flown arm -> disarm, vehicle seconds (ArduCopter 4.7.0-dev SITL, PX4 SIH; benchmarks/bench_flight_time.py)
FLOWN = {
    ("fig5_nine", "ardupilot"): (203.0, 203.6),
    ("scenario1", "ardupilot"): (938.6, 939.5),
    ("fig5_nine", "px4"): (185.0, 191.0),
    ("scenario1", "px4"): (805.0, 805.0),
}


@pytest.fixture(scope="module")
def routes():
    return {name: plan_field(MISSIONS / f"{name}.geojson", plan_options(defaults(PLANNING))).route
            for name in ("fig5_nine", "scenario1")}  # fmt: skip


@pytest.mark.parametrize(("field", "dialect"), list(FLOWN))
def test_the_model_is_within_5_percent_of_the_real_flights(routes, field, dialect):
    mission = build_mission(routes[field], MissionOptions(), dialect)
    limits = ft.VehicleLimits(dialect)
    planned = ft.estimate(flight_profile(mission, limits), limits).total_s
    lo, hi = FLOWN[(field, dialect)]
    assert lo * 0.95 <= planned <= hi * 1.05, (planned, lo, hi)


def test_jerk_limited_speed_change():
    a, j = 2.5, 1.0
    assert ft.t_acc(1.0, a, j) == pytest.approx(2.0)  # 2 sqrt(v/J) below A^2 / J = 6.25 m/s
    assert ft.t_acc(10.0, a, j) == pytest.approx(10 / 2.5 + 2.5)  # v/A + A/J above it
    assert ft.t_acc(0.0, a, j) == 0.0


@settings(max_examples=80, deadline=None)
@given(st.floats(0.5, 400), st.floats(1, 12), st.floats(0.5, 5), st.floats(0.5, 8))
def test_stop_to_stop_legs(length, v, a, j):
    t, vp = ft.stop_to_stop(length, v, a, j)
    assert 0 < vp <= v + 1e-9
    if vp < v - 1e-6:  # too short to reach v: accelerating and braking cover the leg exactly
        assert vp * ft.t_acc(vp, a, j) == pytest.approx(length, rel=1e-6)
        assert t == pytest.approx(2 * ft.t_acc(vp, a, j))
    else:
        assert t == pytest.approx(length / v + ft.t_acc(v, a, j))
    assert t >= length / v - 1e-9  # never faster than cruising all the way
    t2, _ = ft.stop_to_stop(length * 1.5, v, a, j)
    assert t2 > t


def _profile(n_stops: int, hold: float = 2.0, speed: float = 5.0, end: str = "rtl") -> ft.FlightProfile:
    wps = tuple(ft.Waypoint((60.0 * (i + 1), 20.0 * (i % 2)), hold, speed) for i in range(n_stops))
    return ft.FlightProfile(25.0, 25.0, wps, end)  # type: ignore[arg-type]


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_more_stops_longer_holds_higher_climbs_take_longer(dialect):
    lim = ft.VehicleLimits(dialect)  # type: ignore[arg-type]

    def total(p: ft.FlightProfile) -> float:
        return ft.estimate(p, lim).total_s

    base = _profile(6)
    assert total(_profile(7)) > total(base)
    assert total(_profile(6, hold=5.0)) > total(base) + 6 * 2.9
    higher = ft.FlightProfile(60.0, 60.0, base.waypoints, "rtl")
    assert total(higher) > total(base)
    fast = total(_profile(6, speed=8.0))
    assert fast < total(base)
    assert math.isinf(ft.estimate(_profile(6, end="loiter"), lim).total_s)
    est = ft.estimate(base, lim)
    assert est.airborne_s < est.total_s and sum(est.phases.values()) == pytest.approx(est.total_s)


def test_vehicle_parameters_change_the_estimate():
    p = _profile(6)
    slow = ft.VehicleLimits("ardupilot", {"WPNAV_SPEED_UP": 100.0, "RTL_LOIT_TIME": 20000.0})
    base = ft.VehicleLimits("ardupilot")
    extra = ft.estimate(p, slow).total_s - ft.estimate(p, base).total_s
    assert extra == pytest.approx(25 / 1.0 - 25 / 2.5 + 15.0, abs=0.5)  # slower climb, longer loiter
    assert (
        base.acceptance_radius_m == 2.0
        and ft.VehicleLimits("px4", {"NAV_ACC_RAD": 3.0}).acceptance_radius_m == 3.0
    )
