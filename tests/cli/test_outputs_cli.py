"""What `-o` may name, and what a command leaves there when the disk fills up or it is stopped:
one clear line and exit 2 for a bad `-o`; the whole output set or none of it, never a temporary."""

from __future__ import annotations

import os
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIG5 = str(ROOT / "missions" / "fig5_nine.geojson")
SET = {"route.geojson", "summary.json", "mission.plan", "route.png", "map.html"}
FAST = ("--time-limit-s", "2")


def gcs(*args: str, preexec=None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        preexec_fn=preexec,
    )


def one_error(res: subprocess.CompletedProcess[str], *expected: str) -> str:
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: -o: "), lines
    for text in expected:
        assert text in lines[0], lines[0]
    return lines[0]


def names(d: Path) -> set[str]:
    return {p.name for p in d.iterdir()} if d.exists() else set()


def test_o_naming_a_file_or_a_path_under_a_file(tmp_path: Path) -> None:
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    one_error(gcs("plan", FIG5, "-o", str(f), *FAST), f"{f} is not a directory")
    one_error(gcs("plan", FIG5, "-o", str(f / "sub"), *FAST), f"({f} is not a directory)")
    one_error(gcs("pareto", FIG5, "-o", str(f), "--r-steps", "1"), "is not a directory")
    one_error(gcs("export", FIG5, "-o", str(f / "m.plan"), *FAST), "is not a directory")
    assert f.read_text() == "keep me"


def test_o_naming_a_fifo_or_a_device_is_refused_and_left_alone(tmp_path: Path) -> None:
    fifo = tmp_path / "field.png"
    os.mkfifo(fifo)
    one_error(gcs("show", FIG5, "-o", str(fifo)), f"{fifo} is a FIFO, not a regular file")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    if os.geteuid() == 0:  # as root, `show -o /dev/null` replaced the node: try on a null device of our own
        null = tmp_path / "null"
        os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        one_error(gcs("show", FIG5, "-o", str(null)), f"{null} is a device")
        after = os.lstat(null)
        assert stat.S_ISCHR(after.st_mode) and after.st_rdev == os.makedev(1, 3)


def _limit_file_size(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        os.umask(0o027)

    return apply


def test_a_full_disk_leaves_nothing_and_keeps_the_previous_set(tmp_path: Path) -> None:
    """RLIMIT_FSIZE makes the ~60 kB route.png fail like a full disk would (EFBIG for ENOSPC)."""
    out = tmp_path / "new" / "out"
    full = gcs("plan", FIG5, "-o", str(out), *FAST, preexec=_limit_file_size(20_000))
    one_error(full, "cannot write", "route.png", "nothing was written")
    assert not (tmp_path / "new").exists()  # the directories it made are gone again
    good = tmp_path / "good"
    assert gcs("plan", FIG5, "-o", str(good), *FAST, preexec=_limit_file_size(10**9)).returncode == 0
    before = {p.name: p.read_bytes() for p in good.iterdir()}
    assert set(before) == SET
    assert {stat.S_IMODE(p.stat().st_mode) for p in good.iterdir()} == {0o640}  # umask 027, not 0600
    again = gcs("plan", FIG5, "-o", str(good), "--seed", "7", *FAST, preexec=_limit_file_size(20_000))
    one_error(again, "nothing was written")
    assert {p.name: p.read_bytes() for p in good.iterdir()} == before


def _catches_sigterm(pid: int) -> bool:
    """The process has its SIGTERM handler installed (Linux: SigCgt in /proc/PID/status)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next((line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:")), "0")
    return bool(int(caught, 16) >> (signal.SIGTERM - 1) & 1)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc to see the handler")
@pytest.mark.parametrize("delay_s", [0.0, 1.0, 3.0])
def test_sigterm_at_any_time_leaves_the_whole_set_or_nothing(tmp_path: Path, delay_s: float) -> None:
    """SIGTERM is handled like Ctrl-C: exit 143 with one line; whenever it lands, the directory
    holds the complete set (it finished first) or nothing, and no temporary file. (Sent once the
    handler is in place: before that, during interpreter start-up, nothing has been written.)"""
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "gcs_planner", "plan", FIG5, "-o", str(out), *FAST],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not _catches_sigterm(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(delay_s)
    proc.send_signal(signal.SIGTERM)
    _stdout, stderr = proc.communicate(timeout=300)
    assert "Traceback" not in stderr
    # -15: the signal came while the interpreter was finalising after the command had finished
    # (Python restores the default handlers then); the whole set must be there
    assert proc.returncode in (0, 143, -signal.SIGTERM), (proc.returncode, stderr[-1500:])
    if proc.returncode == 143:
        assert stderr.strip().splitlines()[-1] == "error: terminated (SIGTERM)"
    assert names(out) == SET if proc.returncode != 143 else names(out) in (set(), SET), names(out)


def test_a_name_of_the_set_taken_by_a_directory_is_refused_before_planning(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "route.png").mkdir(parents=True)
    one_error(gcs("plan", str(tmp_path / "missing.geojson"), "-o", str(out)), "route.png is a directory")
    assert names(out) == {"route.png"}
