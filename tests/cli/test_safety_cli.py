"""plan, export and upload with a planner that sends the route through an obstacle: the safety
re-check stops each with exit 3, one error line, and nothing written."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from fieldkit import SITE, field_text, rect
from typer.testing import CliRunner

from gcs_planner.cli.main import app
from gcs_planner.field.frame import Frame
from gcs_planner.plan import pipeline

MARGIN = 2.0


def args() -> tuple:
    return [(100, 0), (0, 100)], [rect(40, 40, 60, 60)], rect(-50, -50, 150, 150)


def ll(x: float, y: float) -> tuple[float, float]:
    lat, lon = Frame(*SITE).latlon(np.asarray([[x, y]], dtype=float))[0]
    return float(lat), float(lon)


@pytest.fixture()
def field_file(tmp_path: Path) -> Path:
    pts, obstacles, boundary = args()
    path = tmp_path / "field.geojson"
    path.write_text(field_text(pts, obstacles, boundary, mission={"safety_margin_m": MARGIN}))
    return path


@pytest.fixture()
def broken_planner(monkeypatch):
    """The planner's route, sent through the obstacle's centre on its way home."""
    real = pipeline.to_georoute

    def through_the_obstacle(plan, uncoverable=()):
        r = real(plan, uncoverable)
        return dataclasses.replace(r, path=(*r.path[:-1], ll(50, 50), r.path[-1]), visit_at=(*r.visit_at, -1))

    monkeypatch.setattr(pipeline, "to_georoute", through_the_obstacle)


@pytest.mark.parametrize(
    "command, target",
    [("plan", "out"), ("export", "out/m.plan"), ("export", "out/m.kml"), ("upload", "out")],
)
def test_cli_exits_3_and_writes_nothing(broken_planner, field_file: Path, tmp_path: Path, command, target):
    out = tmp_path / target
    if command == "export":
        out.parent.mkdir()
    extra = ["--connect", "udpin://127.0.0.1:9"] if command == "upload" else []
    res = CliRunner().invoke(
        app,
        [command, str(field_file), "-o", str(out), "--time-limit-s", "1", *extra],
    )
    assert res.exit_code == 3, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: safety check failed"), lines
    assert "enters obstacle 'O1'" in lines[0]
    assert "Traceback" not in res.output
    written = [p for p in tmp_path.rglob("*") if p.is_file() and p != field_file]
    assert written == [], written
