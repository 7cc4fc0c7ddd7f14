"""SimVehicle: wires link, mission protocol, params, autopilot and telemetry into one loop.

One thread, one select() loop: no locks are needed because everything that touches vehicle
state runs on that thread. Sim time (wall time x speed-up) drives the flight, every autopilot
timer and every telemetry rate, as on the real SITLs; the link's faults and the mission
protocol's retries are wall-clock (they belong to the link, not the vehicle).
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .autopilot import Autopilot, Command
from .flight_model import FlightModel, Geo
from .link import Faults, Link, TcpServerTransport, UdpTransport
from .mission_protocol import MissionProtocol, MissionTiming
from .params import ParamStore
from .personality import MISSION, Personality, make_personality
from .telemetry import GpsNoise, Telemetry

#: PX4 SITL's default home (Zurich), used when no home is given.
DEFAULT_HOME = (47.397742, 8.545594, 488.0)
#: ArduPilot SITL puts the vehicle (and so its home) 0.1 m above the --home altitude it is given.
ARDUPILOT_GROUND_OFFSET_M = 0.1
MAX_WALL_STEP_S = 0.02


@dataclass
class SimConfig:
    """Everything that shapes one simulated vehicle; CLI flags map 1:1 onto these fields."""

    home: tuple[float, float, float] = DEFAULT_HOME  # lat, lon, alt AMSL
    autopilot: str = "px4"
    speedup: float = 1.0
    #: Where to send before a ground station has spoken; None: wait for one (no stray traffic).
    udp_target: tuple[str, int] | None = ("127.0.0.1", 14540)
    udp_bind: tuple[str, int] = ("127.0.0.1", 0)  # port 0: the OS picks one (read it from .port)
    tcp_server: int | None = None  # when set, serve TCP on this port instead of UDP (0: any)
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
    #: Sim seconds until the vehicle is ready to arm for a mission (the end of its readiness
    #: timeline, which is scaled to fit); None: as the real one (PX4 4.2 s, ArduCopter 41.5 s).
    prearm_s: float | None = None
    duration_s: float | None = None  # wall seconds; None = run until stopped
    sysid: int = 1
    compid: int = 1
    mission_timing: MissionTiming = field(default_factory=MissionTiming)
    #: Sim-time rate cap of the streams the tool does not use (None: the real rates).
    unused_stream_cap_hz: float | None = 2.0
    verbose: bool = False


def build(
    c: SimConfig, send: Callable[[mavlink.MAVLink_message], None], log: Callable[[str], None]
) -> tuple[Personality, ParamStore, MissionProtocol, Autopilot, Telemetry]:
    """The vehicle without its link (SimVehicle wires a socket; `headless` a list)."""
    p = make_personality(c.autopilot)
    lat, lon, alt = c.home
    if p.name == "ardupilot":
        alt += ARDUPILOT_GROUND_OFFSET_M
    home = Geo(lat, lon, alt)
    params = ParamStore(p.params, p.param_bytewise, send)
    for name in ("MAV_SYS_ID", "MAV_SYSID"):
        if name in params.index:
            params.params[params.index[name]].value = float(c.sysid)
    missions = MissionProtocol(
        send,
        p,
        c.mission_timing,
        reject_upload=c.reject_upload,
        reject_result=c.reject_result,
        corrupt_download=c.corrupt_download,
        log=log,
    )
    model = FlightModel(c.wind)
    scale = 1.0 if c.prearm_s is None else (c.prearm_s / p.ready_s if p.ready_s > 0 else 0.0)
    cls = _autopilot_class(p)
    ap = cls(p, home, params, missions, model, send, scale, log)
    missions.home = lambda: ap.home if ap.home_set else None
    missions.current_seq = lambda: ap.run.seq
    missions.say = ap.text
    missions.status = lambda: ap.status
    missions.changed = ap.mission_changed
    telemetry = Telemetry(ap, send, GpsNoise(c.gps_noise_m, c.seed), log, c.unused_stream_cap_hz)
    return p, params, missions, ap, telemetry


def _autopilot_class(p: Personality) -> type[Autopilot]:
    if p.name == "px4":
        from .px4 import Px4Autopilot

        return Px4Autopilot
    from .ardupilot import ArduCopterAutopilot

    return ArduCopterAutopilot


class SimVehicle:
    """A simulated multicopter; use start()/stop() for a background thread or run() to block."""

    def __init__(self, config: SimConfig) -> None:
        self.config = c = config
        self.log_lines: list[str] = []
        if c.tcp_server is not None:
            transport: UdpTransport | TcpServerTransport = TcpServerTransport((c.bind_host, c.tcp_server))
        else:
            transport = UdpTransport(c.udp_bind, c.udp_target)
        faults = Faults(c.loss_pct, c.latency_ms, c.drop_at_s, c.drop_for_s, c.seed)
        self.link = Link(transport, faults, c.sysid, c.compid)
        self.t_sim = 0.0
        self.personality, self.params, self.missions, self.autopilot, self.telemetry = build(
            c, self.link.send, self.log
        )
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.gcs_seen = False

    # -- lifecycle -------------------------------------------------------------------------------

    @property
    def port(self) -> int:
        """Local port: the UDP socket the vehicle listens and sends on, or the TCP server port."""
        return self.link.transport.local_port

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
        ap = getattr(self, "autopilot", None)
        stamped = f"[{ap.t if ap is not None else 0.0:8.2f}] {line}"
        self.log_lines.append(stamped)
        if len(self.log_lines) > 5000:
            del self.log_lines[:1000]
        if self.config.verbose:
            print(stamped, file=sys.stderr, flush=True)

    def _clock_running(self) -> bool:
        """ArduPilot's SITL starts its simulation when the first client connects on TCP."""
        t = self.link.transport
        return not (
            self.personality.name == "ardupilot"
            and isinstance(t, TcpServerTransport)
            and not t.ever_connected
        )

    def run(self) -> None:
        """Blocking main loop; returns when stop() is called or duration_s elapses."""
        c = self.config
        t0 = last = time.monotonic()
        try:
            while not self._stop.is_set():
                wait = (self.telemetry.next_due() - self.autopilot.t) / max(c.speedup, 1e-3)
                msgs = self.link.poll(max(0.0005, min(0.005, wait)))
                now = time.monotonic()
                for m in msgs:
                    try:
                        self._dispatch(m, now)
                    except Exception as e:  # a malformed request must never kill the vehicle
                        self.log(f"error handling {m.get_type()}: {e!r}")
                # Cap the step so a starved thread slows sim time (as a lock-step SITL does)
                # instead of skipping: rates per sim second stay right on a busy machine.
                if self._clock_running():
                    self.autopilot.step(min(now - last, MAX_WALL_STEP_S) * c.speedup)
                    self.telemetry.tick(self.autopilot.t)
                last = now
                self.missions.tick(now)
                self.params.tick()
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
        ap = self.autopilot
        if kind in MissionProtocol.HANDLED:
            self.missions.handle(m, now)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(m, src)
        elif kind in ParamStore.HANDLED:
            self.params.handle(m)
        elif kind == "SET_MODE":
            mode = self.personality.mode_from_custom(m.custom_mode)
            res = mavlink.MAV_RESULT_UNSUPPORTED if mode is None else ap.set_mode(mode)
            if getattr(self.personality, "ack_set_mode_message", False):
                self.link.send(mavlink.MAVLink_command_ack_message(mavlink.MAVLINK_MSG_ID_SET_MODE, res))
        elif kind == "MISSION_SET_CURRENT":
            ap.set_current(m.seq)
        elif kind == "REQUEST_DATA_STREAM":
            self.telemetry.request_data_stream(m)
        elif kind == "TIMESYNC":
            if m.tc1 == 0:
                self.link.send(mavlink.MAVLink_timesync_message(int(ap.t * 1e9), m.ts1, *src))
        elif kind == "PING" and m.target_system == 0:
            self.link.send(mavlink.MAVLink_ping_message(m.time_usec, m.seq, *src))

    def _command(self, m: mavlink.MAVLink_message, src: tuple[int, int]) -> None:
        if m.get_type() == "COMMAND_INT":
            geo = m.frame in (0, 3, 5, 6, 10, 11)
            p5 = m.x * 1e-7 if geo else float(m.x)
            p6 = m.y * 1e-7 if geo else float(m.y)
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


__all__ = ["DEFAULT_HOME", "MISSION", "SimConfig", "SimVehicle", "build"]
