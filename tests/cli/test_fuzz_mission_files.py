"""Fuzz: hand-edit-like mutations of exported `.plan` and `.waypoints` files, through `upload`.

Every run must end in exit 0 or 2 with no traceback, before any connection: the vehicle side is
replaced by a stand-in that only records what it was given. A refused file leaves no record
directory. An accepted one must be sendable as it stands, judged independently of the tool's
checks: every item packs as a MAVLink 2 MISSION_ITEM_INT (pymavlink), every positional item has
a finite altitude, and the post-flight report can be built from it (it always gets written).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from fuzzkit import mutate_json, mutate_lines
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink
from typer.testing import CliRunner

from gcs_planner.cli.main import app
from gcs_planner.mission import MissionOptions, build_mission, load_mission_file, write_plan, write_waypoints
from gcs_planner.plan.pipeline import plan_field
from gcs_planner.plan.planner import PlanOptions
from gcs_planner.vehicle import upload as upload_module
from gcs_planner.vehicle.flight_report import FlightOutcome, TrackPoint, build_report, ref_from_mission

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = settings(
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@pytest.fixture(scope="module")
def exports() -> dict[str, str]:
    """fig5_nine and scenario2 as the tool exports them, both dialects, both formats."""
    out = {}
    for name in ("fig5_nine", "scenario2"):
        route = plan_field(ROOT / "missions" / f"{name}.geojson", PlanOptions(time_limit_s=2.0)).route
        for dialect in ("px4", "ardupilot"):
            mission = build_mission(route, MissionOptions(camera="photo"), dialect)
            out[f"{name}-{dialect}.plan"] = write_plan(mission)
        out[f"{name}.waypoints"] = write_waypoints(build_mission(route, MissionOptions(), "ardupilot"))
    return out


@pytest.fixture
def no_vehicle(monkeypatch: pytest.MonkeyPatch) -> list:
    """`upload` runs every check of the file, then meets this stand-in instead of a vehicle."""
    seen: list = []

    async def fake_run_upload(job):
        seen.append(job)
        return upload_module.UploadResult(0)

    monkeypatch.setattr(upload_module, "run_upload", fake_run_upload)
    return seen


class _Sink:
    def write(self, _data: bytes) -> None:
        pass


def sendable(path: Path) -> None:
    """The independent judgement of an accepted file (see the module doc)."""
    mission = load_mission_file(path)
    packer = mavlink.MAVLink(_Sink(), srcSystem=255, srcComponent=190)
    packer.robust_parsing = False
    for it in mission.items:
        msg = mavlink.MAVLink_mission_item_int_message(
            1, 1, it.seq, it.frame, it.command, it.current, it.autocontinue,
            *it.params, it.x_int, it.y_int, it.z, it.mission_type,
        )  # fmt: skip
        msg.pack(packer)  # struct.error for a command, frame or coordinate out of its field
        if it.command in (16, 17, 19, 21, 22) and it.frame != 2:
            assert math.isfinite(it.z), it
    ref = ref_from_mission(mission)
    home = (mission.home_lat, mission.home_lon)
    track = [TrackPoint(float(k), float(k), home[0] + 1e-5 * k, home[1], 20.0, 30.0) for k in range(5)]
    report = build_report(ref, track, FlightOutcome())
    json.dumps(report, allow_nan=False, default=str)


def upload(path: Path, record: Path):
    res = CliRunner().invoke(
        app, ["upload", str(path), "--connect", "udpin://127.0.0.1:9", "--no-live", "-o", str(record)]
    )
    assert res.exit_code in (0, 2), (res.exit_code, res.output[-3000:], repr(res.exception))
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert "Traceback" not in res.output
    if res.exit_code == 2:
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and len(lines[0]) < 600, lines
    return res


@settings(SETTINGS, max_examples=150)
@given(rnd=st.randoms(use_true_random=False), count=st.integers(1, 3), which=st.integers(0, 3))
def test_mutated_plan_files(tmp_path_factory, exports, no_vehicle, rnd, count: int, which: int) -> None:
    no_vehicle.clear()  # one fixture for all of hypothesis' examples
    name = sorted(k for k in exports if k.endswith(".plan"))[which]
    base = tmp_path_factory.mktemp("plan")
    path = base / "edited.plan"
    path.write_text(mutate_json(json.loads(exports[name]), rnd, count))
    record = base / "record"
    res = upload(path, record)
    event(f"plan exit {res.exit_code}")
    assert not record.exists()  # refused before anything; accepted: the stand-in wrote nothing
    if res.exit_code == 0:
        assert len(no_vehicle) == 1 and no_vehicle[0].preflighted
        sendable(path)
    else:
        assert not no_vehicle  # never reached the vehicle


@settings(SETTINGS, max_examples=150)
@given(rnd=st.randoms(use_true_random=False), count=st.integers(1, 3), which=st.integers(0, 1))
def test_mutated_waypoints_files(tmp_path_factory, exports, no_vehicle, rnd, count: int, which: int) -> None:
    no_vehicle.clear()
    name = sorted(k for k in exports if k.endswith(".waypoints"))[which]
    base = tmp_path_factory.mktemp("wp")
    path = base / "edited.waypoints"
    path.write_text(mutate_lines(exports[name], rnd, count))
    record = base / "record"
    res = upload(path, record)
    event(f"waypoints exit {res.exit_code}")
    assert not record.exists()
    if res.exit_code == 0:
        sendable(path)
    else:
        assert not no_vehicle


def test_the_exports_themselves_are_accepted(tmp_path: Path, exports, no_vehicle) -> None:
    for name, text in exports.items():
        path = tmp_path / name
        path.write_text(text)
        assert upload(path, tmp_path / "r").exit_code == 0, name
        sendable(path)
    assert len(no_vehicle) == len(exports)
