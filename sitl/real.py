"""Real PX4 (SIH) and ArduCopter SITL processes: the judges of everything the tool sends a vehicle.

Nothing is built or fetched here. The builds are found through environment variables:
- PX4_SITL_DIR: a directory with `bin/px4` and `etc/` (the ROMFS), e.g. `../shared/sitl/px4`;
- ARDUPILOT_SITL_BIN: the `arducopter` binary; ARDUPILOT_PARM: its defaults file (default: the
  `copter.parm` beside the binary).

Each run gets a fresh temporary working directory (both stacks write parameters, logs and their
EEPROM/dataman image there), its own instance number (so its own ports), and its own process
group, which `stop` ends by PID (SIGTERM, then SIGKILL), also when the caller fails.

PX4's start-up scripts call `px4-<module>` commands; a copy of the build whose links were lost
(files of a few bytes instead of symbolic links) gets them rebuilt in a temporary bin directory.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Literal

Kind = Literal["px4", "ardupilot"]
MAX_INSTANCES = 8
PX4_READY = "Ready for takeoff!"
# A SITL keeps its sensors and estimator on the wall clock (PX4 SIH at 4x). In loaded CI runs on 2
# cores PX4 timed out its own baro and compass (once in flight: it failsafed and landed at item 0),
# so it runs ahead of the work beside it where the system allows. Not shown to help: a later run
# at -10 still timed out the compass after the landing.
SITL_NICE = -10


class RealSitlError(RuntimeError):
    """The build or its configuration is missing, or the process did not come up; the message
    names the environment variable or the log line that says why."""


@dataclass
class RealSitl:
    """A running SITL; `url` is what MAVSDK's add_any_connection() takes."""

    kind: Kind
    process: subprocess.Popen[bytes]
    url: str
    workdir: Path
    log_path: Path
    instance: int
    sysid: int
    speedup: float
    _lock: IO[str] | None = field(default=None, repr=False)
    _keep: bool = field(default=False, repr=False)

    def stop(self, timeout_s: float = 10.0) -> None:
        """End the process group by PID: SIGTERM, then SIGKILL; remove the working directory."""
        if self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=timeout_s)
        self._reap_group(timeout_s)
        if self._lock is not None:
            self._lock.close()
            self._lock = None
        if not self._keep:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def _reap_group(self, timeout_s: float) -> None:
        """The leader's exit is not the group's: PX4's module clients (px4-<module>, started by
        its rcS) may outlive it by a moment, or keep running; wait for them, then SIGKILL them."""
        for last in (False, True):
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                try:
                    os.killpg(self.process.pid, 0)
                except ProcessLookupError:
                    return
                time.sleep(0.05)
            if last:
                return  # only zombies left that nobody reaps: nothing more a signal can do
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGKILL)

    def log_tail(self, lines: int = 30) -> str:
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])

    def __enter__(self) -> RealSitl:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def px4_dir() -> Path:
    """The PX4 build named by PX4_SITL_DIR (bin/px4 and etc/ inside)."""
    value = os.environ.get("PX4_SITL_DIR")
    if not value:
        raise RealSitlError(
            "PX4_SITL_DIR is not set: point it at a PX4 SITL build (a directory with bin/px4 and etc/)"
        )
    root = Path(value).expanduser()
    if not (root / "bin" / "px4").is_file() or not os.access(root / "bin" / "px4", os.X_OK):
        raise RealSitlError(f"PX4_SITL_DIR={value}: no executable bin/px4 there")
    if not (root / "etc" / "init.d-posix").is_dir():
        raise RealSitlError(f"PX4_SITL_DIR={value}: no etc/init.d-posix there (the ROMFS)")
    return root


