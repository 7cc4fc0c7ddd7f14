"""The tool against the real autopilots (PX4 SIH, ArduCopter SITL from ../shared/sitl): its own
exports upload and verify, a mission changed behind its back is caught, and a bundled field flies
end to end. Skipped, with the reason, where a build is absent."""

from __future__ import annotations

import asyncio
import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from mavlinkkit import RawGcs
from realsitlkit import SIH_STARVED

from gcs_planner.cli.args import plan_options
from gcs_planner.cli.options import PLANNING, defaults
from gcs_planner.mission import MissionOptions, build_mission, mission_items_fence
from gcs_planner.plan.pipeline import plan_field
from gcs_planner.vehicle.connect import connect, setup_rates, wait_ready
from gcs_planner.vehicle.home_check import distance_m
from gcs_planner.vehicle.transfer import upload_and_verify, verify_held
from sitl import real

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "missions" / "fig5_nine.geojson"
KINDS = ["px4", "ardupilot"]
VARIANTS = {
    "default": MissionOptions(),
    "photo+gimbal": MissionOptions(camera="photo", gimbal_pitch_deg=-90),
    "land": MissionOptions(end="land"),
    "loiter, no hold": MissionOptions(end="loiter", hold_s=0),
    "hold 2.5 s, radius 3 m": MissionOptions(hold_s=2.5, acceptance_radius_m=3.0),
}


def _needs(kind: str) -> None:
    why = real.available(kind)  # type: ignore[arg-type]
    if why:
        pytest.skip(why)


@pytest.fixture(scope="module")
def route():
    return plan_field(FIG5, plan_options(defaults(PLANNING))).route


@pytest.fixture(scope="module", params=KINDS)
def vehicle_sitl(request, route):
    _needs(request.param)
    s = real.start(request.param, (route.home_lat, route.home_lon, route.home_amsl_m))
    yield request.param, s
    s.stop()


async def _upload_variants(url: str, kind: str, route) -> dict[str, list[str]]:
    out = {}
    async with connect(url, 60.0) as v:
        assert v.autopilot == kind
        await setup_rates(v)
        await wait_ready(v, 120.0, lambda _line: None)
        for name, opts in VARIANTS.items():
            mission = build_mission(route, opts, kind)  # type: ignore[arg-type]
            ver = await upload_and_verify(v, mission, lambda _line: None)
            assert ver.ok and ver.fence_items == len(mission_items_fence(mission)) > 0
            out[name] = await verify_held(v, mission, lambda _line: None)
    return out


def test_the_tools_exports_verify_on_the_real_autopilot(vehicle_sitl, route):
    kind, s = vehicle_sitl
    held = asyncio.run(_upload_variants(s.url, kind, route))
    assert held == {name: [] for name in VARIANTS}


def test_a_mission_changed_behind_the_tools_back_is_caught(vehicle_sitl, route):
    kind, s = vehicle_sitl
    mission = build_mission(route, MissionOptions(), kind)  # type: ignore[arg-type]

    async def upload() -> None:
        async with connect(s.url, 60.0) as v:
            await setup_rates(v)
            await wait_ready(v, 120.0, lambda _line: None)
            assert (await upload_and_verify(v, mission, lambda _line: None)).ok

    asyncio.run(upload())
    # another ground station writes the same mission with one waypoint 10 m higher
    k = next(i for i, it in enumerate(mission.items) if it.command == 16 and it.param1 > 0)
    edited = list(mission.items)
    edited[k] = dataclasses.replace(edited[k], z=edited[k].z + 10.0)
    raw_url = s.url.replace("udpin://", "udpin:").replace("tcpout://", "tcp:")
    gcs = RawGcs(raw_url)
    try:
        assert gcs.upload(edited) == "MAV_MISSION_ACCEPTED"
    finally:
        gcs.close()

    async def check() -> list[str]:
        async with connect(s.url, 60.0) as v:
            return await verify_held(v, mission, lambda _line: None)

    changed = asyncio.run(check())
    assert len(changed) == 1 and changed[0].startswith(f"mission item {k}: z expected"), changed


def _upload_sitl(field: Path, kind: str, out: Path) -> subprocess.CompletedProcess[str]:
    """`gcs-plan upload FIELD --sitl KIND`, as a user types it, the record in `out`."""
    cmd = [sys.executable, "-m", "gcs_planner", "upload", str(field), "--sitl", kind, "--no-live"]
    cmd += ["-o", str(out)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=dict(os.environ))


def _starved(record: Path) -> bool:
    """PX4 SIH said its simulated sensors missed their deadlines: its own fault, not the mission's."""
    flight = record / "flight.json"
    texts = json.loads(flight.read_text())["statustext"] if flight.exists() else []
    return any(SIH_STARVED.search(text) for text in texts)


