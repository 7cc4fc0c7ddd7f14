"""SimVehicle: wires link, mission protocol, params, autopilot and telemetry into one loop.

One thread, one select() loop: no locks are needed because everything that touches vehicle
state runs on that thread. Wall time drives I/O and telemetry rates; sim time (wall * speedup)
drives the flight model and every autopilot timer.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .autopilot import Autopilot, Command, home_mission_item
from .flight_model import FlightModel, Geo, Limits
from .link import Faults, Link, TcpServerTransport, UdpTransport
from .mission_protocol import MissionHooks, MissionItem, MissionProtocol, MissionTiming
from .params import ParamStore
from .personality import ArduPilotMissionHooks, make_personality
from .telemetry import GpsNoise, Telemetry

#: PX4 SITL's default home (Zurich), used when no home is given.
DEFAULT_HOME = (47.397742, 8.545594, 488.0)


@dataclass
class SimConfig:
    """Everything that shapes one simulated vehicle; CLI flags map 1:1 onto these fields."""

    home: tuple[float, float, float] = DEFAULT_HOME  # lat, lon, alt AMSL
    autopilot: str = "px4"
    speedup: float = 1.0
    udp_target: tuple[str, int] = ("127.0.0.1", 14540)
    udp_bind: tuple[str, int] = ("127.0.0.1", 0)
    tcp_server: int | None = None  # when set, serve TCP on this port instead of UDP
    bind_host: str = "127.0.0.1"
    loss_pct: float = 0.0
    latency_ms: float = 0.0
    drop_at_s: float | None = None  # wall seconds after start
    drop_for_s: float = 0.0
    reject_upload: int = 0  # reject this many mission uploads; -1 = all
    reject_result: int = mavlink.MAV_MISSION_DENIED
    corrupt_download: bool = False
    wind: tuple[float, float] = (0.0, 0.0)  # east, north m/s
    gps_noise_m: float = 0.0
    seed: int = 0
    prearm_s: float | None = None  # sim seconds; None = personality default (px4 0, ardupilot 5)
    duration_s: float | None = None  # wall seconds; None = run until stopped
    sysid: int = 1
    compid: int = 1
    mission_timing: MissionTiming = field(default_factory=MissionTiming)
    verbose: bool = False


class SimVehicle:
    """A simulated multicopter; use start()/stop() for a background thread or run() to block."""

    def __init__(self, config: SimConfig) -> None:
        self.config = c = config
        self.personality = make_personality(c.autopilot)
        self.log_lines: list[str] = []
        if c.tcp_server is not None:
            transport: UdpTransport | TcpServerTransport = TcpServerTransport((c.bind_host, c.tcp_server))
        else:
            transport = UdpTransport(c.udp_bind, c.udp_target)
        faults = Faults(c.loss_pct, c.latency_ms, c.drop_at_s, c.drop_for_s, c.seed)
        self.link = Link(transport, faults, c.sysid, c.compid)
        home = Geo(*c.home)
        self.params = ParamStore(self.personality.params, self.personality.param_bytewise, self.link.send)
        hooks: MissionHooks = (
            ArduPilotMissionHooks(self._home_item) if self.personality.home_in_mission else MissionHooks()
        )
        self.missions = MissionProtocol(
            self.link.send,
            hooks,
            c.mission_timing,
            reject_upload=c.reject_upload,
            reject_result=c.reject_result,
            corrupt_download=c.corrupt_download,
            log=self.log,
        )
        self.model = FlightModel(Limits(), c.wind)
        prearm = self.personality.default_prearm_s if c.prearm_s is None else c.prearm_s
        self.autopilot = Autopilot(
            self.personality, home, self.params, self.missions, self.model, self.link.send, prearm, self.log
        )
        hooks.changed = self.autopilot.mission_changed  # type: ignore[method-assign]
        if self.personality.home_in_mission:
            self.missions.clear(mavlink.MAV_MISSION_TYPE_ALL)
        self.telemetry = Telemetry(self.autopilot, self.link.send, GpsNoise(c.gps_noise_m, c.seed), self.log)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.gcs_seen = False

    def _home_item(self) -> MissionItem:
        ap = getattr(self, "autopilot", None)
        return ap.home_item() if ap is not None else home_mission_item(Geo(*self.config.home))

    # -- lifecycle -------------------------------------------------------------------------------

    @property
    def port(self) -> int:
        """Local port: the UDP socket the vehicle sends from, or the TCP server port."""
        return self.link.transport.local_port  # type: ignore[attr-defined]

    def describe(self) -> str:
        return f"{self.personality.name} sysid {self.config.sysid} {self.link.transport.describe()}"

    def start(self) -> SimVehicle:
        self._thread = threading.Thread(target=self.run, name="sitl-vehicle", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5)
        self._thread = None

    def __enter__(self) -> SimVehicle:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def log(self, line: str) -> None:
        stamped = f"[{self.autopilot.t if hasattr(self, 'autopilot') else 0.0:8.2f}] {line}"
        self.log_lines.append(stamped)
        if len(self.log_lines) > 5000:
            del self.log_lines[:1000]
        if self.config.verbose:
            print(stamped, file=sys.stderr, flush=True)

    def run(self) -> None:
        """Blocking main loop; returns when stop() is called or duration_s elapses."""
        c = self.config
        t0 = last = time.monotonic()
        try:
            while not self._stop.is_set():
                msgs = self.link.poll(0.01)
                now = time.monotonic()
                for m in msgs:
                    try:
                        self._dispatch(m, now)
                    except Exception as e:  # a malformed request must never kill the vehicle
                        self.log(f"error handling {m.get_type()}: {e!r}")
                # Cap the step so a starved thread slows sim time instead of teleporting the vehicle.
                self.autopilot.step(min(now - last, 0.1) * c.speedup)
                last = now
                self.missions.tick(now)
                self.params.tick()
                self.telemetry.tick(now)
                if c.duration_s is not None and now - t0 >= c.duration_s:
                    break
        finally:
            self.link.close()

    # -- dispatch --------------------------------------------------------------------------------

    def _for_us(self, m: mavlink.MAVLink_message) -> bool:
        ts = getattr(m, "target_system", 0)
        tc = getattr(m, "target_component", 0)
        return ts in (0, self.config.sysid) and tc in (0, self.config.compid)

    def _dispatch(self, m: mavlink.MAVLink_message, now: float) -> None:
        kind = m.get_type()
        if kind == "HEARTBEAT":
            if not self.gcs_seen:
                self.gcs_seen = True
                self.log(f"GCS heartbeat from {m.get_srcSystem()}/{m.get_srcComponent()}")
            return
        if not self._for_us(m):
            return
        src = (m.get_srcSystem(), m.get_srcComponent())
        if kind in MissionProtocol.HANDLED:
            self.missions.handle(m, now)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(m, src)
        elif kind in ParamStore.HANDLED:
            self.params.handle(m)
        elif kind == "SET_MODE":
            mode = self.personality.mode_from_custom(m.custom_mode)
            res = mavlink.MAV_RESULT_UNSUPPORTED if mode is None else self.autopilot.set_mode(mode)
            if self.personality.name == "ardupilot":
                self.link.send(mavlink.MAVLink_command_ack_message(mavlink.MAVLINK_MSG_ID_SET_MODE, res))
        elif kind == "MISSION_SET_CURRENT":
            self.autopilot.set_current(m.seq)
            self.autopilot.dirty.add("MISSION_CURRENT")
        elif kind == "REQUEST_DATA_STREAM":
            self.telemetry.request_data_stream(m)
        elif kind == "TIMESYNC":
            if m.tc1 == 0:
                self.link.send(mavlink.MAVLink_timesync_message(time.monotonic_ns(), m.ts1, *src))
        elif kind == "PING" and m.target_system == 0:
            self.link.send(mavlink.MAVLink_ping_message(m.time_usec, m.seq, *src))

    def _command(self, m: mavlink.MAVLink_message, src: tuple[int, int]) -> None:
        if m.get_type() == "COMMAND_INT":
            p5 = m.x * 1e-7 if m.frame in (0, 3, 5, 6, 10, 11) else float(m.x)
            p6 = m.y * 1e-7 if m.frame in (0, 3, 5, 6, 10, 11) else float(m.y)
            params = (m.param1, m.param2, m.param3, m.param4, p5, p6, m.z)
            cmd = Command(m.command, params, m.frame, True, src)
        else:
            params = (m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7)
            cmd = Command(m.command, params, mavlink.MAV_FRAME_GLOBAL, False, src)
        handled = self.telemetry.command(cmd)
        followup = None
        if handled is not None:
            result, followup = handled
        else:
            result = self.autopilot.command(cmd)
        if result == mavlink.MAV_RESULT_UNSUPPORTED:
            shown = tuple(round(x, 3) if math.isfinite(x) else x for x in params)
            self.log(f"unsupported command {cmd.command} params {shown}")
        else:
            self.log(f"command {cmd.command} ({params[0]:g}) -> result {result}")
        self.link.send(mavlink.MAVLink_command_ack_message(cmd.command, result, 0, 0, *src))
        if followup is not None:
            followup()