def ardupilot_files() -> tuple[Path, Path]:
    """(binary, defaults file) named by ARDUPILOT_SITL_BIN and ARDUPILOT_PARM."""
    value = os.environ.get("ARDUPILOT_SITL_BIN")
    if not value:
        raise RealSitlError(
            "ARDUPILOT_SITL_BIN is not set: point it at an ArduCopter SITL binary (arducopter)"
        )
    binary = Path(value).expanduser()
    if not binary.is_file() or not os.access(binary, os.X_OK):
        raise RealSitlError(f"ARDUPILOT_SITL_BIN={value}: not an executable file")
    parm_value = os.environ.get("ARDUPILOT_PARM")
    parm = Path(parm_value).expanduser() if parm_value else binary.parent / "copter.parm"
    if not parm.is_file():
        var = "ARDUPILOT_PARM" if parm_value else "ARDUPILOT_PARM (no copter.parm beside the binary)"
        raise RealSitlError(f"{var}: {parm} does not exist; point it at ArduPilot's copter.parm defaults")
    return binary, parm


def available(kind: Kind) -> str | None:
    """None when the build for `kind` can be started, else the one-line reason it cannot."""
    try:
        px4_dir() if kind == "px4" else ardupilot_files()
    except RealSitlError as exc:
        return str(exc)
    return None


def _ports(kind: Kind, instance: int) -> list[tuple[int, int]]:
    """(socket type, port) each instance binds or we bind for it."""
    if kind == "px4":
        n = instance
        udp = [14540 + n, 14580 + n, 18570 + n, 14280 + n, 13030 + n, 19450 + n]
        return [(socket.SOCK_DGRAM, p) for p in udp]
    base = 5760 + 10 * instance
    return [(socket.SOCK_STREAM, p) for p in (base, base + 2, base + 3)]


def _port_free(sock_type: int, port: int) -> bool:
    with socket.socket(socket.AF_INET, sock_type) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _claim_instance(kind: Kind) -> tuple[int, IO[str]]:
    """The lowest instance whose ports are free, held by a lock file so two runs of this tool never
    take the same one (another program could still bind a port meanwhile: `start_*` then fails with
    the SITL's own log line)."""
    for n in range(MAX_INSTANCES):
        lock = open(Path(tempfile.gettempdir()) / f"gcs-planner-sitl-{kind}-{n}.lock", "w")  # noqa: SIM115
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        if all(_port_free(t, p) for t, p in _ports(kind, n)):
            return n, lock
        lock.close()
    raise RealSitlError(
        f"no free {kind} SITL instance: the ports of instances 0-{MAX_INSTANCES - 1} are in use"
    )


def _px4_bin(src: Path, dest: Path) -> Path:
    """A bin directory with `px4`, `px4-alias.sh` and one `px4-<name>` link per alias."""
    dest.mkdir()
    (dest / "px4").symlink_to(src / "px4")
    (dest / "px4-alias.sh").symlink_to(src / "px4-alias.sh")
    for line in (src / "px4-alias.sh").read_text().splitlines():
        m = re.match(r"\s*alias\s+([A-Za-z0-9_]+)=", line)
        if m and not (dest / f"px4-{m.group(1)}").exists():
            (dest / f"px4-{m.group(1)}").symlink_to("px4")
    return dest / "px4"


