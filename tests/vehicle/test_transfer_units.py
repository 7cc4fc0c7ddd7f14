"""Unit tests of the flight side without a vehicle: comparison, home check, report, record."""

from __future__ import annotations

import json
import math

import pytest
from mavsdk.asyncio.plugins.mission_raw import MissionItem as RawItem

from gcs_planner.errors import VehicleError
from gcs_planner.mission import MissionOptions, build_mission
from gcs_planner.plan.flight_time import VehicleLimits
from gcs_planner.plan.georoute import GeoRoute, Visit
from gcs_planner.vehicle.display import FlightStatus, LineDisplay, mode_name
from gcs_planner.vehicle.flight_report import FlightOutcome, TrackPoint, build_report, ref_from_route
from gcs_planner.vehicle.home_check import check_home, distance_m
from gcs_planner.vehicle.record import Recorder
from gcs_planner.vehicle.stored import differences, stored
from gcs_planner.vehicle.transfer import to_mavsdk

LAT, LON = 2.8167, 101.5012
M_LAT = 1 / 110574.0  # degrees per metre north (approx)
M_LON = 1 / (111320.0 * math.cos(math.radians(LAT)))


def ll(n: float, e: float) -> tuple[float, float]:
    return LAT + n * M_LAT, LON + e * M_LON


def route() -> GeoRoute:
    a, b = ll(0, 50), ll(50, 50)
    return GeoRoute(
        home_lat=LAT,
        home_lon=LON,
        home_amsl_m=12.0,
        path=((LAT, LON), a, b, (LAT, LON)),
        visit_at=(-1, 0, 1, -1),
        visits=(Visit(0, "P1", *a), Visit(1, "P2", *b)),
        altitude_m=20.0,
        speed_m_s=5.0,
        boundary=(ll(-20, -20), ll(-20, 80), ll(80, 80), ll(80, -20)),
        obstacles=((ll(10, 10), ll(10, 30), ll(30, 30), ll(30, 10)),),
        obstacle_names=("shed",),
    )


def raw(items, dialect):
    """The items as the vehicle gives them back, as MAVSDK MissionRaw objects."""
    out = []
    for r in to_mavsdk(items):
        w = stored(wire_of(r), dialect)
        out.append(RawItem(**{**vars(r), **{k: (int(v) if k in INTS else float(v)) for k, v in w.items()}}))
    return out


INTS = {"seq", "frame", "command", "autocontinue", "mission_type", "x", "y"}


def wire_of(r) -> dict:
    return {k: getattr(r, k) for k in ("seq", "frame", "command", "autocontinue", "mission_type", "param1",
                                          "param2", "param3", "param4", "x", "y", "z")}  # fmt: skip


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_mavsdk_downloads_compare_through_the_storage_rules(dialect):
    m = build_mission(route(), MissionOptions(), dialect)
    assert any(math.isnan(it.param4) for it in m.items)  # the takeoff yaw NaN is sent
    assert differences("mission", m.items, raw(m.items, dialect), dialect) == []


def test_differences_name_item_and_field():
    m = build_mission(route(), MissionOptions(), "px4")
    got = raw(m.items, "px4")
    got[3].x += 1000
    got[2].param2 = 7.0
    out = differences("mission", m.items, got, "px4")
    assert any("item 3: x (latitude degE7)" in line for line in out)
    assert any("item 2: param2" in line for line in out)
    assert differences("mission", m.items, got[:-1], "px4")[0].startswith("mission: sent")


def test_ardupilot_home_slot_is_vehicle_owned():
    m = build_mission(route(), MissionOptions(), "ardupilot")
    got = raw(m.items, "ardupilot")
    got[0].x += 5000  # the vehicle wrote its own home
    got[0].z = 12.1
    assert differences("mission", m.items, got, "ardupilot") == []
    got[1].x += 1  # anything else is a mismatch
    assert differences("mission", m.items, got, "ardupilot")


