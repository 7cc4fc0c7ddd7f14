"""A fleet flown at once on bundled vehicles: each uploads and verifies its own route at its own
layer, none flies until every one holds its mission, they take off in sequence, and together they
reach every checkpoint once; through `--sitl`, through one `--connect` per vehicle, and when one
vehicle fails or the operator presses Ctrl-C while a takeoff still waits for its slot."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from mapkit import page_data
from typer.testing import CliRunner
from wallfield import FAST, FIELD

from gcs_planner.cli.main import app
from gcs_planner.errors import VehicleError
from gcs_planner.mission.qgc_plan import read_plan
from gcs_planner.vehicle.fleet_upload import run_fleet
from gcs_planner.vehicle.upload import UploadJob
from sitl import SimConfig, SimVehicle

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")
ALL = sorted(f"C{i}" for i in range(1, 10))


def reached(rec: Path) -> list[str]:
    return [c["name"] for c in json.loads((rec / "flight.json").read_text())["checkpoints"] if c["reached"]]


def test_two_vehicles_fly_their_shares_at_once(tmp_path: Path) -> None:
    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    out = tmp_path / "rec"
    res = CliRunner().invoke(
        app, ["upload", str(field), "--sitl", "--vehicles", "2", "--no-live", "-o", str(out), *FAST]
    )
    assert res.exit_code == 0, res.output[-4000:]
    got, alts, starts = [], [], []
    for k in (1, 2):
        rec = out / f"vehicle-{k}"
        up = json.loads((rec / "upload.json").read_text())
        assert up["verification"]["state"] == "verified"
        alts.append(up["plan_summary"]["altitude_m"])
        assert json.loads((rec / "flight.json").read_text())["completed"]
        got += reached(rec)
        starts.append(up["plan_summary"]["takeoff_at_s"])
    assert sorted(got) == ALL
    assert alts[0] != alts[1] and starts[0] < starts[1]
    fleet = json.loads((out / "fleet.json").read_text())
    assert fleet["every_checkpoint_once"] and fleet["checkpoints_reached"] == 9
    assert [v["state"] for v in fleet["vehicles"]] == ["flown", "flown"]
    assert sorted(n for v in fleet["vehicles"] for n in v["reached"]) == ALL
    page = page_data((out / "map.html").read_text())  # the whole fleet on one map
    assert page["kind"] == "flight" and [t["group"] for t in page["flight"]["tracks"]] == [
        "vehicle 1",
        "vehicle 2",
    ]
    assert [v["status"] for v in page["flight"]["visits"]] == ["reached"] * 9
    # one display for the fleet: every status line names its vehicle, both vehicles' rows appear
    status = [ln for ln in res.output.splitlines() if "| checkpoints " in ln]
    assert status and all(ln.startswith(("[vehicle 1] [", "[vehicle 2] [")) for ln in status)
    assert {ln[:11] for ln in status} == {"[vehicle 1]", "[vehicle 2]"}
    # the upload of both ended before the first arming: no vehicle flew while another was unverified
    lines = res.output.splitlines()
    first_arm = min(i for i, ln in enumerate(lines) if ln.endswith("] armed"))
    verified = [i for i, ln in enumerate(lines) if "verified: the vehicle holds exactly" in ln]
    assert len(verified) == 2 and max(verified) < first_arm


def _sims(homes: list[tuple[float, float, float]], speedup: float = 20) -> list[SimVehicle]:
    """Bundled vehicles bound to ports the OS picked, as an operator's own simulators would be."""
    return [
        SimVehicle(
            SimConfig(home=h, speedup=speedup, udp_target=None, udp_bind=("127.0.0.1", 0), sysid=k)
        ).start()
        for k, h in enumerate(homes, 1)
    ]


