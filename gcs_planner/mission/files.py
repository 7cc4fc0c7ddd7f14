"""Writing outputs: one file, or a command's whole set of files, all new or none.

A command's outputs belong together (route.geojson, summary.json, mission.plan and route.png
describe one plan), so they are written as a set: every file goes to a hidden temporary beside
its target first (a full disk fails here, and the temporaries are removed), then all are renamed
into place. SIGINT and SIGTERM are held off while the set is committed: a signal that arrives
before the renames cancels the set, one that arrives during them waits until the set is whole.
A failed rename puts the old files back. Only regular files are replaced (never a device node, a
FIFO, a directory or a symlink: each is refused by name), and new files get the usual mode
(0666 less the umask), not mkstemp's 0600.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import stat
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path

from gcs_planner.errors import OutputError

_SIGNALS = tuple(s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None)) if s)


def check_target(path: Path, flag: str = "-o") -> None:
    """Refuse a target that exists and is not a regular file (a FIFO, device, directory, symlink)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(f"{flag}: cannot use {path}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = _kind(st.st_mode)
        raise OutputError(f"{flag}: {path} is {kind}, not a regular file; nothing was written")


def check_directory(directory: Path, flag: str = "-o") -> None:
    """The output directory: an existing directory, or one that can be created (checked before work)."""
    probe = Path(directory)
    while True:
        try:
            st = os.stat(probe)
        except (FileNotFoundError, NotADirectoryError):  # look further up for what stands in the way
            if probe.parent == probe:
                raise OutputError(f"{flag}: {directory}: no such directory") from None
            probe = probe.parent
            continue
        except OSError as exc:
            raise OutputError(f"{flag}: cannot use {directory}: {exc.strerror}") from None
        if not stat.S_ISDIR(st.st_mode):
            what = "" if probe == Path(directory) else f" ({probe} is not a directory)"
            raise OutputError(f"{flag}: {directory} is not a directory{what}")
        if not os.access(probe, os.W_OK | os.X_OK):
            raise OutputError(f"{flag}: {probe} is not writable")
        return


def check_set(directory: Path, names: tuple[str, ...] | list[str], flag: str = "-o") -> None:
    """Before any work: the directory is usable and none of the set's names is taken by a
    non-regular file."""
    check_directory(directory, flag)
    for name in names:
        check_target(Path(directory) / name, flag)


def write_atomic(path: Path, data: str | bytes, flag: str = "-o") -> None:
    """Replace one regular file with `data` (text: UTF-8, "\\n" newlines) or leave it untouched."""
    path = Path(path)
    write_set(path.parent, {path.name: data}, flag=flag)


def write_set(directory: Path, files: Mapping[str, str | bytes], flag: str = "-o") -> None:
    """Write `files` (name -> content) into `directory` as one set: all replaced, or none touched.

    The directory is created when missing (and removed again if the set fails)."""
    directory = Path(directory)
    blobs = {name: (d.encode("utf-8") if isinstance(d, str) else bytes(d)) for name, d in files.items()}
    for name in blobs:
        check_target(directory / name, flag)
    with _held_signals() as pending:
        created = _make_directory(directory, flag)
        temps: dict[str, Path] = {}
        try:
            for name, data in blobs.items():
                temps[name] = _write_temp(directory, name, data, flag)
            if not pending:  # else: asked to stop before anything was replaced; the signal follows
                _commit(directory, temps, flag)
                temps.clear()
                created.clear()
                _fsync_directory(directory)
        finally:
            for tmp in temps.values():
                with contextlib.suppress(OSError):
                    tmp.unlink()
            for d in reversed(created):
                with contextlib.suppress(OSError):
                    d.rmdir()


def _make_directory(directory: Path, flag: str) -> list[Path]:
    """mkdir -p, returning the directories it created (outermost first)."""
    missing: list[Path] = []
    probe = directory
    while not probe.exists() and not probe.is_symlink():
        missing.append(probe)
        if probe.parent == probe:
            break
        probe = probe.parent
    created: list[Path] = []
    for d in reversed(missing):
        try:
            d.mkdir()
        except FileExistsError:
            pass
        except OSError as exc:
            for c in reversed(created):
                with contextlib.suppress(OSError):
                    c.rmdir()
            raise OutputError(f"{flag}: cannot create directory {d}: {exc.strerror}") from None
        else:
            created.append(d)
    if not directory.is_dir():
        raise OutputError(f"{flag}: {directory} is not a directory")
    return created


def _write_temp(directory: Path, name: str, data: bytes, flag: str) -> Path:
    tmp = directory / f".{name}.{secrets.token_hex(4)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    except OSError as exc:
        raise OutputError(
            f"{flag}: cannot write {directory / name}: {exc.strerror}; nothing was written"
        ) from None
    try:
        try:
            _write_all(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(
            f"{flag}: cannot write {directory / name}: {exc.strerror}; nothing was written"
        ) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return tmp


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _commit(directory: Path, temps: dict[str, Path], flag: str) -> None:
    """Rename every temporary over its target; on a failure, put the old files back (and say so
    when even that fails: the error then names the files it could not restore)."""
    done: list[tuple[Path, Path | None]] = []  # (target, backup of the old file or None)
    try:
        for name, tmp in temps.items():
            target = directory / name
            backup: Path | None = None
            if os.path.lexists(target):
                check_target(target, flag)  # replaced by something else since the first look
                backup = directory / f".{name}.{secrets.token_hex(4)}.old"
                os.replace(target, backup)
            done.append((target, backup))
            os.replace(tmp, target)
    except OSError as exc:
        stuck = []
        for target, backup in reversed(done):
            try:
                if backup is not None:
                    os.replace(backup, target)
                elif os.path.lexists(target):
                    target.unlink()
            except OSError:
                stuck.append(target.name if backup is None else f"{target.name} (old copy in {backup.name})")
        if stuck:
            raise OutputError(
                f"{flag}: cannot write into {directory}: {exc.strerror}; the set there is incomplete: "
                f"could not restore {', '.join(stuck)}"
            ) from None
        raise OutputError(
            f"{flag}: cannot write into {directory}: {exc.strerror}; nothing was written"
        ) from None
    for _target, backup in done:
        if backup is not None:
            with contextlib.suppress(OSError):
                backup.unlink()


def _fsync_directory(directory: Path) -> None:
    with contextlib.suppress(OSError, AttributeError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def _held_signals() -> Iterator[list[int]]:
    """SIGINT/SIGTERM recorded instead of acted on inside the block, then delivered after it."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return
    pending: list[int] = []
    previous = {s: signal.getsignal(s) for s in _SIGNALS}

    def hold(signum: int, _frame: object) -> None:
        pending.append(signum)

    for s in _SIGNALS:
        signal.signal(s, hold)
    try:
        yield pending
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if pending:
            signal.raise_signal(pending[0])


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"
