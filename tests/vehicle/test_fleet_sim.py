"""A fleet of two flown at once on two bundled vehicles: each uploads and verifies its own route at
its own layer, they take off in sequence, and together they reach every checkpoint once."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcs_planner.cli.main import app
from tests.cli.test_sorties_cli import FAST, FIELD

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def test_two_vehicles_fly_their_shares_at_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    out = tmp_path / "rec"
    res = CliRunner().invoke(
        app, ["upload", str(field), "--sitl", "--vehicles", "2", "--no-live", "-o", str(out), *FAST]
    )
    assert res.exit_code == 0, res.output[-4000:]
    reached, alts, starts = [], [], []
    for k in (1, 2):
        rec = out / f"vehicle-{k}"
        up = json.loads((rec / "upload.json").read_text())
        assert up["verification"]["state"] == "verified"
        alts.append(up["plan_summary"]["altitude_m"])
        flight = json.loads((rec / "flight.json").read_text())
        assert flight["completed"]
        reached += [c["name"] for c in flight["checkpoints"] if c["reached"]]
        starts.append(up["plan_summary"]["takeoff_at_s"])
    assert sorted(reached) == sorted(f"C{i}" for i in range(1, 10))
    assert alts[0] != alts[1] and starts[0] < starts[1]
    assert "[vehicle 1] flight completed" in res.output and "[vehicle 2] flight completed" in res.output


def test_a_fleet_upload_to_real_vehicles_is_refused_before_any_work(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app, ["upload", str(tmp_path / "none.geojson"), "--connect", "udpin://x", "--vehicles", "2"]
    )
    assert res.exit_code == 2
    assert res.stderr.strip().startswith(
        "error: --vehicles: upload flies a fleet on the bundled simulator only"
    )
