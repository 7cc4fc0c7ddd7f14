"""Resume on the bundled simulator: a flight ends half way (the vehicle returns by itself), `resume`
plans the checkpoints it did not reach from the record and flies them; over the two flights every
checkpoint is reached exactly once, and the new record links the old one."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from simkit import rtl_at_item
from typer.testing import CliRunner
from wallfield import FAST, FIELD

from gcs_planner.cli.main import app
from gcs_planner.mission.qgc_plan import read_plan

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")
ALL = sorted(f"C{i}" for i in range(1, 10))


def reached(record: Path) -> list[str]:
    flight = json.loads((record / "flight.json").read_text())
    return [c["name"] for c in flight["checkpoints"] if c["reached"]]


def test_an_interrupted_flight_resumes_over_what_it_did_not_reach(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    first = tmp_path / "first"
    with monkeypatch.context() as m:
        rtl_at_item(m, 8)  # PX4 seq: takeoff, speed, then waypoints; RTL before the end
        res = CliRunner().invoke(app, ["upload", str(field), "--sitl", "--no-live", "-o", str(first), *FAST])
    assert res.exit_code in (0, 4), res.output[-3000:]  # landed and disarmed, not every checkpoint
    done = reached(first)
    assert 0 < len(done) < len(ALL), done

    second = tmp_path / "second"
    res = CliRunner().invoke(app, ["resume", str(first), "--sitl", "--no-live", "-o", str(second), *FAST])
    assert res.exit_code == 0, res.output[-3000:]
    assert f"{len(done)} of 9 checkpoints reached in 1 flight(s); {9 - len(done)} left" in res.output
    again = reached(second)
    assert sorted(done + again) == ALL  # each exactly once over the two flights
    mission = read_plan((second / "mission.plan").read_text())
    stops = [it for it in mission.flight_items if it.command == 16 and it.param1 > 0]
    assert len(stops) == len(ALL) - len(done)
    up = json.loads((second / "upload.json").read_text())
    assert up["resumes"]["record"] == str(first.resolve())
    assert sorted(up["resumes"]["reached_before"]) == sorted(done)

    res = CliRunner().invoke(app, ["resume", str(second), "--sitl", "--no-live", *FAST])
    assert res.exit_code == 0 and "nothing to resume: every checkpoint was reached" in res.output


def test_a_directory_that_is_no_record_is_one_line(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["resume", str(tmp_path), "--sitl"])
    assert res.exit_code == 2
    assert (
        res.stderr.strip() == f"error: {tmp_path}: no upload.json here or in sortie-<k>/: not a flight record"
    )


def test_resume_plans_from_where_the_vehicle_stands(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The vehicle came down 36 m from the start for its battery change: the rest is planned from
    its home, round the wall, and flown."""
    import numpy as np
    from ports import claim_udp_port

    from gcs_planner.field.frame import Frame
    from gcs_planner.field.geojson import load_field
    from sitl import SimConfig, SimVehicle

    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    rec = tmp_path / "first"
    rec.mkdir()
    (rec / "upload.json").write_text(json.dumps({"field": str(field)}))
    done = ["C1", "C2", "C3", "C4", "C5"]
    cps = [{"name": n, "reached": n in done} for n in ALL]
    (rec / "flight.json").write_text(json.dumps({"checkpoints": cps}))
    fld = load_field(field)
    lat, lon = Frame(fld.start.lat, fld.start.lon).latlon(np.array([[-20.0, -30.0]]))[0]
    port = claim_udp_port()
    sim = SimVehicle(
        SimConfig(home=(float(lat), float(lon), 0.0), speedup=20, udp_target=("127.0.0.1", port))
    )
    sim.start()
    try:
        out = tmp_path / "second"
        url = f"udpin://127.0.0.1:{port}"
        res = CliRunner().invoke(
            app, ["resume", str(rec), "--connect", url, "--start", "--no-live", "-o", str(out), *FAST]
        )
    finally:
        sim.stop()
    assert res.exit_code == 0, res.output[-3000:]
    assert "m from the field's start: planning from the vehicle's home" in res.output
    mission = read_plan((out / "mission.plan").read_text())
    assert (round(mission.home_lat, 7), round(mission.home_lon, 7)) == (
        round(float(lat), 7),
        round(float(lon), 7),
    )
    assert sorted(reached(out)) == sorted(set(ALL) - set(done))
