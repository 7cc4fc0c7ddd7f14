"""A fleet of two on real PX4 SIH instances (`-i 0`, `-i 1`) and on two ArduCopter SITL instances
(`-I0`, `-I1`), from ../shared/sitl (skipped where a build is absent): `gcs-plan upload FIELD
--sitl px4 --vehicles 2` as a user types it. Each instance
holds and verifies its own mission, flies it at its own altitude layer, takes off in its slot, and
together they reach every checkpoint exactly once."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from wallfield import FAST, FIELD

from sitl import real

ROOT = Path(__file__).resolve().parents[2]
ALL = sorted(f"C{i}" for i in range(1, 10))


def cruise_alt_m(record: Path) -> float:
    """The altitude the vehicle held most of the flight (median of the samples above 3 m)."""
    track = json.loads((record / "flight.geojson").read_text())["features"][0]["geometry"]["coordinates"]
    alts = np.array([c[2] for c in track])
    return float(np.median(alts[alts > 3.0]))


@pytest.mark.parametrize("kind", ["px4", "ardupilot"])
def test_a_fleet_of_two_real_instances_flies_both_shares_at_their_layers(kind: str, tmp_path: Path) -> None:
    if real.available(kind):  # type: ignore[arg-type]
        pytest.skip(real.available(kind))  # type: ignore[arg-type]
    field = tmp_path / "wall.geojson"
    field.write_text(FIELD)
    out = tmp_path / "rec"
    cmd = [sys.executable, "-m", "gcs_planner", "upload", str(field), "--sitl", kind, "--vehicles", "2"]
    res = subprocess.run(
        [*cmd, "--no-live", "-o", str(out), *FAST],
        cwd=ROOT, capture_output=True, text=True, timeout=900, env=dict(os.environ),
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
    got, urls = [], set()
    for k in (1, 2):
        rec = out / f"vehicle-{k}"
        up = json.loads((rec / "upload.json").read_text())
        flight = json.loads((rec / "flight.json").read_text())
        assert up["autopilot"] == kind and up["verification"]["state"] == "verified"
        assert up["verification"]["mismatches"] == []
        assert flight["completed"] and flight["landed"] and flight["disarmed"]
        assert flight["obstacles_entered"] == [] and not flight["left_boundary"]
        got += [c["name"] for c in flight["checkpoints"] if c["reached"]]
        urls.add(up["connection_url"])
        layer = up["plan_summary"]["altitude_m"]
        assert abs(cruise_alt_m(rec) - layer) < 1.5, (k, cruise_alt_m(rec), layer)
        assert (rec / "sitl.log").stat().st_size > 0  # each instance its own log
    assert sorted(got) == ALL  # each checkpoint once, over the two vehicles
    assert len(urls) == 2  # two instances, two links
    assert f"[vehicle 2] sitl: real {kind} SITL instance" in res.stdout
    fleet = json.loads((out / "fleet.json").read_text())
    assert fleet["every_checkpoint_once"] and fleet["deconfliction"]["ok"]
    slots = fleet["deconfliction"]["takeoff_at_s"]
    assert slots[0] < slots[1]
