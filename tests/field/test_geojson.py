"""Field validation: every bundled field passes; every bad field fails with the right one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner.errors import FieldError
from gcs_planner.field.geojson import load_field, parse_field
from gcs_planner.field.scene import build_scene

HERE = Path(__file__).resolve().parent
MISSIONS = HERE.parents[1] / "missions"
sys.path.insert(0, str(HERE / "corpus"))
from make_bad_fields import EXPECTED  # noqa: E402

BUNDLED = sorted(MISSIONS.glob("*.geojson"))


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args], capture_output=True, text=True, timeout=120
    )


def test_bundled_fields_exist() -> None:
    names = {p.stem for p in BUNDLED}
    assert {"fig5_nine", "scenario1", "scenario2", "estate"} <= names


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_field_validates(path: Path) -> None:
    res = run_cli("validate", str(path))
    assert res.returncode == 0, res.stderr
    assert ": ok" in res.stdout and "checkpoints" in res.stdout and "grid" in res.stdout


def test_scenario2_reports_checkpoints_inside_obstacles() -> None:
    scene = build_scene(load_field(MISSIONS / "scenario2.geojson"))
    inside = [scene.names[i] for i in scene.unreachable.nonzero()[0]]
    assert inside == ["P5", "P11", "P23", "P24", "P25", "P33", "P40", "P41", "P47", "P48"]


def test_corpus_is_complete() -> None:
    on_disk = {p.stem for p in (HERE / "corpus" / "bad").glob("*.geojson")}
    assert on_disk == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_field_rejected_with_one_clear_line(name: str) -> None:
    res = run_cli("validate", str(HERE / "corpus" / "bad" / f"{name}.geojson"))
    assert res.returncode == 2
    assert "Traceback" not in res.stderr + res.stdout
    lines = res.stderr.strip().splitlines()
    assert lines and all(line.startswith("error: ") for line in lines), res.stderr
    assert any(EXPECTED[name] in line for line in lines), (EXPECTED[name], res.stderr)
    assert len(lines) == 1, res.stderr


def test_fix_repairs_self_intersection() -> None:
    path = HERE / "corpus" / "bad" / "self_intersecting_polygon.geojson"
    res = run_cli("validate", "--fix", str(path))
    assert res.returncode == 0, res.stderr
    assert "warning:" in res.stdout and "repaired" in res.stdout


def test_all_problems_reported_at_once() -> None:
    doc = json.loads((HERE / "corpus" / "good_small.geojson").read_text())
    doc["features"][1]["properties"]["role"] = "tree"
    doc["features"][2]["geometry"]["coordinates"] = [2.8, 101.5]
    with pytest.raises(FieldError) as err:
        parse_field(json.dumps(doc))
    assert len(err.value.problems) == 2


def test_cli_option_overrides_and_rejects_bad_value() -> None:
    path = str(HERE / "corpus" / "good_small.geojson")
    ok = run_cli("validate", path, "--cell-m", "2", "--safety-margin-m", "1")
    assert ok.returncode == 0 and "of 2 m" in ok.stdout and "safety margin 1 m" in ok.stdout
    bad = run_cli("validate", path, "--speed-m-s", "-1")
    assert bad.returncode == 2 and bad.stderr.strip() == "error: --speed-m-s: -1.0 is outside (0, 30]"


def test_missing_file_is_clear() -> None:
    res = run_cli("validate", "no/such/field.geojson")
    assert res.returncode == 2 and "no such file" in res.stderr and "Traceback" not in res.stderr


def test_multipoint_checkpoints_and_finish() -> None:
    doc = json.loads((HERE / "corpus" / "good_small.geojson").read_text())
    a, b = doc["features"][1]["geometry"]["coordinates"], doc["features"][2]["geometry"]["coordinates"]
    doc["features"][1] = {
        "type": "Feature",
        "properties": {"role": "checkpoint", "name": "row"},
        "geometry": {"type": "MultiPoint", "coordinates": [a, b]},
    }
    doc["features"][2] = {
        "type": "Feature",
        "properties": {"role": "finish"},
        "geometry": {"type": "Point", "coordinates": [a[0], b[1]]},
    }
    fld = parse_field(json.dumps(doc))
    assert [c.name for c in fld.checkpoints] == ["row.1", "row.2"]
    assert fld.finish is not None


def test_show_writes_png(tmp_path: Path) -> None:
    out = tmp_path / "f.png"
    res = run_cli("show", str(MISSIONS / "scenario2.geojson"), "-o", str(out))
    assert res.returncode == 0, res.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra", [["x"], [None], [1.0, "m"]])
def test_every_value_of_a_position_is_a_number(extra: list) -> None:
    """RFC 7946: a position is an array of numbers; a value past the altitude is no exception."""
    doc = json.loads((HERE / "corpus" / "good_small.geojson").read_text())
    pos = doc["features"][1]["geometry"]["coordinates"]
    doc["features"][1]["geometry"]["coordinates"] = [pos[0], pos[1], 0.0, *extra]
    with pytest.raises(FieldError, match=r"feature 1 .*coordinates must be \[lon, lat\] numbers"):
        parse_field(json.dumps(doc))
    doc["features"][1]["geometry"]["coordinates"] = [pos[0], pos[1], 0.0, 7.0]  # four numbers: fine
    parse_field(json.dumps(doc))