@pytest.mark.parametrize("kind", KINDS)
def test_a_bundled_field_flies_end_to_end(kind, tmp_path):
    """`gcs-plan upload FIELD --sitl KIND`, as a user types it: every checkpoint reached within the
    radius the vehicle uses, no obstacle entered, landed, disarmed, the time estimate within 10 %."""
    _needs(kind)
    for attempt in (1, 2):
        out = tmp_path / f"rec-{attempt}"
        res = _upload_sitl(FIG5, kind, out)
        if attempt == 1 and res.returncode == 4 and _starved(out):
            continue  # the judge broke down, not the tool: say nothing about the tool, fly again
        break
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    upload = json.loads((out / "upload.json").read_text())
    flight = json.loads((out / "flight.json").read_text())
    assert upload["verification"]["state"] == "verified" and upload["verification"]["mismatches"] == []
    assert upload["vehicle_limits"]["source"] == "vehicle"
    assert flight["completed"] and flight["landed"] and flight["disarmed"]
    assert flight["all_checkpoints_reached"] and flight["checkpoints_total"] == 8
    for cp in flight["checkpoints"]:
        assert cp["closest_m"] <= cp["acceptance_radius_m"] == 2.0
    assert flight["obstacles_entered"] == [] and not flight["left_boundary"]
    assert abs(flight["time_error_pct"]) <= 10.0, flight["time_error_pct"]
    assert (out / "sitl.log").stat().st_size > 0


@pytest.mark.parametrize("kind", KINDS)
def test_a_field_with_a_finish_lands_there_and_completes(kind, tmp_path):
    """fig5_nine with a finish 20 m east of the start: the mission ends with a LAND item there.
    ArduCopter keeps MISSION_CURRENT on that item after the landing (12 of 13), PX4 goes past it
    (12 of 12): both are a completed flight, exit 0."""
    _needs(kind)
    doc = json.loads(FIG5.read_text())
    start = next(f for f in doc["features"] if f["properties"].get("role") == "start")
    lon, lat, *alt = start["geometry"]["coordinates"]
    lon += 0.0002
    finish = {"type": "Point", "coordinates": [lon, lat, *alt]}
    doc["features"].append(
        {"type": "Feature", "properties": {"role": "finish", "name": "F"}, "geometry": finish}
    )
    field = tmp_path / "finish.geojson"
    field.write_text(json.dumps(doc))
    out = tmp_path / "rec"
    res = _upload_sitl(field, kind, out)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    flight = json.loads((out / "flight.json").read_text())
    assert flight["completed"] and flight["all_checkpoints_reached"]
    track = json.loads((out / "flight.geojson").read_text())["features"][0]["geometry"]["coordinates"]
    assert distance_m(track[-1][1], track[-1][0], lat, lon) < 3.0  # down at the finish


# A battery that runs low mid-mission, and the vehicle's own failsafe action for it: ArduCopter
# from its defaults file (low 150 mAh in, RTL), PX4 SIH set over MAVLink (drain to 5 %, return at
# critical). What each said, and where it landed, on 2026-12-17 (fig5_nine): item 3 of 12 and
# 4 of 11.
FAILSAFE = {
    "ardupilot": (
        {"BATT_CAPACITY": 3300, "BATT_LOW_MAH": 3150, "BATT_FS_LOW_ACT": 2},
        "WARNING: Battery Failsafe",
    ),
    "px4": (
        {"SIM_BAT_MIN_PCT": 5.0, "COM_LOW_BAT_ACT": 3},
        "CRITICAL: Failsafe activated: entering Hold for 5 seconds",
    ),
}
PX4_INT32 = {"COM_LOW_BAT_ACT"}


@pytest.mark.parametrize("kind", KINDS)
def test_a_battery_failsafe_mid_mission_fails_the_upload(kind, tmp_path):
    """The vehicle's own battery failsafe brings it home and down mid-mission. Landed and disarmed,
    but the tool reports the flight incomplete, names the item and the vehicle's failsafe, and
    exits 4."""
    _needs(kind)
    route = plan_field(FIG5, plan_options(defaults(PLANNING))).route
    params, said = FAILSAFE[kind]
    home = (route.home_lat, route.home_lon, route.home_amsl_m)
    s = real.start_ardupilot(home, extra_params=params) if kind == "ardupilot" else real.start_px4(home)
    out = tmp_path / "rec"
    cmd = [sys.executable, "-m", "gcs_planner", "upload", str(FIG5), "--connect", s.url, "--start"]
    cmd += ["--speedup", f"{s.speedup:g}", "--no-live", "-o", str(out)]
    try:
        if kind == "px4":
            gcs = RawGcs(s.url.replace("udpin://", "udpin:"))
            try:
                for name, value in params.items():
                    assert gcs.set_param(name, value, name in PX4_INT32) == value
            finally:
                gcs.close()
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=dict(os.environ))
    finally:
        s.stop()
    assert res.returncode == 4, res.stdout[-3000:] + res.stderr[-3000:]
    flight = json.loads((out / "flight.json").read_text())
    assert flight["landed"] and flight["disarmed"] and not flight["completed"]
    current, total = flight["mission_progress_max"]
    assert 0 < current < total and flight["checkpoints_reached"] < flight["checkpoints_total"] == 8
    error = f"error: flight not completed: the vehicle landed at mission item {current} of {total}, "
    error += f"before its mission ended; the vehicle said '{said}'"
    assert error in res.stdout.splitlines(), res.stdout[-2000:]
