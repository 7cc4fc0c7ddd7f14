"""Connect to a vehicle, learn its autopilot, set telemetry rates and wait until it is ready.

Why so much setup: ArduPilot sends nothing but HEARTBEAT until asked, and MAVSDK 4.1 does not ask
for SYS_STATUS (its `set_rate_health` is UNSUPPORTED), so without the explicit
SET_MESSAGE_INTERVAL requests below health, mission progress and battery never arrive.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections import deque
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any

from gcs_planner.errors import VehicleError
from gcs_planner.mission.items import Dialect
from gcs_planner.plan.flight_time import PARAMS, VehicleLimits

MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_DO_SET_MODE = 176
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_NAMES = {
    0: "ACCEPTED",
    1: "TEMPORARILY_REJECTED",
    2: "DENIED",
    3: "UNSUPPORTED",
    4: "FAILED",
    5: "IN_PROGRESS",
    6: "CANCELLED",
}

# message id -> Hz. Autopilots count these per vehicle second (the SITLs per simulated second,
# measured: at a 10x speed-up 2 Hz arrive 20 times a wall second). GLOBAL_POSITION_INT: the flight
# report judges "checkpoint reached" from the track, 10 Hz is 0.5 m apart at 5 m/s.
TRACK_HZ = 10.0
ARDUPILOT_STREAMS: dict[int, float] = {
    1: 2.0,  # SYS_STATUS: health / pre-arm / battery voltage
    24: 2.0,  # GPS_RAW_INT: fix type, satellites
    33: TRACK_HZ,  # GLOBAL_POSITION_INT: the track
    42: 2.0,  # MISSION_CURRENT: without it no mission progress at all on ArduPilot
    74: 4.0,  # VFR_HUD: ground speed
    193: 2.0,  # EKF_STATUS_REPORT: whether the EKF uses GPS (GUIDED arms only then)
    147: 1.0,  # BATTERY_STATUS
    242: 0.5,  # HOME_POSITION
    245: 2.0,  # EXTENDED_SYS_STATE: landed state
    253: 10.0,  # STATUSTEXT: event message; autopilots that treat it as such answer UNSUPPORTED
}
# PX4 streams the rest by default (GLOBAL_POSITION_INT at 50 Hz: brought down to the track rate);
# it refuses MISSION_CURRENT and EKF_STATUS_REPORT intervals (FAILED), and needs neither asked.
PX4_STREAMS: dict[int, float] = {33: TRACK_HZ}

_mavsdk_log: deque[str] = deque(maxlen=200)


def quiet_mavsdk_logs() -> None:
    """Keep MAVSDK's own console logging off our output; the lines stay in `mavsdk_log_tail()`."""
    from mavsdk.logging import log_subscribe

    def handler(level: Any, message: str, _file: str | None, _line: int) -> bool:
        _mavsdk_log.append(f"{getattr(level, 'name', level)}: {message}")
        return True

    log_subscribe(handler)


def mavsdk_log_tail(n: int = 10) -> list[str]:
    return list(_mavsdk_log)[-n:]


@dataclass
class Heartbeat:
    """The latest HEARTBEAT of the autopilot: the raw mode, which MAVSDK's FlightMode blurs."""

    autopilot: int = 0
    base_mode: int = 0
    custom_mode: int = 0
    system_status: int = 0
    wall: float = 0.0


