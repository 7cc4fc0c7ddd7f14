"""The CLI starts, prints one ready line, talks MAVLink and exits cleanly on SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

from ports import LineReader, claim_udp_port
from sitl_testkit import Gcs

from sitl.__main__ import build_parser, config_from_args

ROOT = Path(__file__).resolve().parents[2]


def test_cli_parses_all_options():
    ns = build_parser().parse_args(
        [
            "--home",
            "47.1,8.2,400",
            "--autopilot",
            "ardupilot",
            "--speedup",
            "10",
            "--udp-target",
            "127.0.0.1:14550",
            "--loss-pct",
            "5",
            "--latency-ms",
            "30",
            "--drop-at-s",
            "3",
            "--drop-for-s",
            "2",
            "--reject-upload",
            "--corrupt-download",
            "--wind",
            "3,-1",
            "--gps-noise-m",
            "1.5",
            "--seed",
            "9",
            "--prearm-s",
            "2",
            "--duration-s",
            "60",
            "--reject-result",
            "NO_SPACE",
        ]
    )
    c = config_from_args(ns)
    assert c.home == (47.1, 8.2, 400.0) and c.autopilot == "ardupilot" and c.speedup == 10
    assert c.reject_upload == -1 and c.reject_result == 4 and c.corrupt_download
    assert c.wind == (3.0, -1.0) and c.drop_at_s == 3 and c.udp_target == ("127.0.0.1", 14550)
    assert build_parser().parse_args(["--reject-upload", "2"]).reject_upload == 2


def test_cli_ready_line_heartbeat_and_sigterm():
    port = claim_udp_port()
    gcs = Gcs(f"udpin:127.0.0.1:{port}")
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--home", "47.397742,8.545594,488",
         "--udp-target", f"127.0.0.1:{port}", "--duration-s", "30"],
        cwd=ROOT, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        line = LineReader(proc.stdout).line(timeout_s=30.0)
        assert line.startswith("sitl ready: px4") and f"udpin://0.0.0.0:{port}" in line
        hb = gcs.recv("HEARTBEAT", 5.0)
        assert hb is not None and hb.get_srcSystem() == 1
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=5) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        gcs.close()