def _wait_log(proc: subprocess.Popen[bytes], log: Path, marker: str, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        text = log.read_text(errors="replace") if log.exists() else ""
        if marker in text:
            return
        if proc.poll() is not None:
            tail = "\n".join(text.splitlines()[-15:])
            raise RealSitlError(f"{what} exited with status {proc.returncode} before it was ready:\n{tail}")
        if time.monotonic() > deadline:
            tail = "\n".join(text.splitlines()[-15:])
            raise RealSitlError(f"{what} not ready after {timeout_s:g} s:\n{tail}")
        time.sleep(0.1)


def _raise_priority() -> None:
    """Runs in the child before exec, so every thread the SITL starts inherits it."""
    with contextlib.suppress(OSError):  # not permitted (an ordinary user): the default priority
        os.setpriority(os.PRIO_PROCESS, 0, SITL_NICE)


def _spawn(cmd: list[str], cwd: Path, env: dict[str, str], log_path: Path) -> subprocess.Popen[bytes]:
    with log_path.open("wb") as log:
        return subprocess.Popen(
            cmd, cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True, preexec_fn=_raise_priority,
        )  # fmt: skip


def start_px4(
    home: tuple[float, float, float], speedup: float = 4.0, ready_timeout_s: float = 120.0, keep: bool = False
) -> RealSitl:
    """PX4 with its built-in SIH quadrotor (airframe 10040) at `home` (lat, lon, AMSL m).

    Returns once PX4 prints "Ready for takeoff!". MAVLink for the API link goes to UDP 14540 + N
    on 127.0.0.1, so MAVSDK listens with udpin://0.0.0.0:14540+N; the system id is N + 1.
    """
    root = px4_dir()
    instance, lock = _claim_instance("px4")
    workdir = Path(tempfile.mkdtemp(prefix=f"px4-sitl-{instance}-"))
    try:
        binary = _px4_bin(root / "bin", workdir / "bin")
        run = workdir / "run"
        run.mkdir()
        env = dict(os.environ)
        lat, lon, alt = home
        env.update(
            PX4_SIM_MODEL="sihsim_quadx", PX4_SIMULATOR="sihsim", PX4_SYS_AUTOSTART="10040",
            PX4_HOME_LAT=repr(float(lat)), PX4_HOME_LON=repr(float(lon)), PX4_HOME_ALT=repr(float(alt)),
            PX4_SIM_SPEED_FACTOR=f"{speedup:g}",
        )  # fmt: skip
        log_path = workdir / "px4.log"
        proc = _spawn([str(binary), "-d", "-i", str(instance), str(root / "etc")], run, env, log_path)
    except BaseException:
        lock.close()
        shutil.rmtree(workdir, ignore_errors=True)
        raise
    sitl = RealSitl(
        "px4", proc, f"udpin://0.0.0.0:{14540 + instance}", workdir, log_path, instance, instance + 1,
        speedup, lock, keep,
    )  # fmt: skip
    try:
        _wait_log(proc, log_path, PX4_READY, ready_timeout_s, f"PX4 SITL (instance {instance})")
    except BaseException:
        sitl.stop()
        raise
    return sitl


def start_ardupilot(
    home: tuple[float, float, float],
    speedup: float = 10.0,
    heading_deg: float = 0.0,
    extra_params: dict[str, float] | None = None,
    ready_timeout_s: float = 60.0,
    keep: bool = False,
) -> RealSitl:
    """ArduCopter (+ frame) at `home`, EEPROM wiped to the defaults file (+ `extra_params`).

    Returns once it listens on TCP 5760 + 10 N (SERIAL0); its simulation starts only when a client
    connects there (MAVSDK: tcpout://127.0.0.1:5760+10N). The system id is 1.
    """
    binary, parm = ardupilot_files()
    instance, lock = _claim_instance("ardupilot")
    workdir = Path(tempfile.mkdtemp(prefix=f"ardupilot-sitl-{instance}-"))
    try:
        defaults = str(parm.resolve())
        if extra_params:
            extra = workdir / "extra.parm"
            extra.write_text("".join(f"{k} {v:g}\n" for k, v in extra_params.items()))
            defaults += f",{extra}"
        lat, lon, alt = home
        cmd = [
            str(binary), "--model", "+", "--speedup", f"{speedup:g}", "--defaults", defaults,
            f"-I{instance}", "--home", f"{lat!r},{lon!r},{float(alt)!r},{heading_deg:g}", "-w",
        ]  # fmt: skip
        log_path = workdir / "arducopter.log"
        proc = _spawn(cmd, workdir, dict(os.environ), log_path)
    except BaseException:
        lock.close()
        shutil.rmtree(workdir, ignore_errors=True)
        raise
    port = 5760 + 10 * instance
    sitl = RealSitl(
        "ardupilot", proc, f"tcpout://127.0.0.1:{port}", workdir, log_path, instance, 1, speedup, lock, keep
    )
    try:
        _wait_log(
            proc,
            log_path,
            "Waiting for connection",
            ready_timeout_s,
            f"ArduCopter SITL (instance {instance})",
        )
    except BaseException:
        sitl.stop()
        raise
    return sitl


def start(kind: Kind, home: tuple[float, float, float], speedup: float | None = None) -> RealSitl:
    """The SITL of `kind` at `home`, at its default speed-up (PX4 4, ArduCopter 10) unless given."""
    if kind == "px4":
        return start_px4(home, speedup if speedup is not None else 4.0)
    return start_ardupilot(home, speedup if speedup is not None else 10.0)
