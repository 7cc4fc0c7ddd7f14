"""Sorties flown on the bundled simulator: one after the other on one connection, each uploaded,
verified and flown after the operator's go; `--sortie K` uploads one; a "no" at the prompt stops.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner
from wallfield import FAST, FIELD

from gcs_planner.cli.main import app

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")
ENDURANCE = ["--endurance-s", "310"]  # 264 s as one mission, 248 s usable: two sorties


@pytest.fixture
def field(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    path = tmp_path / "wall.geojson"
    path.write_text(FIELD)
    return path


def upload(field: Path, out: Path, *args: str, stdin: str | None = None):
    return CliRunner().invoke(
        app,
        ["upload", str(field), "--sitl", "--no-live", "-o", str(out), *ENDURANCE, *FAST, *args],
        input=stdin,
    )


def test_the_sorties_fly_one_after_the_other_and_reach_every_checkpoint_once(
    field: Path, tmp_path: Path
) -> None:
    out = tmp_path / "rec"
    res = upload(field, out, "--yes")
    assert res.exit_code == 0, res.output[-3000:]
    dirs = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert dirs == ["sortie-1", "sortie-2"], dirs
    reached: list[str] = []
    for k, d in enumerate(dirs, 1):
        up = json.loads((out / d / "upload.json").read_text())
        assert up["plan_summary"]["sortie"] == k and up["plan_summary"]["sorties"] == 2
        assert up["verification"]["state"] == "verified"
        flight = json.loads((out / d / "flight.json").read_text())
        assert flight["completed"]
        reached += [c["name"] for c in flight["checkpoints"] if c["reached"]]
    assert sorted(reached) == sorted(f"C{i}" for i in range(1, 10))
    assert res.output.count("Takeoff detected") == 2  # one watcher per flight (PX4's text, as the real one)


def test_sortie_k_uploads_that_one_only(field: Path, tmp_path: Path) -> None:
    out = tmp_path / "rec"
    res = upload(field, out, "--sortie", "2", "--connect-timeout-s", "30")
    assert res.exit_code == 0, res.output[-3000:]
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["sortie-2"]
    assert "not started" not in res.output  # --sitl flies


def test_no_at_the_prompt_stops_after_the_landing(field: Path, tmp_path: Path) -> None:
    out = tmp_path / "rec"
    res = upload(field, out, stdin="n\n")
    assert res.exit_code == 0, res.output[-3000:]
    assert "stopped before sortie 2 of 2" in res.output
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["sortie-1"]


def test_sortie_out_of_range_is_named_and_nothing_flies(field: Path, tmp_path: Path) -> None:
    res = upload(field, tmp_path / "rec", "--sortie", "3")
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert lines[-1] == "error: --sortie: 3 is outside [1, 2] (the plan has 2 sortie(s))", lines
    assert not (tmp_path / "rec").exists()


def test_a_sortie_the_vehicles_own_parameters_make_too_long_is_refused_before_upload(
    field: Path, tmp_path: Path
) -> None:
    """The split is priced with the dialect's defaults before any connection; a vehicle that
    climbs and lands far slower (its own MPC_Z_V_AUTO_UP, MPC_LAND_SPEED) would outlast the
    battery, so the sortie is refused when the vehicle's parameters are read, nothing uploaded."""
    import asyncio

    from gcs_planner.errors import VehicleError
    from gcs_planner.mission.qgc_plan import read_plan
    from gcs_planner.vehicle.upload import UploadJob, run_upload
    from sitl import SimConfig, SimVehicle

    plans = tmp_path / "plans"
    res = CliRunner().invoke(app, ["plan", str(field), "-o", str(plans), *ENDURANCE, *FAST])
    assert res.exit_code == 0, res.output
    plan = plans / "mission-1.plan"
    m = read_plan(plan.read_text())
    budget = 310 * 0.8

    def attempt(slow: bool) -> tuple[Path, Exception | None, int]:
        sim = SimVehicle(SimConfig(home=(m.home_lat, m.home_lon, m.home_amsl_m), speedup=20, udp_target=None))
        if slow:
            sim.autopilot.params.set("MPC_Z_V_AUTO_UP", 0.3)
            sim.autopilot.params.set("MPC_LAND_SPEED", 0.2)
        sim.start()
        out = tmp_path / ("slow" if slow else "default")
        job = UploadJob(
            source=plan, url=f"udpout://127.0.0.1:{sim.port}", out_dir=out, budget_s=budget, live=False,
            connect_timeout_s=10, ready_timeout_s=30, echo=lambda _line: None,
        )  # fmt: skip
        try:
            asyncio.run(run_upload(job))
            err = None
        except VehicleError as exc:
            err = exc
        finally:
            sim.stop()
        return out, err, len(sim.autopilot.missions.items(0))  # MAV_MISSION_TYPE_MISSION

    out, err, held = attempt(slow=False)
    assert err is None and held == len(m.items)
    assert json.loads((out / "upload.json").read_text())["verification"]["state"] == "verified"
    out, err, held = attempt(slow=True)
    assert err is not None and str(err).startswith("the mission takes ")
    assert f"more than the {budget:.0f} s a battery allows" in str(err)
    up = json.loads((out / "upload.json").read_text())
    assert up["verification"]["state"] == "not uploaded"
    assert held == 0  # nothing was sent