def test_home_check_refuses_with_distance():
    n, e = ll(0, 12)
    assert check_home((LAT, LON, 12), (*ll(0, 3), 12), 5.0).ok
    with pytest.raises(VehicleError, match=r"12\.\d m from the planned start"):
        check_home((LAT, LON, 12), (n, e, 12), 5.0)
    assert abs(distance_m(LAT, LON, n, e) - 12) < 0.1


def _track(points, alt=20.0):
    return [TrackPoint(i * 1.0, i * 0.05, la, lo, alt, 32.0) for i, (la, lo) in enumerate(points)]


def test_report_reached_crosstrack_obstacle_boundary():
    r = route()
    m = build_mission(r, MissionOptions(), "px4")
    ref = ref_from_route(r, m, VehicleLimits("px4"))
    assert [c.seq for c in ref.checkpoints] == [2, 3]  # takeoff 0, speed 1, then the two visits
    good = _track([(LAT, LON), ll(0, 25), ll(0, 49), ll(25, 50), ll(50, 50.5), ll(25, 25), (LAT, LON)])
    rep = build_report(ref, good, FlightOutcome(completed=True))
    assert rep["all_checkpoints_reached"] and rep["obstacles_entered"] == ["shed"]  # diagonal home crosses it
    assert not rep["left_boundary"]
    bad = _track([(LAT, LON), ll(0, 25), ll(0, 44), ll(-40, 60), ll(50, 50.5), (LAT, LON)])
    rep = build_report(ref, bad, FlightOutcome(link_losses=[(3.0, 4.5)]))
    assert rep["checkpoints_reached"] == 1 and not rep["checkpoints"][0]["reached"]
    assert rep["left_boundary"] and rep["boundary"]["max_outside_m"] > 15
    assert rep["max_cross_track_m"] > 35
    assert rep["link_lost_total_s"] == 4.5


def test_a_hole_in_the_track_is_judged_by_the_vehicle_clock() -> None:
    """A checkpoint passed between two samples 0.1 vehicle-s apart is reached even when they arrived
    3 wall-s apart (the ground station stalled); 2 vehicle-s without a sample (a link loss) leave it
    unverified, however promptly the samples arrived."""
    r = route()
    ref = ref_from_route(r, build_mission(r, MissionOptions(), "px4"), VehicleLimits("px4"))
    path = [(LAT, LON), ll(0, 25), ll(0, 45), ll(0, 55), ll(25, 50), ll(45, 50), ll(55, 50), (LAT, LON)]

    def report(t_s: list[float], wall_s: list[float]) -> dict:
        track = [
            TrackPoint(t, w, la, lo, 20.0, 32.0) for t, w, (la, lo) in zip(t_s, wall_s, path, strict=True)
        ]
        return build_report(ref, track, FlightOutcome(completed=True))

    steady = [0.1 * i for i in range(len(path))]
    stalled = report(steady, [w + (3.0 if i >= 3 else 0.0) for i, w in enumerate(steady)])
    assert stalled["all_checkpoints_reached"], stalled["checkpoints"]
    lost = report([t + (2.0 if i >= 3 else 0.0) for i, t in enumerate(steady)], steady)
    assert [c["status"] for c in lost["checkpoints"]] == ["unverified", "reached"], lost["checkpoints"]


def test_record_writes_plan_upload_then_flight(tmp_path):
    m = build_mission(route(), MissionOptions(), "px4")
    rec = Recorder(tmp_path / "rec")
    rec.start(m, url="udpin://x", autopilot="px4", source="f.geojson", plan_summary={"a": 1})
    up = json.loads((tmp_path / "rec/upload.json").read_text())
    assert up["verification"]["state"] == "pending" and up["items"] == len(m.items)
    assert (tmp_path / "rec/mission.plan").read_text().startswith("{")
    rec.update(verification={"ok": True})
    rec.flight(_track([(LAT, LON), ll(0, 10)]), {"completed": True})
    gj = json.loads((tmp_path / "rec/flight.geojson").read_text())
    assert gj["features"][0]["geometry"]["type"] == "LineString"
    assert {f["geometry"]["type"] for f in gj["features"]} == {"LineString", "Point"}
    assert json.loads((tmp_path / "rec/flight.json").read_text())["completed"] is True
    assert not list((tmp_path / "rec").glob(".*tmp"))


