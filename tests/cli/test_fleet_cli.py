"""`plan` / `export --vehicles K`: a mission per vehicle on its own layer, read back and flown on
paper through shapely against the field's obstacles; the fleet figures in summary.json."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import shapely
from typer.testing import CliRunner
from wallfield import FAST, FIELD, flown_line

from gcs_planner.cli.main import app
from gcs_planner.field.frame import Frame
from gcs_planner.field.geojson import load_field
from gcs_planner.mission.items import CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT
from gcs_planner.mission.qgc_plan import read_plan


def run(*args: str):
    return CliRunner().invoke(app, list(args))


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("fleet")
    field = tmp / "field.geojson"
    field.write_text(FIELD)
    out = tmp / "out"
    res = run("plan", str(field), "-o", str(out), "--vehicles", "2", *FAST)
    assert res.exit_code == 0, res.output
    return field, out


def test_each_vehicle_flies_its_share_on_its_layer_clear_of_the_wall(fleet) -> None:
    field, out = fleet
    summary = json.loads((out / "summary.json").read_text())
    fld = load_field(field)
    frame = Frame(fld.start.lat, fld.start.lon)
    wall = shapely.transform(fld.obstacles[0].geometry, lambda p: frame.xy(p[:, 1], p[:, 0]))
    assert sorted(p.name for p in out.glob("mission*.plan")) == ["mission-v1.plan", "mission-v2.plan"]
    seen, alts = [], []
    for v in summary["vehicles"]:
        mission = read_plan((out / f"mission-v{v['vehicle']}.plan").read_text())
        assert flown_line(mission, frame).distance(wall) >= fld.mission.safety_margin_m - 0.02
        alts.append(
            {it.z for it in mission.flight_items if it.command in (CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT)}
        )
        assert alts[-1] == {v["altitude_m"]}
        seen += v["checkpoints"]
    assert sorted(seen) == sorted(c.name for c in fld.checkpoints)
    assert alts[0] != alts[1]
    d = summary["deconfliction"]
    assert d["ok"] and d["takeoff_at_s"][0] == 0 and d["takeoff_at_s"][1] > 0
    assert summary["makespan_s"] >= max(v["flight_time_s"] for v in summary["vehicles"])
    doc = json.loads((out / "route.geojson").read_text())
    routes = [f["properties"]["vehicle"] for f in doc["features"] if f["properties"]["role"] == "route"]
    assert routes == [1, 2]
    assert all("vehicle" in f["properties"] for f in doc["features"] if f["properties"]["role"] == "visit")


def test_the_fleet_is_shorter_than_one_vehicle(fleet) -> None:
    _, out = fleet
    summary = json.loads((out / "summary.json").read_text())
    assert summary["makespan_s"] < summary["flight_time"]["arm_to_disarm_s"]


def test_export_writes_one_file_per_vehicle(fleet, tmp_path: Path) -> None:
    field, out = fleet
    res = run("export", str(field), "-o", str(tmp_path / "X.plan"), "--vehicles", "2", *FAST)
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["X-v1.plan", "X-v2.plan"]
    assert (tmp_path / "X-v1.plan").read_text() == (out / "mission-v1.plan").read_text()


@pytest.mark.parametrize("value", ["0", "-2", "33"])
def test_a_bad_vehicle_count_is_named_before_any_work(tmp_path: Path, monkeypatch, value: str) -> None:
    monkeypatch.chdir(tmp_path)
    res = run("plan", "no-such-field.geojson", "--vehicles", value)
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert lines == [f"error: --vehicles: {value} is outside [1, 32]"], lines
    assert list(tmp_path.iterdir()) == []
