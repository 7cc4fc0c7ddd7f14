"""Upload, verify and fly on the simulated vehicle (both personalities), plus the link/vehicle faults.

Each test starts its own SimVehicle in-process, on a port claimed with a lock file (tests/kit/ports.py).
Each field is planned once per test session (functools.cache).
"""

from __future__ import annotations

import asyncio
import functools
import json
from pathlib import Path
from typing import Any

import pytest
from ports import claim_udp_port

from gcs_planner.errors import VehicleError
from gcs_planner.mission import MissionOptions
from gcs_planner.vehicle.upload import UploadJob, run_upload
from sitl import SimConfig, SimVehicle

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")
ROOT = Path(__file__).resolve().parents[2]
MISSIONS = ROOT / "missions"


@functools.cache
def planned(name: str) -> tuple[Any, dict[str, Any]]:
    """(GeoRoute, summary) of missions/<name>.geojson, planned as `gcs-plan upload` does (once a run)."""
    from gcs_planner.cli.args import plan_options
    from gcs_planner.cli.fly_commands import summarize
    from gcs_planner.cli.options import PLANNING, defaults
    from gcs_planner.plan.pipeline import plan_field

    p = plan_field(MISSIONS / f"{name}.geojson", plan_options(defaults(PLANNING)))
    return p.route, summarize(p, len(p.route.path))


def sim(route: Any, **kw: Any) -> tuple[SimVehicle, str]:
    port = claim_udp_port()
    kw.setdefault("home", (route.home_lat, route.home_lon, route.home_amsl_m))
    kw.setdefault("speedup", 20)
    v = SimVehicle(SimConfig(udp_target=("127.0.0.1", port), **kw))
    return v, f"udpin://127.0.0.1:{port}"


def job(route: Any, summary: dict[str, Any], url: str, out: Path, **kw: Any) -> UploadJob:
    lines: list[str] = []
    kw.setdefault("mission_options", MissionOptions())
    j = UploadJob(
        source=Path("field.geojson"),
        url=url,
        out_dir=out,
        route=route,
        plan_summary=summary,
        live=False,
        connect_timeout_s=10,
        ready_timeout_s=20,
        echo=lines.append,
        **kw,
    )
    j.lines = lines  # type: ignore[attr-defined]
    return j


def run(j: UploadJob, timeout: float = 120.0) -> Any:
    return asyncio.run(asyncio.wait_for(run_upload(j), timeout))


def assert_clean_flight(res: Any, out: Path, link_lost: bool = False) -> dict[str, Any]:
    assert res.exit_code == 0, res.report
    rep = res.report
    assert rep["completed"] and rep["landed"] and rep["disarmed"]
    assert rep["checkpoints_missed"] == 0, [c for c in rep["checkpoints"] if c["status"] == "missed"]
    if not link_lost:
        assert rep["all_checkpoints_reached"]
    assert rep["obstacles_entered"] == [] and not rep["left_boundary"]
    assert rep["max_cross_track_m"] < 5.0
    for name in ("mission.plan", "upload.json", "flight.json", "flight.geojson"):
        assert (out / name).is_file(), name
    up = json.loads((out / "upload.json").read_text())
    assert up["verification"]["ok"] is True and up["verification"]["state"] == "verified"
    assert json.loads((out / "flight.json").read_text())["checkpoints_reached"] == rep["checkpoints_reached"]
    return rep


def test_ci_flight_scenario2_px4(tmp_path):
    """The CI flight: scenario2 planned, uploaded, read back and compared, flown to the landing."""
    route, summary = planned("scenario2")
    v, url = sim(route, speedup=30)
    with v:
        res = run(job(route, summary, url, tmp_path, start=True, speedup=30))
    rep = assert_clean_flight(res, tmp_path)
    assert rep["checkpoints_total"] == 50
    assert sum(c["relocated"] for c in rep["checkpoints"]) == sum(vis.relocated for vis in route.visits)
    assert res.verification["mission_items"] == len(v.missions.items(0))
    assert not v.autopilot.armed


def test_flight_ardupilot_guided_first_and_prearm_wait(tmp_path):
    """ArduPilot: booted in BRAKE (not armable) with a slow pre-arm; GUIDED first, arming retried."""
    from sitl.personality import Mode

    route, summary = planned("fig5_nine")
    v, url = sim(route, autopilot="ardupilot", prearm_s=120)  # 6 s wall at 20x
    v.autopilot.set_mode(Mode.BRAKE)
    j = job(route, summary, url, tmp_path, start=True, speedup=20)
    with v:
        res = run(j)
    rep = assert_clean_flight(res, tmp_path)
    assert "mode GUIDED" in v.autopilot.events
    # The wait was the vehicle's own: the tool said what it waited for (the position estimate
    # ArduCopter's EKF gives only once it uses GPS, FACTS.md section 5), or, had it tried to arm
    # earlier, ArduCopter 4.7's refusal "Arm: Need Position Estimate" was the reason shown.
    waited = [line for line in j.lines if "waiting for" in line or "Arm: " in line]  # type: ignore[attr-defined]
    assert any("position" in line.lower() for line in waited), j.lines  # type: ignore[attr-defined]
    assert rep["mission_progress_max"][0] >= rep["mission_progress_max"][1] - 1  # MISSION_CURRENT arrived
    assert v.missions.items(0)[0].command == 16  # seq 0 home slot
    assert any(r[0] == 42 for r in v.telemetry.interval_requests)  # MISSION_CURRENT requested


