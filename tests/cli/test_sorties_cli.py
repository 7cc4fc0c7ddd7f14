"""`plan` and `export` with --endurance-s: the files the issue names, each sortie's mission read
back and flown on paper through shapely against the field's own obstacles, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from fieldkit import field_text
from typer.testing import CliRunner
from wallfield import FAST, FIELD, flown_line

from gcs_planner.cli.main import app
from gcs_planner.field.frame import Frame
from gcs_planner.field.geojson import load_field
from gcs_planner.mission.items import CMD_NAV_WAYPOINT
from gcs_planner.mission.qgc_plan import read_plan
from gcs_planner.mission.sorties import mission_time_s


def run(*args: str):
    return CliRunner().invoke(app, list(args))


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("sorties")
    field = tmp / "field.geojson"
    field.write_text(FIELD)
    out = tmp / "out"
    res = run("plan", str(field), "-o", str(out), "--endurance-s", "260", *FAST)
    assert res.exit_code == 0, res.output
    return field, out


def test_every_sortie_mission_reads_back_fits_the_battery_and_keeps_off_the_wall(planned) -> None:
    field, out = planned
    summary = json.loads((out / "summary.json").read_text())
    fld = load_field(field)
    frame = Frame(fld.start.lat, fld.start.lon)
    wall = shapely.transform(fld.obstacles[0].geometry, lambda p: frame.xy(p[:, 1], p[:, 0]))
    sorties = summary["sorties"]
    assert len(sorties) >= 2 and summary["endurance_s"] == 260 and summary["reserve_pct"] == 20
    assert summary["whole_mission_s"] > 260 * 0.8
    assert sorted(p.name for p in out.glob("mission*.plan")) == [
        f"mission-{k}.plan" for k in range(1, len(sorties) + 1)
    ]
    visited: list[str] = []
    by_name = {c.name: (c.lat, c.lon) for c in fld.checkpoints}
    for s in sorties:
        mission = read_plan((out / f"mission-{s['sortie']}.plan").read_text())
        assert mission_time_s(mission) <= 260 * 0.8 + 1e-6
        assert mission_time_s(mission) == pytest.approx(s["flight_time_s"], abs=0.05)
        line = flown_line(mission, frame)
        assert line.distance(wall) >= fld.mission.safety_margin_m - 0.02
        stops = [
            (it.x, it.y) for it in mission.flight_items if it.command == CMD_NAV_WAYPOINT and it.param1 > 0
        ]
        assert [tuple(np.round(p, 7)) for p in stops] == [
            tuple(np.round(by_name[n], 7)) for n in s["checkpoints"]
        ]
        visited += s["checkpoints"]
    assert sorted(visited) == sorted(by_name)


def test_route_geojson_has_one_route_per_sortie_and_every_visit_names_its_sortie(planned) -> None:
    _, out = planned
    summary = json.loads((out / "summary.json").read_text())
    doc = json.loads((out / "route.geojson").read_text())
    routes = [f for f in doc["features"] if f["properties"]["role"] == "route"]
    visits = [f for f in doc["features"] if f["properties"]["role"] == "visit"]
    assert [r["properties"]["sortie"] for r in routes] == list(range(1, len(summary["sorties"]) + 1))
    for s in summary["sorties"]:
        mine = [v["properties"]["name"] for v in visits if v["properties"]["sortie"] == s["sortie"]]
        assert mine == s["checkpoints"]
    for r in routes:  # each starts and ends at home
        coords = r["geometry"]["coordinates"]
        assert coords[0] == coords[-1]


def test_export_writes_one_plan_per_sortie(planned, tmp_path: Path) -> None:
    field, out = planned
    res = run("export", str(field), "-o", str(tmp_path / "X.plan"), "--endurance-s", "260", *FAST)
    assert res.exit_code == 0, res.output
    n = len(json.loads((out / "summary.json").read_text())["sorties"])
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"X-{k}.plan" for k in range(1, n + 1)]
    for k in range(1, n + 1):
        assert (tmp_path / f"X-{k}.plan").read_text() == (out / f"mission-{k}.plan").read_text()


def test_a_mission_that_fits_stays_one_mission_and_old_sortie_files_go(planned, tmp_path: Path) -> None:
    field, _ = planned
    out = tmp_path / "o"
    assert run("plan", str(field), "-o", str(out), "--endurance-s", "260", *FAST).exit_code == 0
    res = run("plan", str(field), "-o", str(out), "--endurance-s", "5000", *FAST)
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.glob("mission*.plan")) == ["mission.plan"]
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["sorties"]) == 1
    assert summary["sorties"][0]["checkpoints"] == summary["visiting_order"]


def test_a_checkpoint_no_battery_reaches_is_one_line_naming_it(tmp_path: Path) -> None:
    field = tmp_path / "far.geojson"
    field.write_text(field_text([(10, 10), (20, 0), (1500, 0)], mission={"speed_m_s": 5}))
    res = run("plan", str(field), "-o", str(tmp_path / "out"), "--endurance-s", "400", *FAST)
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: checkpoint 'C3' cannot be flown in one sortie")
    assert not (tmp_path / "out").exists()


BAD = [
    (["--endurance-s", "0"], "--endurance-s: 0 is outside (0, 86400]"),
    (["--endurance-s", "-5"], "--endurance-s: -5 is outside (0, 86400]"),
    (["--endurance-s", "nan"], "--endurance-s: must be a finite number"),
    (["--endurance-s", "600", "--reserve-pct", "100"], "--reserve-pct: 100 is outside [0, 100)"),
    (["--endurance-s", "600", "--reserve-pct", "-1"], "--reserve-pct: -1 is outside [0, 100]"),
    (["--reserve-pct", "inf"], "--reserve-pct: must be a finite number"),
]


@pytest.mark.parametrize("command", ["plan", "export", "upload"])
@pytest.mark.parametrize(("args", "message"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_sortie_options_are_named_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str, args: list[str], message: str
) -> None:
    monkeypatch.chdir(tmp_path)
    extra = {"plan": [], "export": ["-o", "x.plan"], "upload": ["--sitl"]}[command]
    res = run(command, "no-such-field.geojson", *extra, *args)
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], lines
    assert list(tmp_path.iterdir()) == []
