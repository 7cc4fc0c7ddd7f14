"""The battery warning before arming: the vehicle's own estimate first, else the consumption seen
in the flights of this connection; nothing when neither is known."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

from gcs_planner.vehicle.battery import BatteryReading, BatteryWatch, allowed_s, endurance_warning


def test_the_vehicles_own_estimate_comes_first() -> None:
    r = BatteryReading(remaining_pct=50, time_remaining_s=600, pct_per_s=1.0)
    assert allowed_s(r) == (600, "the vehicle's own estimate")
    note = endurance_warning(900, r)
    assert note is not None and "900 s" in note and "600 s" in note and "--endurance-s" in note
    assert endurance_warning(590, r) is None


def test_consumption_seen_so_far_when_no_estimate() -> None:
    r = BatteryReading(remaining_pct=30, pct_per_s=0.1)  # 300 s left
    assert allowed_s(r)[0] == 300
    assert endurance_warning(301, r) is not None
    assert endurance_warning(299, r) is None


def test_nothing_is_said_without_a_basis() -> None:
    assert endurance_warning(1e6, BatteryReading(remaining_pct=10)) is None
    assert endurance_warning(1e6, BatteryReading()) is None
    assert endurance_warning(math.inf, BatteryReading(time_remaining_s=5)) is None  # loiter end


def test_the_watch_counts_only_consumption_in_flight_and_ignores_a_swap() -> None:
    w = BatteryWatch(SimpleNamespace())

    def see(pct: float) -> None:
        w.latest = BatteryReading(remaining_pct=pct)

    see(100)
    w.flight_started()
    see(80)
    w.flight_ended(200.0)  # 20 % in 200 s
    assert w.reading().pct_per_s == 0.1
    see(100)  # battery changed on the ground
    w.flight_started()
    see(90)
    w.flight_ended(100.0)
    assert w.reading().pct_per_s == 0.1
    w.flight_started()
    see(100)
    w.flight_ended(50.0)  # a rise: a swap, not consumption
    assert w.reading().pct_per_s == 0.1


async def _messages(items):
    for m in items:
        yield m


def test_battery_status_fields_as_mavlink_direct_gives_them() -> None:
    import asyncio

    msgs = [
        SimpleNamespace(system_id=2, fields_json=json.dumps({"battery_remaining": 5, "time_remaining": 9})),
        SimpleNamespace(system_id=1, fields_json=json.dumps({"battery_remaining": 64, "time_remaining": 0})),
    ]
    v = SimpleNamespace(sysid=1, direct=SimpleNamespace(subscribe_message=lambda name: _messages(msgs)))
    w = BatteryWatch(v)
    asyncio.run(w._follow())
    assert w.latest.remaining_pct == 64 and math.isnan(w.latest.time_remaining_s)
