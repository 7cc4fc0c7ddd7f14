"""A command's outputs are written as one set: all new or none, whatever fails or arrives when."""

from __future__ import annotations

import errno
import os
import signal
import stat
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs_planner.errors import OutputError
from gcs_planner.mission import files
from gcs_planner.mission.files import check_target, write_atomic, write_set

NAMES = ("route.geojson", "summary.json", "mission.plan", "route.png")


def listing(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in d.iterdir()} if d.exists() else {}


class Boom(Exception):
    pass


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


@given(
    old=st.dictionaries(st.sampled_from(NAMES), st.binary(max_size=50), max_size=4),
    new=st.dictionaries(st.sampled_from(NAMES), st.binary(max_size=2000), min_size=1, max_size=4),
    stage=st.sampled_from(["write", "rename", "none"]),
    at=st.integers(0, 8),
)
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_the_set_is_all_new_or_all_old(tmp_path_factory, monkeypatch, old, new, stage, at) -> None:
    """Any write (a full disk: from then on) or one rename may fail: the directory then holds
    exactly what it held before, and otherwise exactly the old files updated by the new set."""
    d = tmp_path_factory.mktemp("out")
    for name, data in old.items():
        (d / name).write_bytes(data)
    calls = {"write": 0, "rename": 0}
    real_write, real_replace = files._write_all, os.replace

    def write(fd: int, data: bytes) -> None:
        calls["write"] += 1
        if stage == "write" and calls["write"] > at:
            raise OSError(errno.ENOSPC, "No space left on device")
        real_write(fd, data)

    def replace(src, dst) -> None:
        calls["rename"] += 1
        if stage == "rename" and calls["rename"] == at + 1:  # one rename fails (a busy target)
            raise OSError(errno.EBUSY, "Device or resource busy")
        real_replace(src, dst)

    monkeypatch.setattr(files, "_write_all", write)
    monkeypatch.setattr(files.os, "replace", replace)
    try:
        write_set(d, new)
    except OutputError as exc:
        assert "nothing was written" in str(exc)
        assert listing(d) == old
    else:
        assert listing(d) == old | new
    monkeypatch.undo()


def test_a_missing_directory_is_created_and_removed_again_on_failure(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "a" / "b"

    def full(_fd: int, _data: bytes) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files, "_write_all", full)
    with pytest.raises(OutputError, match=r"cannot write .*route.png: No space left on device; nothing"):
        write_set(target, {"route.png": b"x"})
    assert not (tmp_path / "a").exists()
    monkeypatch.undo()
    write_set(target, {"route.png": b"x"})
    assert listing(target) == {"route.png": b"x"}


def test_new_files_get_the_umask_mode_and_replaced_ones_too(tmp_path: Path, umask_022) -> None:
    write_set(tmp_path, {"a.json": "{}", "b.png": b"\x89PNG"})
    os.umask(0o027)
    write_atomic(tmp_path / "c.plan", "x")
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in tmp_path.iterdir()}
    assert modes == {"a.json": 0o644, "b.png": 0o644, "c.plan": 0o640}


@pytest.mark.parametrize("kind", ["fifo", "directory", "symlink", "device"])
def test_only_regular_files_are_replaced(tmp_path: Path, kind: str) -> None:
    target = tmp_path / "field.png"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "directory":
        target.mkdir()
    elif kind == "symlink":
        (tmp_path / "real.png").write_bytes(b"old")
        target.symlink_to(tmp_path / "real.png")
    else:  # a null device of our own: never the machine's /dev/null, in case the check is broken
        if os.geteuid() != 0:
            pytest.skip("making a device node needs root")
        os.mknod(target, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    before = os.lstat(target)
    with pytest.raises(OutputError) as err:
        write_atomic(target, b"png")
    assert str(target) in str(err.value) and "not a regular file" in str(err.value)
    after = os.lstat(target)
    assert (before.st_mode, before.st_ino, before.st_rdev) == (after.st_mode, after.st_ino, after.st_rdev)
    if kind == "symlink":
        assert (tmp_path / "real.png").read_bytes() == b"old"
    with pytest.raises(OutputError):
        check_target(target)


def _raise_boom(_signum: int, _frame: object) -> None:
    raise Boom


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("when", ["write", "rename"])
def test_a_signal_while_writing_cancels_the_set_and_while_committing_waits_for_it(
    tmp_path: Path, monkeypatch, sig: int, when: str
) -> None:
    """Before the renames: nothing is replaced and the signal then acts; during them: the set is
    finished first. Either way the signal is not lost and no temporary file is left."""
    old = {name: b"old" for name in NAMES}
    for name, data in old.items():
        (tmp_path / name).write_bytes(data)
    new = {name: b"new " + name.encode() for name in NAMES}
    calls = {"write": 0, "rename": 0}
    real_write, real_replace = files._write_all, os.replace

    def write(fd: int, data: bytes) -> None:
        calls["write"] += 1
        if when == "write" and calls["write"] == 2:
            os.kill(os.getpid(), sig)
        real_write(fd, data)

    def replace(src, dst) -> None:
        calls["rename"] += 1
        if when == "rename" and calls["rename"] == 3:
            os.kill(os.getpid(), sig)
        real_replace(src, dst)

    monkeypatch.setattr(files, "_write_all", write)
    monkeypatch.setattr(files.os, "replace", replace)
    previous = signal.signal(sig, _raise_boom)
    try:
        with pytest.raises(Boom):
            write_set(tmp_path, new)
    finally:
        signal.signal(sig, previous)
    assert listing(tmp_path) == (old if when == "write" else new)
    assert signal.getsignal(sig) is previous


def test_renames_that_keep_failing_are_reported_as_an_incomplete_set(tmp_path: Path, monkeypatch) -> None:
    """When even putting the old files back fails, the error says so instead of "nothing"."""
    for name in NAMES:
        (tmp_path / name).write_bytes(b"old")
    calls = {"n": 0}
    real_replace = os.replace

    def replace(src, dst) -> None:
        calls["n"] += 1
        if calls["n"] > 3:
            raise OSError(errno.EIO, "Input/output error")
        real_replace(src, dst)

    monkeypatch.setattr(files.os, "replace", replace)
    with pytest.raises(OutputError, match=r"the set there is incomplete: could not restore summary.json"):
        write_set(tmp_path, {name: b"new" for name in NAMES})
