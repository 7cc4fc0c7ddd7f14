"""Every option is checked before any work starts, with one line that names it.

"Before any work" is tested without a clock: the field named does not exist, so a command that
read it (or planned) before checking its options would report the missing file instead.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcs_planner.cli.main import app

ROOT = Path(__file__).resolve().parents[2]
MISSING = "no-such-field.geojson"

CASES = [
    ("plan", ["--d-weight", "inf"], "--d-weight: must be a finite number"),
    ("plan", ["--d-weight", "-1"], "--d-weight: -1 is outside [0, 1e+06]"),
    ("plan", ["--max-coverage-loss", "inf"], "--max-coverage-loss: must be a finite number"),
    ("plan", ["--max-coverage-loss", "nan"], "--max-coverage-loss: must be a finite number"),
    ("plan", ["--max-coverage-loss", "-3"], "--max-coverage-loss: -3 is outside [0, 100]"),
    ("plan", ["--time-limit-s", "inf"], "--time-limit-s: must be a finite number"),
    ("plan", ["--time-limit-s", "0"], "--time-limit-s: 0 is outside (0, 86400]"),
    ("plan", ["--population", "1000000"], "--population: 1000000 is outside [5, 10000]"),
    ("plan", ["--population", "12"], "--population: 12 is not a multiple of --group-size 5"),
    ("plan", ["--group-size", "1", "--population", "4"], "--group-size: 1 is outside [2, 10000]"),
    ("plan", ["--seed", "-1"], "--seed: -1 is outside [0, 4294967295]"),
    ("plan", ["--seed", "9" * 400], "--seed: a 400-digit number is outside"),
    ("plan", ["--stall-generations", "0"], "--stall-generations: 0 is outside"),
    ("plan", ["--pick", "bogus"], "--pick: unknown rule 'bogus'"),
    ("plan", ["--pick", "weight=2"], "--pick: 'weight=2': the weight must be in [0, 1]"),
    ("plan", ["--path-planner", "magic"], "--path-planner: 'magic' is not one of grid, visibility"),
    ("plan", ["--altitude-m", "inf"], "--altitude-m: must be a finite number"),
    ("plan", ["--cell-m", "nan"], "--cell-m: must be a finite number"),
    ("plan", ["--safety-margin-m", "-1"], "--safety-margin-m: -1.0 is outside [0, 100]"),
    ("plan", ["--hold-s", "inf"], "--hold-s: must be a finite number"),
    ("plan", ["--acceptance-radius-m", "0"], "--acceptance-radius-m: 0 is outside (0, 100]"),
    ("plan", ["--gimbal-pitch-deg", "nan"], "--gimbal-pitch-deg: must be a finite number"),
    ("plan", ["--end", "crash"], "--end: 'crash' is not one of auto, rtl, land, loiter"),
    ("plan", ["--autopilot", "inav"], "--autopilot: 'inav' is not one of px4, ardupilot"),
    ("export", ["-o", "x.plan", "--pick", "bogus"], "--pick: unknown rule"),
    ("export", ["-o", "x.plan", "--speed-m-s", "1e400"], "--speed-m-s: must be a finite number"),
    ("validate", ["--coverage-radius-m", "inf"], "--coverage-radius-m: must be a finite number"),
    ("show", ["--cell-m", "-1"], "--cell-m: -1.0 is outside [0.05, 50]"),
    ("pareto", ["--r-max-m", "nan"], "--r-max-m: must be a finite number"),
    ("pareto", ["--r-max-m", "inf"], "--r-max-m: must be a finite number"),
    ("pareto", ["--r-max-m", "-5"], "--r-max-m: -5 is outside [0, 1000]"),
    ("pareto", ["--weights", "0,inf"], "--weights: each weight must be a finite number"),
    ("pareto", ["--weights", "0,nan"], "--weights: each weight must be a finite number"),
    ("pareto", ["--weights", "a,b"], "--weights: 'a,b' is not a comma-separated list"),
    ("pareto", ["--workers", "0"], "--workers: 0 is outside [1, 256]"),
    ("pareto", ["--workers", "-1"], "--workers: -1 is outside [1, 256]"),
    ("pareto", ["--r-steps", "0"], "--r-steps: 0 is outside [1, 1000]"),
    ("pareto", ["--pick", "bogus"], "--pick: unknown rule"),
    ("pareto", ["--time-limit-s", "nan"], "--time-limit-s: must be a finite number"),
    ("upload", ["--sitl", "--d-weight", "inf"], "--d-weight: must be a finite number"),
    ("upload", ["--sitl", "--hold-s", "-1"], "--hold-s: -1 is outside [0, 3600]"),
    ("upload", ["--sitl", "--speedup", "inf"], "--speedup: must be positive"),
]


@pytest.mark.parametrize(
    ("command", "args", "message"), CASES, ids=[f"{c}{' '.join(a)}" for c, a, _ in CASES]
)
def test_a_bad_option_is_named_before_the_field_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str, args: list[str], message: str
) -> None:
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, [command, MISSING, *args])
    assert res.exit_code == 2, (res.exit_code, res.output, res.exception)
    assert isinstance(res.exception, SystemExit), res.exception
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert message in lines[0], lines[0]
    assert MISSING not in lines[0]
    assert list(tmp_path.iterdir()) == []  # no output, no directory


def test_the_same_checks_from_a_real_process() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "gcs_planner", "pareto", MISSING, "--weights", "inf", "--workers", "0"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith("error: --r-max-m") or res.stderr.startswith("error: --workers")
