"""Fuzz: hand-edit-like mutations of the bundled fields, through `validate` and `plan`.

Every run must end in exit 0 or 2 with no traceback; a bad field says so in `error:` lines, one
per problem, and writes nothing; a plan writes its whole output set, each file well-formed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fuzzkit import mutate_json
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from gcs_planner.cli.main import app

ROOT = Path(__file__).resolve().parents[2]
FIELDS = {
    name: json.loads((ROOT / "missions" / f"{name}.geojson").read_text())
    for name in ("fig5_nine", "scenario2")
}
SET = {"route.geojson", "summary.json", "mission.plan", "route.png", "map.html"}
SETTINGS = settings(
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)


def strict_json(text: str) -> object:
    def no_constant(name: str) -> object:
        raise ValueError(f"{name} in output")

    return json.loads(text, parse_constant=no_constant)


def run(args: list[str]):
    res = CliRunner().invoke(app, args)
    assert res.exit_code in (0, 2), (res.exit_code, res.stderr[-3000:], repr(res.exception))
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert "Traceback" not in res.output
    if res.exit_code == 2:
        lines = res.stderr.strip().splitlines()
        assert lines and all(line.startswith("error: ") for line in lines), lines
        assert all(len(line) < 600 for line in lines), max(lines, key=len)[:700]
    return res


@settings(SETTINGS, max_examples=200)
@given(name=st.sampled_from(sorted(FIELDS)), rnd=st.randoms(use_true_random=False), count=st.integers(1, 3))
def test_validate_survives_mutated_fields(tmp_path_factory, name: str, rnd, count: int) -> None:
    path = tmp_path_factory.mktemp("f") / "field.geojson"
    path.write_text(mutate_json(FIELDS[name], rnd, count))
    event(f"validate exit {run(['validate', str(path)]).exit_code}")


@settings(SETTINGS, max_examples=60)
@given(rnd=st.randoms(use_true_random=False), count=st.integers(1, 2), fix=st.booleans())
def test_plan_writes_the_whole_set_or_nothing(tmp_path_factory, rnd, count: int, fix: bool) -> None:
    base = tmp_path_factory.mktemp("p")
    path = base / "field.geojson"
    path.write_text(mutate_json(FIELDS["fig5_nine"], rnd, count))
    out = base / "out"
    res = run(["plan", str(path), "-o", str(out), "--time-limit-s", "1", *(["--fix"] if fix else [])])
    event(f"plan exit {res.exit_code}")
    if res.exit_code == 2:
        assert not out.exists()
        return
    assert {p.name for p in out.iterdir()} == SET
    summary = strict_json((out / "summary.json").read_text())
    route = strict_json((out / "route.geojson").read_text())
    strict_json((out / "mission.plan").read_text())
    assert (out / "route.png").read_bytes()[:4] == b"\x89PNG"
    roles = [f["properties"]["role"] for f in route["features"]]  # type: ignore[index]
    assert roles.count("visit") == summary["checkpoints"]  # type: ignore[index]
    assert roles.count("uncoverable") == len(summary["uncoverable"])  # type: ignore[index]


@pytest.mark.parametrize("command", ["validate", "show", "pareto"])
def test_a_deeply_nested_field_is_one_error(tmp_path: Path, command: str) -> None:
    path = tmp_path / "deep.geojson"
    path.write_text("[" * 100_000 + "]" * 100_000)
    res = run(
        [command, str(path), "-o", str(tmp_path / "o")] if command != "validate" else [command, str(path)]
    )
    assert res.exit_code == 2 and "nested too deeply" in res.stderr
