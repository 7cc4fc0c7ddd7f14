"""Thin launchers for a real PX4 or ArduPilot SITL binary the user already has (never built here).

Env vars: PX4_SITL_BIN (the `px4` binary of a built PX4 tree, e.g. build/px4_sitl_default/bin/px4),
ARDUPILOT_SITL_BIN (`arducopter`), ARDUPILOT_PARM (ArduPilot's copter defaults file, e.g.
Tools/autotest/default_params/copter.parm). Each run happens in a scratch temp directory because
both write state (eeprom.bin, logs, parameters) into their working directory.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path


class RealSitlError(RuntimeError):
    """The binary or its configuration is missing; the message says which env var to set."""


@dataclass
class RealSitl:
    """A running SITL process; `url` is what MAVSDK's add_any_connection() needs."""

    process: subprocess.Popen[bytes]
    url: str
    workdir: Path
    log_path: Path
    _keep: bool = field(default=False, repr=False)

    def stop(self, timeout: float = 10.0) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=timeout)
        if not self._keep:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> RealSitl:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _binary(env: str) -> Path:
    value = os.environ.get(env)
    if not value:
        raise RealSitlError(f"{env} is not set; point it at an existing SITL binary (nothing is built here)")
    path = Path(value).expanduser()
    if not path.is_file():
        raise RealSitlError(f"{env}={value} does not exist or is not a file")
    if not os.access(path, os.X_OK):
        raise RealSitlError(f"{env}={value} is not executable")
    return path


def _spawn(cmd: list[str], env: dict[str, str], workdir: Path, url: str, keep: bool) -> RealSitl:
    log_path = workdir / "sitl.log"
    with log_path.open("wb") as log:
        proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=log, stderr=subprocess.STDOUT)
    return RealSitl(proc, url, workdir, log_path, keep)


def start_ardupilot(
    home: tuple[float, float, float],
    heading_deg: float = 0.0,
    speedup: float = 1.0,
    instance: int = 0,
    keep_workdir: bool = False,
) -> RealSitl:
    """arducopter --model + on TCP 5760 + 10*instance.

    The ArduPilot simulation does not start until a client connects to that port, so connect
    MAVSDK (tcpout://127.0.0.1:5760) right after calling this. `-w` wipes the eeprom so every run
    starts from the defaults file.
    """
    binary = _binary("ARDUPILOT_SITL_BIN")
    parm = os.environ.get("ARDUPILOT_PARM")
    if not parm:
        raise RealSitlError("ARDUPILOT_PARM is not set; point it at ArduPilot's copter.parm defaults file")
    if not Path(parm).is_file():
        raise RealSitlError(f"ARDUPILOT_PARM={parm} does not exist")
    workdir = Path(tempfile.mkdtemp(prefix="ardupilot-sitl-"))
    lat, lon, alt = home
    cmd = [
        str(binary), "--model", "+", "--speedup", f"{speedup:g}",
        "--defaults", str(Path(parm).resolve()), f"-I{instance}",
        "--home", f"{lat},{lon},{alt},{heading_deg:g}", "-w",
    ]  # fmt: skip
    url = f"tcpout://127.0.0.1:{5760 + 10 * instance}"
    return _spawn(cmd, dict(os.environ), workdir, url, keep_workdir)


def start_px4(
    home: tuple[float, float, float],
    speedup: float = 1.0,
    autostart: int = 10040,
    keep_workdir: bool = False,
) -> RealSitl:
    """Run a built PX4 `px4` binary with the built-in SIH simulator (no Gazebo needed).

    PX4 reads its home from PX4_HOME_LAT/LON/ALT and the speed from PX4_SIM_SPEED_FACTOR;
    airframe 10040 is the SIH quadrotor (PX4 >= 1.14). The ROMFS is expected in the binary's
    build tree (build/<target>/etc); `-d` runs without the interactive shell. MAVLink for the
    offboard API goes to UDP 14540, so MAVSDK connects with udpin://0.0.0.0:14540.
    Not exercised in this repo's CI (no PX4 binary here): treat it as a documented starting point.
    """
    binary = _binary("PX4_SITL_BIN")
    etc = binary.parent.parent / "etc"
    if not etc.is_dir():
        raise RealSitlError(f"no ROMFS at {etc}; PX4_SITL_BIN must be build/<target>/bin/px4 of a built tree")
    workdir = Path(tempfile.mkdtemp(prefix="px4-sitl-"))
    lat, lon, alt = home
    env = dict(os.environ)
    env.update(
        PX4_HOME_LAT=str(lat),
        PX4_HOME_LON=str(lon),
        PX4_HOME_ALT=str(alt),
        PX4_SIM_SPEED_FACTOR=f"{speedup:g}",
        PX4_SYS_AUTOSTART=str(autostart),
        PX4_SIMULATOR="sihsim",
        PX4_SIM_MODEL="quadx",
        HEADLESS="1",
    )
    cmd = [str(binary), "-d", str(etc), "-w", str(workdir)]
    return _spawn(cmd, env, workdir, "udpin://0.0.0.0:14540", keep_workdir)
