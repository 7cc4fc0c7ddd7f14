"""Mission files given to `upload` are refused at load for what no vehicle should be sent: the
tool's own exports pass, each edit below fails with one line naming the item."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs_planner.errors import MissionFileError
from gcs_planner.mission import MissionOptions, build_mission, load_mission_file, write_plan, write_waypoints
from gcs_planner.plan.pipeline import plan_field
from gcs_planner.plan.planner import PlanOptions

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def route():
    return plan_field(ROOT / "missions" / "fig5_nine.geojson", PlanOptions(time_limit_s=2.0)).route


@pytest.fixture(scope="module")
def plan_doc(route) -> dict:
    """fig5_nine as a PX4 .plan with its fence (boundary + the crown)."""
    return json.loads(write_plan(build_mission(route, MissionOptions(), "px4")))


@pytest.fixture(scope="module")
def waypoints_text(route) -> str:
    return write_waypoints(build_mission(route, MissionOptions(), "ardupilot"))


def load(tmp_path: Path, doc: dict | str, suffix: str = ".plan"):
    path = tmp_path / f"edited{suffix}"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return load_mission_file(path)


def first_waypoint(doc: dict) -> dict:
    return next(i for i in doc["mission"]["items"] if i["command"] == 16)


def test_the_tools_own_exports_load(tmp_path: Path, plan_doc: dict, waypoints_text: str) -> None:
    assert len(load(tmp_path, plan_doc).items) > 3
    assert len(load(tmp_path, waypoints_text, ".waypoints").items) > 3


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: first_waypoint(d)["params"].__setitem__(6, -100),
            "altitude -100 m above home: at or below",
        ),
        (lambda d: first_waypoint(d)["params"].__setitem__(6, None), "altitude nan is not a finite number"),
        (lambda d: first_waypoint(d)["params"].__setitem__(6, 0), "altitude 0 m above home: at or below"),
        (lambda d: first_waypoint(d)["params"].__setitem__(6, 5000), "above the 500 m ceiling"),
        (lambda d: first_waypoint(d)["params"].__setitem__(0, 1e39), "param 1 is infinite"),
        (
            lambda d: first_waypoint(d).__setitem__("command", 99999),
            "command 99999 is outside MAVLink's 0..65535",
        ),
        (lambda d: first_waypoint(d).__setitem__("command", 31337), "command 31337 is not a MAVLink command"),
        (lambda d: first_waypoint(d).__setitem__("frame", 99), "frame 99 is not one of"),
        (lambda d: first_waypoint(d).__setitem__("frame", 1), "frame 1 is not one of"),
        (lambda d: d["mission"].__setitem__("items", []), "it has no mission items"),
        (
            lambda d: d["geoFence"]["polygons"][-1].__setitem__(
                "polygon", [d["geoFence"]["polygons"][-1]["polygon"][k] for k in (0, 2, 1, 3)]
            ),
            "crosses itself (self-intersection at lat",
        ),
    ],
    ids=[
        "below-ground",
        "null-altitude",
        "at-ground",
        "above-ceiling",
        "param-beyond-float32",
        "command-99999",
        "unknown-command",
        "frame-99",
        "local-frame",
        "no-items",
        "bowtie-zone",
    ],
)
def test_an_edit_no_vehicle_should_get_is_refused(tmp_path: Path, plan_doc: dict, edit, message: str) -> None:
    doc = json.loads(json.dumps(plan_doc))
    if "polygon" in message or "crosses" in message:
        assert len(doc["geoFence"]["polygons"][-1]["polygon"]) >= 4
    edit(doc)
    with pytest.raises(MissionFileError) as err:
        load(tmp_path, doc)
    line = str(err.value)
    assert line.startswith("edited.plan: ") and message in line and "\n" not in line, line


def test_a_400_digit_command_is_refused_not_a_traceback(tmp_path: Path, plan_doc: dict) -> None:
    text = json.dumps(plan_doc).replace('"command": 16', '"command": ' + "9" * 400, 1)
    with pytest.raises(MissionFileError, match="command must be a non-negative integer"):
        load(tmp_path, text)


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [(10, "inf", "altitude inf is not a finite number"), (10, "-100", "at or below the ground"),
     (3, "99999", "command 99999"), (2, "99", "frame 99"), (4, "1e39", "param 1 is infinite")],
)  # fmt: skip
def test_waypoints_edits_are_refused(
    tmp_path: Path, waypoints_text: str, column: int, value: str, message: str
):
    lines = waypoints_text.splitlines()
    row = next(k for k, line in enumerate(lines) if line.split("\t")[3:4] == ["16"] and k > 1)
    cols = lines[row].split("\t")
    cols[column] = value
    lines[row] = "\t".join(cols)
    with pytest.raises(MissionFileError, match=message):
        load(tmp_path, "\n".join(lines) + "\n", ".waypoints")


def test_only_the_home_row_is_no_mission(tmp_path: Path, waypoints_text: str) -> None:
    lines = waypoints_text.splitlines()[:2]
    with pytest.raises(MissionFileError, match="it has no mission items"):
        load(tmp_path, "\n".join(lines) + "\n", ".waypoints")