@dataclass
class Vehicle:
    """A connected autopilot and the MAVSDK plugins this package uses."""

    url: str
    system: Any
    autopilot: Dialect
    autopilot_reported: str  # what the heartbeat said ("px4", "ardupilot", "generic", ...)
    tel: Any
    mission: Any
    action: Any
    direct: Any
    geofence: Any
    param: Any = None
    sysid: int = 1
    heartbeat: Heartbeat = field(default_factory=Heartbeat)
    tasks: list[asyncio.Task[Any]] = field(default_factory=list)

    async def command(self, command: int, *params: float, timeout_s: float = 5.0) -> int:
        """COMMAND_LONG through mavlink_direct; returns the MAV_RESULT (-1: no ACK)."""
        from mavsdk.asyncio.plugins.mavlink_direct import MavlinkMessage

        p = [*params, *([0.0] * (7 - len(params)))]
        fields: dict[str, float] = {
            "target_system": self.sysid, "target_component": 1, "command": command, "confirmation": 0
        }  # fmt: skip
        fields.update({f"param{i + 1}": float(v) for i, v in enumerate(p)})
        msg = MavlinkMessage(
            message_name="COMMAND_LONG",
            system_id=245,
            component_id=190,
            target_system_id=self.sysid,
            target_component_id=1,
            fields_json=json.dumps(fields),
        )
        try:
            ack = await asyncio.wait_for(self.direct.send_command(msg), timeout_s)
        except Exception:  # MavlinkDirectError (no final ACK) or our timeout
            return -1
        try:
            return int(json.loads(ack.fields_json).get("result", -1))
        except (ValueError, TypeError):
            return -1

    async def set_mode_custom(self, base_mode: int, custom_main: float, custom_sub: float = 0.0) -> int:
        return await self.command(MAV_CMD_DO_SET_MODE, base_mode, custom_main, custom_sub)

    def spawn(self, coro: Any) -> asyncio.Task[Any]:
        task = asyncio.ensure_future(coro)
        self.tasks.append(task)
        return task

    async def close(self) -> None:
        for task in self.tasks:
            task.cancel()
        await asyncio.gather(*self.tasks, return_exceptions=True)
        self.tasks.clear()


def _dialect_of(autopilot_type: Any) -> str:
    name = getattr(autopilot_type, "name", str(autopilot_type)).lower()
    return {"px4": "px4", "ardupilot": "ardupilot"}.get(name, name)


@asynccontextmanager
async def connect(
    url: str,
    timeout_s: float = 30.0,
    forced: Dialect | None = None,
    warn: Callable[[str], None] = print,
) -> AsyncIterator[Vehicle]:
    """Open `url`, wait for an autopilot (VehicleError naming the URL on timeout), yield a Vehicle.

    The dialect is the heartbeat's; `forced` only decides when the heartbeat names neither PX4 nor
    ArduPilot, and a disagreeing `forced` value is reported through `warn`.
    """
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkConnectionError
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.geofence import GeofenceAsync
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    quiet_mavsdk_logs()
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as sdk:
        try:
            await sdk.add_any_connection(url)
        except MavsdkConnectionError as exc:
            raise VehicleError(f"cannot open connection {url!r}: {exc}") from None
        system = await sdk.first_autopilot(timeout_s=timeout_s)
        if system is None:
            raise VehicleError(f"no vehicle at {url} (no autopilot heartbeat within {timeout_s:g} s)")
        reported = _dialect_of(await system.autopilot_type())
        if reported in ("px4", "ardupilot"):
            dialect: Dialect = reported  # type: ignore[assignment]
            if forced is not None and forced != reported:
                warn(f"warning: --autopilot {forced} ignored: the vehicle's heartbeat says {reported}")
        elif forced is not None:
            dialect = forced
            warn(f"warning: heartbeat autopilot is {reported!r}; using --autopilot {forced}")
        else:
            raise VehicleError(
                f"vehicle at {url} reports autopilot {reported!r}; "
                "pass --autopilot px4|ardupilot to force one"
            )
        v = Vehicle(
            url=url,
            system=system,
            autopilot=dialect,
            autopilot_reported=reported,
            tel=TelemetryAsync(system),
            mission=MissionRawAsync(system),
            action=ActionAsync(system),
            direct=MavlinkDirectAsync(system),
            geofence=GeofenceAsync(system),
            param=ParamAsync(system),
            sysid=await system.get_system_id(),
        )
        v.spawn(_watch_heartbeat(v))
        try:
            yield v
        finally:
            await v.close()


async def _watch_heartbeat(v: Vehicle) -> None:
    async for msg in v.direct.subscribe_message("HEARTBEAT"):
        if msg.system_id != v.sysid or msg.component_id != 1:
            continue
        f = json.loads(msg.fields_json)
        v.heartbeat = Heartbeat(
            f.get("autopilot", 0),
            f.get("base_mode", 0),
            f.get("custom_mode", 0),
            f.get("system_status", 0),
            time.monotonic(),
        )


