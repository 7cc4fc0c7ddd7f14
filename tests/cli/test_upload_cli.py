"""`gcs-plan upload` / `gcs-plan sitl` end to end as subprocesses: exit codes, one error line, Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mapkit import page_data
from ports import LineReader, claim_udp_port

ROOT = Path(__file__).resolve().parents[2]
FIG5 = str(ROOT / "missions" / "fig5_nine.geojson")


def gcs(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_upload_sitl_flies_and_reports(tmp_path):
    out = tmp_path / "rec"
    r = gcs("upload", FIG5, "--sitl", "--no-live", "-o", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "flight completed: landed yes, disarmed yes" in r.stdout
    assert "checkpoints reached (track within acceptance radius): 8/8" in r.stdout
    assert "Traceback" not in r.stderr
    record = ("mission.plan", "upload.json", "flight.json", "flight.geojson", "sitl-events.log", "map.html")
    for name in record:
        assert (out / name).is_file(), name
    page = page_data((out / "map.html").read_text())  # rewritten after the flight, with the track
    track = json.loads((out / "flight.geojson").read_text())["features"][0]["geometry"]["coordinates"]
    assert page["kind"] == "flight" and len(page["flight"]["tracks"][0]["latlon"]) == len(track)
    assert [v["status"] for v in page["flight"]["visits"]] == ["reached"] * 8


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory) -> Path:
    """fig5_nine planned once by `gcs-plan plan` (mission.plan for the .plan upload tests)."""
    out = tmp_path_factory.mktemp("fig5")
    assert gcs("plan", FIG5, "-o", str(out)).returncode == 0
    return out


def test_upload_plan_file_without_start(tmp_path, plan_dir):
    """The fly-an-edited-plan case: a .plan goes up as it is and is verified."""
    port = _free()
    sim = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl",
            "--home",
            "2.8167,101.5012,12",
            "--udp-target",
            f"127.0.0.1:{port}",
            "--speedup",
            "10",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert "sitl ready" in LineReader(sim.stdout).line(30)  # type: ignore[arg-type]
        r = gcs(
            "upload",
            str(plan_dir / "mission.plan"),
            "--connect",
            f"udpin://127.0.0.1:{port}",
            "-o",
            str(tmp_path / "rec"),
            "--no-live",
        )
    finally:
        sim.send_signal(signal.SIGINT)
        sim.wait(10)
    assert r.returncode == 0, r.stderr
    assert "verified: the vehicle holds exactly the 11 mission items" in r.stdout
    assert json.loads((tmp_path / "rec/upload.json").read_text())["verification"]["ok"] is True


def _free() -> int:
    return claim_udp_port()


@pytest.mark.parametrize("url", ["udpin://127.0.0.1:{port}", "nonsense://what"])
def test_no_vehicle_one_error_line_exit_4(tmp_path, plan_dir, url):
    r = gcs(
        "upload",
        str(plan_dir / "mission.plan"),
        "--connect",
        url.format(port=_free()),
        "--connect-timeout-s",
        "1",
        "-o",
        str(tmp_path / "rec"),
    )
    assert r.returncode == 4, (r.stdout, r.stderr)
    errors = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(errors) == 1 and errors[0].startswith("error: "), r.stderr
    assert "Traceback" not in r.stderr + r.stdout


def test_ctrl_c_commands_rtl_and_confirms_it(tmp_path):
    out = tmp_path / "rec"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gcs_planner",
            "upload",
            FIG5,
            "--sitl",
            "--no-live",
            "--speedup",
            "5",
            "-o",
            str(out),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 90
        seen = []
        lines = LineReader(p.stdout)  # type: ignore[arg-type]
        while time.monotonic() < deadline:
            line = lines.line(max(0.1, deadline - time.monotonic()))
            seen.append(line)
            if "Takeoff complete" in line or "item 3/" in line:
                break
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        p.wait(timeout=90)
        rest = []
        while (line := lines.line(10)) != "":
            rest.append(line)
        stdout, stderr = "".join(rest), p.stderr.read()  # type: ignore[union-attr]
    finally:
        if p.poll() is None:
            p.kill()
    text = "".join(seen) + stdout
    assert p.returncode == 130, (text[-3000:], stderr[-2000:])
    assert "RTL commanded and confirmed" in text and "landed and disarmed" in text
    rep = json.loads((out / "flight.json").read_text())
    assert rep["aborted"] == "rtl" and rep["abort_confirmed"] and rep["landed"] and rep["disarmed"]
    assert not rep["completed"]
    events = (out / "sitl-events.log").read_text()
    assert "mode AUTO.RTL" in events  # the bundled default is PX4: its mode names (FACTS.md section 4)
    assert "Traceback" not in stderr