def test_mode_names_and_line_display(capsys):
    assert mode_name("px4", (4 << 16) | (5 << 24)) == "RTL"
    assert mode_name("ardupilot", 17) == "BRAKE"
    d = LineDisplay(FlightStatus(total_items=5, current_item=2))
    d.update()
    d.event("vehicle: hello")
    out = capsys.readouterr().out
    assert "item 2/5" in out and "vehicle: hello" in out


@pytest.mark.parametrize(("north_m", "ok"), [(0.0, True), (4.0, True), (6.0, False), (300.0, False)])
def test_arming_needs_the_vehicle_still_at_the_start(north_m: float, ok: bool) -> None:
    """A vehicle moved after the upload's home check is not armed (its first leg was never checked)."""
    import asyncio
    from types import SimpleNamespace

    from gcs_planner.vehicle.fly import check_at_start

    lat, lon = ll(north_m, 0.0)
    w = SimpleNamespace(
        log=SimpleNamespace(track=[TrackPoint(0.0, 0.0, lat, lon, 0.0, 0.0)]),
        ref=SimpleNamespace(home=(*ll(0.0, 0.0), 0.0)),
    )
    if ok:
        asyncio.run(check_at_start(w, 5.0))  # type: ignore[arg-type]
    else:
        with pytest.raises(VehicleError, match=r"m from the planned start.*not arming"):
            asyncio.run(check_at_start(w, 5.0))  # type: ignore[arg-type]


def test_arming_needs_a_position() -> None:
    import asyncio
    from types import SimpleNamespace

    from gcs_planner.vehicle.fly import check_at_start

    w = SimpleNamespace(log=SimpleNamespace(track=[]), ref=SimpleNamespace(home=(0.0, 0.0, 0.0)))
    with pytest.raises(VehicleError, match="no position from the vehicle"):
        asyncio.run(check_at_start(w, 5.0, wait_s=0.2))  # type: ignore[arg-type]


def test_the_missed_line_names_three_and_counts_the_rest_never_the_unverified() -> None:
    from gcs_planner.vehicle.flight_report import missed_note

    def cp(name: str, status: str, closest: float) -> dict[str, object]:
        return {"name": name, "status": status, "closest_m": closest, "acceptance_radius_m": 2.0}

    cps = [cp("A", "reached", 0.4), cp("B", "unverified", 9.0)]
    assert missed_note({"checkpoints": cps}) == ""
    cps += [cp(f"M{k}", "missed", 3.0 + k) for k in range(1, 6)]
    assert missed_note({"checkpoints": cps}) == (
        "flight completed, but 5 checkpoint(s) missed by the flown track: M1 (closest 4.0 m > 2.0 m), "
        "M2 (closest 5.0 m > 2.0 m), M3 (closest 6.0 m > 2.0 m) and 2 more"
    )
    head = "M1 (closest 4.0 m > 2.0 m), M2 (closest 5.0 m > 2.0 m), M3 (closest 6.0 m > 2.0 m)"
    assert missed_note({"checkpoints": cps[:5]}).endswith(f"missed by the flown track: {head}")  # 3: all
    assert missed_note({"checkpoints": cps[:3]}).endswith(": M1 (closest 4.0 m > 2.0 m)")  # 1 of them
    cps += [cp(f"M{k}", "missed", 3.0 + k) for k in range(6, 8)]
    assert missed_note({"checkpoints": cps}).endswith(f"{head} and 4 more")