async def setup_rates(v: Vehicle) -> list[str]:
    """Request the streams this tool needs; returns the ones the vehicle refused (for a warning)."""
    streams = ARDUPILOT_STREAMS if v.autopilot == "ardupilot" else PX4_STREAMS
    refused = []
    for msg_id, hz in streams.items():
        res = await v.command(MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, timeout_s=3.0)
        if res != MAV_RESULT_ACCEPTED and msg_id != 253:
            refused.append(f"message {msg_id}: {MAV_RESULT_NAMES.get(res, 'no ACK')}")
    return refused


@dataclass(frozen=True)
class Readiness:
    gps_fix: bool
    satellites: int
    home: bool
    global_position: bool
    home_lat: float = math.nan
    home_lon: float = math.nan
    home_amsl_m: float = math.nan

    def missing(self) -> list[str]:
        out = []
        if not self.gps_fix:
            out.append(f"GPS 3D fix ({self.satellites} satellites)")
        if not self.global_position:
            out.append("global position estimate")
        if not self.home:
            out.append("home position")
        return out


async def readiness(v: Vehicle, latest: dict[str, Any]) -> Readiness:
    """One snapshot of what upload needs: GPS fix, position estimate, home (`latest`: the newest GPS
    info and home position the open subscriptions have seen)."""
    h = await v.tel.health()
    gps = latest.get("gps")
    home = latest.get("home") if h.is_home_position_ok else None
    fix = gps is not None and int(getattr(gps.fix_type, "value", gps.fix_type)) >= 3
    sats = gps.num_satellites if gps is not None else 0
    return Readiness(
        gps_fix=fix,
        satellites=sats,
        home=home is not None and math.isfinite(home.latitude_deg),
        global_position=bool(h.is_global_position_ok),
        home_lat=home.latitude_deg if home is not None else math.nan,
        home_lon=home.longitude_deg if home is not None else math.nan,
        home_amsl_m=home.absolute_altitude_m if home is not None else math.nan,
    )


async def wait_ready(v: Vehicle, timeout_s: float, report: Callable[[str], None]) -> Readiness:
    """Wait for GPS fix, position and home; say what is missing every few seconds; VehicleError on timeout.

    The GPS and home subscriptions stay open for the whole wait: HOME_POSITION comes at 0.5 Hz or
    less (and only on change on some PX4 setups), so a short look per poll could miss it every time
    on a lossy link.
    """
    latest: dict[str, Any] = {}

    async def follow(name: str, gen: AsyncIterator[Any]) -> None:
        async for value in gen:
            latest[name] = value

    tasks = [
        asyncio.create_task(follow("gps", v.tel.subscribe_gps_info())),
        asyncio.create_task(follow("home", v.tel.subscribe_home())),
    ]
    deadline = time.monotonic() + timeout_s
    last_said = ""
    last_t = 0.0
    try:
        while True:
            r = await readiness(v, latest)
            missing = r.missing()
            if not missing:
                return r
            said = ", ".join(missing)
            now = time.monotonic()
            if now >= deadline:
                raise VehicleError(f"vehicle at {v.url} not ready after {timeout_s:g} s: waiting for {said}")
            if said != last_said or now - last_t > 5:
                report(f"waiting for {said}")
                last_said, last_t = said, now
            await asyncio.sleep(0.3)
    finally:
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)


async def read_limits(v: Vehicle, timeout_s: float = 5.0) -> VehicleLimits:
    """The vehicle's own values of the flight-time model's parameters; a parameter it does not
    answer keeps the documented default (VehicleLimits says which source each run used)."""
    got: dict[str, float] = {}
    for name in PARAMS[v.autopilot]:
        for getter in (v.param.get_param_float, v.param.get_param_int):
            try:
                value = await asyncio.wait_for(getter(name), timeout_s)
            except Exception:
                continue
            if isinstance(value, int | float) and math.isfinite(float(value)):
                got[name] = float(value)
                break
    source = (
        "vehicle"
        if len(got) == len(PARAMS[v.autopilot])
        else (f"vehicle ({len(got)} of {len(PARAMS[v.autopilot])}, rest defaults)" if got else "defaults")
    )
    return VehicleLimits(v.autopilot, got, source)