@pytest.fixture(scope="module")
def fleet_plans(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    tmp = tmp_path_factory.mktemp("fleet")
    field = tmp / "wall.geojson"
    field.write_text(FIELD)
    res = CliRunner().invoke(app, ["plan", str(field), "-o", str(tmp / "plan"), "--vehicles", "2", *FAST])
    assert res.exit_code == 0, res.output
    return field, [tmp / "plan" / f"mission-v{k}.plan" for k in (1, 2)]


def _home(plan: Path) -> tuple[float, float, float]:
    m = read_plan(plan.read_text())
    return (m.home_lat, m.home_lon, float(m.home_amsl_m))


def test_one_connect_per_vehicle_flies_each_on_its_own_url(tmp_path: Path, fleet_plans: Any) -> None:
    field, plans = fleet_plans
    sims = _sims([_home(plans[0])] * 2)
    urls = [f"udpout://127.0.0.1:{s.port}" for s in sims]
    out = tmp_path / "rec"
    try:
        res = CliRunner().invoke(
            app,
            ["upload", str(field), "--vehicles", "2", "--connect", urls[0], "--connect", urls[1], "--start",
             "--speedup", "20", "--no-live", "-o", str(out), *FAST],
        )  # fmt: skip
    finally:
        for s in sims:
            s.stop()
    assert res.exit_code == 0, res.output[-4000:]
    for k, url in enumerate(urls, 1):
        up = json.loads((out / f"vehicle-{k}" / "upload.json").read_text())
        assert up["connection_url"] == url and up["verification"]["state"] == "verified"
    assert sorted(reached(out / "vehicle-1") + reached(out / "vehicle-2")) == ALL
    assert all(s.autopilot.armed_at > 0 for s in sims)  # each sim flew: its own share


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--connect", "udpin://0.0.0.0:1"], "error: --connect: 1 URL(s) given for 2 vehicle(s)"),
        (
            ["--connect", "udpin://0.0.0.0:1", "--connect", "udpin://0.0.0.0:1"],
            "error: --connect: the same URL twice",
        ),
    ],
)
def test_connections_that_do_not_match_the_fleet_are_one_line(
    tmp_path: Path, args: list[str], message: str
) -> None:
    field = tmp_path / "f.geojson"
    field.write_text(FIELD)
    res = CliRunner().invoke(app, ["upload", str(field), "--vehicles", "2", *args])
    assert res.exit_code == 2
    assert res.stderr.strip().startswith(message), res.stderr
    assert "planning" not in res.output  # refused before any work


def _jobs(plans: list[Path], sims: list[SimVehicle], out: Path, lines: list[str]) -> list[UploadJob]:
    jobs = []
    for k, (plan, sim) in enumerate(zip(plans, sims, strict=True), 1):

        def echo(line: str, k: int = k) -> None:
            lines.append(f"[vehicle {k}] {line}")

        jobs.append(
            UploadJob(
                source=plan, url=f"udpout://127.0.0.1:{sim.port}", out_dir=out / f"vehicle-{k}", start=True,
                live=False, speedup=20, connect_timeout_s=10, ready_timeout_s=30, monitor_timeout_s=120,
                echo=echo,
            )
        )  # fmt: skip
    return jobs


def test_one_vehicle_failing_its_checks_keeps_every_vehicle_on_the_ground(
    tmp_path: Path, fleet_plans: Any
) -> None:
    _, plans = fleet_plans
    lat, lon, alt = _home(plans[0])
    sims = _sims([(lat, lon, alt), (lat + 0.001, lon, alt)])  # vehicle 2 stands 111 m off the start
    lines: list[str] = []
    try:
        with pytest.raises(VehicleError) as err:
            asyncio.run(run_fleet(_jobs(plans, sims, tmp_path, lines), [0.0, 0.0], live=False))
        time.sleep(0.5)
        armed = [s.autopilot.armed_at for s in sims]
    finally:
        for s in sims:
            s.stop()
    msg = str(err.value)
    assert msg.startswith("vehicle 2: ") and "no vehicle was started" in msg
    assert "vehicle 1 holds its verified mission" in msg
    assert armed == [0.0, 0.0]
    first = json.loads((tmp_path / "vehicle-1" / "upload.json").read_text())
    assert first["verification"]["state"] == "verified"
    assert not (tmp_path / "vehicle-1" / "flight.json").exists()


def test_ctrl_c_aborts_the_flight_in_progress_and_keeps_the_waiting_one_down(
    tmp_path: Path, fleet_plans: Any
) -> None:
    _, plans = fleet_plans
    sims = _sims([_home(plans[0])] * 2)
    lines: list[str] = []
    jobs = _jobs(plans, sims, tmp_path, lines)

    def press_ctrl_c() -> None:  # once vehicle 1 is up and away; vehicle 2's slot is hours away
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if sims[0].autopilot.model.state.u > 5:
                os.kill(os.getpid(), signal.SIGINT)
                return
            time.sleep(0.05)

    presser = threading.Thread(target=press_ctrl_c, daemon=True)
    presser.start()
    try:
        results = asyncio.run(run_fleet(jobs, [0.0, 36_000.0], live=False))
        armed2 = sims[1].autopilot.armed_at
    finally:
        for s in sims:
            s.stop()
    presser.join(1)
    first, second = results
    assert [r.exit_code for r in first + second] == [130, 130]  # one flight each: aborted, not started
    assert first[0].report is not None and first[0].report["aborted"] == "rtl"
    assert first[0].report["landed"] and first[0].report["disarmed"]
    assert second[0].report is None and armed2 == 0.0
    assert any("[vehicle 2] not started: interrupted before its takeoff slot" in ln for ln in lines)
    up2 = json.loads((tmp_path / "vehicle-2" / "upload.json").read_text())
    assert up2["verification"]["state"] == "verified" and up2["flight"]["state"] == "not started"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # given back


