"""Resume on real PX4 SIH and ArduCopter SITL, sorties on PX4 (../shared/sitl; skipped where a
build is absent).

Resume: a flight is interrupted half way by Ctrl-C (the tool commands RTL and waits for the
landing), `resume` plans what was not reached on a fresh SITL at the start and flies it: every
checkpoint reached exactly once over the two flights. Sorties: two sorties flown one after the
other on one SITL, each verified against what PX4 stores."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fieldkit import field_text, rect
from wallfield import FAST, FIELD, POINTS

from sitl import real

ROOT = Path(__file__).resolve().parents[2]
ALL = sorted(f"C{i}" for i in range(1, 10))
# no obstacle: the operator's RTL flies straight home, and through the wall of FIELD PX4's
# exclusion fence stops it (Geofence failsafe: it never lands), a limit of RTL, not of resume
OPEN = field_text(POINTS, boundary=rect(-40, -60, 260, 220), mission={"speed_m_s": 5, "altitude_m": 20})
NEEDS_PX4 = pytest.mark.skipif(bool(real.available("px4")), reason=real.available("px4") or "")


def gcs(*args: str) -> list[str]:
    return [sys.executable, "-m", "gcs_planner", *args]


def reached(record: Path) -> list[str]:
    flight = json.loads((record / "flight.json").read_text())
    return [c["name"] for c in flight["checkpoints"] if c["reached"]]


@pytest.mark.parametrize("kind", ["px4", "ardupilot"])
def test_interrupted_half_way_then_resumed_reaches_each_checkpoint_once(kind: str, tmp_path: Path) -> None:
    if real.available(kind):  # type: ignore[arg-type]
        pytest.skip(real.available(kind))  # type: ignore[arg-type]
    field = tmp_path / "open.geojson"
    field.write_text(OPEN)
    first = tmp_path / "first"
    proc = subprocess.Popen(
        gcs("upload", str(field), "--sitl", kind, "--no-live", "-o", str(first), *FAST),
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=os.environ.copy(),
    )  # fmt: skip
    lines: list[str] = []
    assert proc.stdout is not None
    deadline = time.monotonic() + 600
    for line in proc.stdout:
        lines.append(line)
        if any(f"checkpoints {k}/9" in line for k in (3, 4, 5, 6)):
            proc.send_signal(signal.SIGINT)  # the operator's Ctrl-C: RTL
            break
        assert time.monotonic() < deadline, "".join(lines[-30:])
    try:
        out, _ = proc.communicate(timeout=600)
    except subprocess.TimeoutExpired:
        proc.terminate()  # the tool stops its SITL by PID on SIGTERM
        out, _ = proc.communicate(timeout=120)
        raise AssertionError("".join(lines[-40:]) + out[-3000:]) from None
    lines.append(out)
    text = "".join(lines)
    assert proc.returncode == 130, text[-3000:]
    done = reached(first)
    assert 0 < len(done) < 9, text[-3000:]
    second = tmp_path / "second"
    res = subprocess.run(
        gcs("resume", str(first), "--sitl", kind, "--no-live", "-o", str(second), *FAST),
        cwd=ROOT, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    again = reached(second)
    assert sorted(done + again) == ALL
    up = json.loads((second / "upload.json").read_text())
    assert up["resumes"]["record"] == str(first.resolve())
    assert up["verification"]["state"] == "verified"


@NEEDS_PX4
def test_px4_flies_two_sorties_one_after_the_other(tmp_path: Path) -> None:
    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    out = tmp_path / "rec"
    args = ("--sitl", "px4", "--endurance-s", "310", "--yes", "--no-live", "-o", str(out), *FAST)
    res = subprocess.run(
        gcs("upload", str(field), *args), cwd=ROOT, capture_output=True, text=True, timeout=1200
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    got: list[str] = []
    for k in (1, 2):
        up = json.loads((out / f"sortie-{k}" / "upload.json").read_text())
        assert up["verification"]["state"] == "verified" and up["plan_summary"]["sortie"] == k
        got += reached(out / f"sortie-{k}")
    assert sorted(got) == ALL