# -- faults ------------------------------------------------------------------------------------


def test_upload_survives_20pct_loss(tmp_path):
    route, summary = planned("fig5_nine")
    v, url = sim(route, loss_pct=20, seed=3)
    with v:
        res = run(job(route, summary, url, tmp_path), timeout=150)
        stored = len(v.missions.items(0))
    assert res.exit_code == 0 and res.verification["ok"]
    assert stored == res.verification["mission_items"]
    assert v.link.stats.dropped_in > 0 and v.link.stats.dropped_out > 0


def test_rejected_upload_clears_and_reports(tmp_path):
    route, summary = planned("fig5_nine")
    v, url = sim(route, reject_upload=-1)
    with v, pytest.raises(VehicleError) as err:
        run(job(route, summary, url, tmp_path))
    msg = str(err.value)
    assert "DENIED" in msg and "mission was cleared" in msg
    assert v.missions.items(0) == [] and v.missions.items(1) == []
    up = json.loads((tmp_path / "upload.json").read_text())
    assert up["verification"]["ok"] is False and up["verification"]["vehicle_mission_cleared"] is True
    assert (tmp_path / "mission.plan").is_file()


def test_corrupt_download_is_a_mismatch(tmp_path):
    route, summary = planned("fig5_nine")
    v, url = sim(route, corrupt_download=True)
    with v, pytest.raises(VehicleError) as err:
        run(job(route, summary, url, tmp_path))
    assert "verification failed" in str(err.value) and "x (latitude degE7)" in str(err.value)
    assert "mission was cleared" in str(err.value)
    assert v.missions.items(0) == []
    up = json.loads((tmp_path / "upload.json").read_text())
    assert up["verification"]["mismatches"]


BLACKOUT_S = 8.0


def test_link_drop_mid_flight(tmp_path):
    route, summary = planned("fig5_nine")
    """An 8 s blackout (wall). MAVSDK calls the link lost about 2 s after the last heartbeat and
    back at the first one after the blackout (measured on the bundled vehicle: 8 s -> 6.1 s, 5 s ->
    3.0 s), so the loss reported is the blackout less 2 s, give or take the 1 s between heartbeats:
    4.5-7.5 s is accepted; half of any such loss (3.75 s at most) is not."""
    v, url = sim(route, speedup=8, drop_at_s=5.0, drop_for_s=BLACKOUT_S)
    j = job(route, summary, url, tmp_path, start=True, speedup=8)
    with v:
        res = run(j, timeout=150)
    rep = assert_clean_flight(res, tmp_path, link_lost=True)
    lost = rep["link_lost_total_s"]
    assert len(rep["link_losses"]) == 1 and BLACKOUT_S - 3.5 <= lost <= BLACKOUT_S - 0.5, rep["link_losses"]
    assert rep["link_losses"][0]["for_s"] == lost
    assert any(x.startswith("link lost:") and "1 outage" in x for x in j.lines)  # type: ignore[attr-defined]


def test_a_checkpoint_the_track_misses_fails_the_upload(tmp_path, monkeypatch):
    """The mission ends and lands, but the flown track never came within the radius of one
    checkpoint (here: the report is judged against P3 moved 330 m away): exit 4, the one-line
    error names it and its closest approach."""
    import dataclasses

    from gcs_planner.vehicle import flight_report

    real = flight_report.build_report

    def moved(ref, track, outcome):
        cps = list(ref.checkpoints)
        k = next(i for i, c in enumerate(cps) if c.name == "P3")
        cps[k] = dataclasses.replace(cps[k], lat=cps[k].lat + 0.003)
        return real(dataclasses.replace(ref, checkpoints=tuple(cps)), track, outcome)

    monkeypatch.setattr(flight_report, "build_report", moved)
    route, summary = planned("fig5_nine")
    v, url = sim(route)
    j = job(route, summary, url, tmp_path, start=True, speedup=20)
    with v:
        res = run(j)
    assert res.exit_code == 4 and res.report["completed"] and res.report["checkpoints_missed"] == 1
    errors = [line for line in j.lines if line.startswith("error:")]  # type: ignore[attr-defined]
    assert len(errors) == 1 and errors[0].startswith(
        "error: flight completed, but 1 checkpoint(s) missed by the flown track: P3 (closest 3"
    ), errors
    assert errors[0].endswith(" m > 2.0 m)"), errors


def test_no_vehicle_times_out_naming_url(tmp_path):
    route, summary = planned("fig5_nine")
    url = f"udpin://127.0.0.1:{claim_udp_port()}"
    j = job(route, summary, url, tmp_path)
    j.connect_timeout_s = 1.0
    with pytest.raises(VehicleError, match=f"no vehicle at {url}"):
        run(j)


def test_home_mismatch_refused_before_upload(tmp_path):
    route, summary = planned("fig5_nine")
    v, url = sim(route, home=(route.home_lat + 0.0005, route.home_lon, route.home_amsl_m))  # ~55 m north
    with v, pytest.raises(VehicleError, match=r"5\d\.\d m from the planned start"):
        run(job(route, summary, url, tmp_path))
    assert v.missions.uploads_completed == 0
    assert json.loads((tmp_path / "upload.json").read_text())["verification"]["state"] == "not uploaded"