def test_a_fleet_with_sorties_flies_every_vehicles_sorties_in_turn(tmp_path: Path) -> None:
    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    out = tmp_path / "rec"
    res = CliRunner().invoke(
        app,
        ["upload", str(field), "--sitl", "--vehicles", "2", "--endurance-s", "260", "--yes", "--no-live",
         "-o", str(out), *FAST],
    )  # fmt: skip
    assert res.exit_code == 0, res.output[-4000:]
    got = []
    for k in (1, 2):
        for s in (1, 2):
            rec = out / f"vehicle-{k}" / f"sortie-{s}"
            up = json.loads((rec / "upload.json").read_text())
            assert up["verification"]["state"] == "verified"
            assert up["plan_summary"]["sortie"] == s and up["plan_summary"]["vehicle"] == k
            assert json.loads((rec / "flight.json").read_text())["completed"]
            got += reached(rec)
        assert f"[vehicle {k}] sortie 1 landed: change the battery" in res.output
    assert sorted(got) == ALL  # each checkpoint once over four flights
    fleet = json.loads((out / "fleet.json").read_text())
    assert [v["flights"] for v in fleet["vehicles"]] == [2, 2] and fleet["every_checkpoint_once"]


def test_a_later_takeoff_waits_while_another_vehicle_flies_near_home() -> None:
    from gcs_planner.vehicle.display import FlightStatus
    from gcs_planner.vehicle.fleet_upload import _clear_to_take_off
    from gcs_planner.vehicle.home_check import distance_m

    lat, lon = 50.0, 8.0
    ref = type("Ref", (), {"home": (lat, lon, 100.0), "speed_m_s": 5.0, "planned": None})()
    prep = type("Prep", (), {"ref": ref})()
    lines: list[str] = []
    job = UploadJob(source=Path("f.geojson"), url="", out_dir=Path("."), speedup=100, echo=lines.append)
    here = FlightStatus(armed=False)
    # 60 s climb allowance at >= 5 m/s: 310 m; 200 m north of home is too close, 400 m is clear
    other = FlightStatus(armed=True, lat=lat + 200 / 111_195, lon=lon, ground_speed_m_s=2.0)
    assert 195 < distance_m(lat, lon, other.lat, other.lon) < 205

    async def scenario() -> tuple[bool, bool]:
        stop = asyncio.Event()
        task = asyncio.ensure_future(_clear_to_take_off(1, [here, other], prep, job, stop))  # type: ignore[arg-type]
        await asyncio.sleep(0.2)
        held = not task.done()
        other.lat = lat + 400 / 111_195  # flown away
        return held, await asyncio.wait_for(task, 2.0)

    held, cleared = asyncio.run(scenario())
    assert held and cleared
    assert lines == ["holding the takeoff: vehicle 2 flying near home"]
    other.lat, other.armed = lat, False  # landed at home: on the ground is no conflict
    assert asyncio.run(_clear_to_take_off(1, [here, other], prep, job, asyncio.Event()))  # type: ignore[arg-type]


def test_a_vehicle_that_never_answers_is_named_and_no_vehicle_starts(
    tmp_path: Path, fleet_plans: Any
) -> None:
    from ports import claim_udp_port

    field, plans = fleet_plans
    (sim,) = _sims([_home(plans[0])])
    silent = f"udpin://127.0.0.1:{claim_udp_port()}"  # nobody sends there
    try:
        res = CliRunner().invoke(
            app,
            ["upload", str(field), "--vehicles", "2", "--connect", f"udpout://127.0.0.1:{sim.port}",
             "--connect", silent, "--connect-timeout-s", "3", "--start", "--no-live",
             "-o", str(tmp_path / "r"), *FAST],
        )  # fmt: skip
        armed = sim.autopilot.armed_at
    finally:
        sim.stop()
    assert res.exit_code == 4, res.output[-2000:]
    line = res.stderr.strip()
    assert line.startswith(f"error: vehicle 2: no vehicle at {silent}") and line.endswith(
        "no vehicle was started"
    )
    assert armed == 0.0 and "Traceback" not in res.output
