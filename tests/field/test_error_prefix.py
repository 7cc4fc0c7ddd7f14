"""Every field problem that concerns one feature starts with "feature N ('name'): ", N its index
in the file's `features` and name its own (or the default the loader gives it), checked against
the file itself for the whole bad-field corpus."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcs_planner.cli.main import app

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "corpus"))
from make_bad_fields import EXPECTED  # noqa: E402

PREFIX = re.compile(r"^feature (\d+)(?: \('([^']*)'\))?: ")
# problems of the whole file, not of one feature
WHOLE_FILE = {"not_json", "not_geojson", "not_collection", "no_start", "no_checkpoints", "grid_too_large",
              "unknown_mission_option", "bad_mission_value", "huge_mission_value", "two_starts",
              "two_boundaries", "huge_coordinate"}  # fmt: skip


def problems(name: str) -> list[str]:
    """The problems as `validate` prints them (it also checks the grid and reachability)."""
    res = CliRunner().invoke(app, ["validate", str(HERE / "corpus" / "bad" / f"{name}.geojson")])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert all(line.startswith("error: ") for line in lines), lines
    return [line.removeprefix("error: ") for line in lines]


@pytest.mark.parametrize("name", sorted(set(EXPECTED) - WHOLE_FILE))
def test_feature_problems_name_their_feature(name: str) -> None:
    doc = json.loads((HERE / "corpus" / "bad" / f"{name}.geojson").read_text(), parse_constant=float)
    lines = problems(name)
    assert any(EXPECTED[name] in line for line in lines), lines
    for line in lines:
        m = PREFIX.match(line)
        assert m, line
        index, shown = int(m.group(1)), m.group(2)
        props = doc["features"][index].get("properties") or {}
        role = props.get("role")
        default = {"start": "start", "finish": "finish", "boundary": "boundary"}.get(role, "")
        assert shown == props.get("name", default) or (
            role == "checkpoint" and re.fullmatch(r"P\d+", shown)
        ), (
            line,
            props,
        )
        assert not PREFIX.match(line[m.end() :]), line  # the prefix once


@pytest.mark.parametrize("name", sorted(WHOLE_FILE & set(EXPECTED)))
def test_whole_file_problems_have_no_feature_prefix_or_the_right_one(name: str) -> None:
    for line in problems(name):
        assert EXPECTED[name] in line or PREFIX.match(line), line
