"""Flight modes, commands, arming and mission execution (shared logic, personality-specific rules).

All times here are simulation seconds. Messages the autopilot must send immediately (COMMAND_ACK,
STATUSTEXT, MISSION_ITEM_REACHED) go out via `send`; state changes that telemetry should publish
right away are flagged in `dirty` and picked up by telemetry.py.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .flight_model import FlightModel, Geo, Limits, LocalFrame, Setpoint
from .mission_protocol import GLOBAL_FRAMES, MISSION, MissionItem, MissionProtocol
from .params import ParamStore
from .personality import (
    NAV_COMMANDS,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_UNLIM,
    NAV_RTL,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    Mode,
    Personality,
)

R = mavlink  # short alias for MAV_RESULT_* etc.
LANDED = mavlink.MAV_LANDED_STATE_ON_GROUND
IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR
TAKING_OFF = mavlink.MAV_LANDED_STATE_TAKEOFF
LANDING = mavlink.MAV_LANDED_STATE_LANDING
FORCE_MAGIC = 21196
DO_JUMP = mavlink.MAV_CMD_DO_JUMP
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED


def _int(v: float) -> int:
    """Command params arrive as floats and may be NaN ('unused'); treat that as 0."""
    return int(v) if math.isfinite(v) else 0


def home_mission_item(h: Geo) -> MissionItem:
    """ArduPilot's seq 0: home as a MAV_FRAME_GLOBAL waypoint with AMSL altitude."""
    return MissionItem(
        0, mavlink.MAV_FRAME_GLOBAL, NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
        round(h.lat * 1e7), round(h.lon * 1e7), h.alt, MISSION,
    )  # fmt: skip


@dataclass
class Command:
    """COMMAND_LONG and COMMAND_INT normalised: for COMMAND_INT, p5/p6 are degrees."""

    command: int
    params: tuple[float, float, float, float, float, float, float]
    frame: int = mavlink.MAV_FRAME_GLOBAL
    is_int: bool = False
    source: tuple[int, int] = (255, 190)


@dataclass
class Phase:
    """What the vehicle is currently doing inside a mode (takeoff, goto, hold, rtl legs, land)."""

    kind: str = "idle"  # idle | takeoff | goto | hold | rtl_climb | rtl_return | land
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hold_until: float | None = None
    after: str = ""  # what happens when a takeoff finishes: "hold" | "mission"


@dataclass
class MissionRun:
    seq: int = 0
    state: int = mavlink.MISSION_STATE_NO_MISSION
    item_reached: bool = False
    hold_until: float | None = None
    jumps: dict[int, int] = field(default_factory=dict)


class Autopilot:
    def __init__(
        self,
        personality: Personality,
        home: Geo,
        params: ParamStore,
        missions: MissionProtocol,
        model: FlightModel,
        send: Callable[[mavlink.MAVLink_message], None],
        prearm_s: float,
        log: Callable[[str], None],
    ) -> None:
        self.p = personality
        self.frame = LocalFrame(home)
        self.home = home
        self.params = params
        self.missions = missions
        self.model = model
        self.send = send
        self.prearm_s = prearm_s
        self.log = log
        self.t = 0.0
        self.armed = False
        self.mode = personality.boot_mode
        self.phase = Phase()
        self.run = MissionRun()
        self.took_off = False
        self.ground_since = 0.0
        self.speed_override: float | None = None
        self.dirty: set[str] = set()
        self.battery_pct = 100.0
        self.events: deque[str] = deque(maxlen=1000)  # human-readable event log, handy in tests
        params.on_change = lambda _n, _v: self.apply_params()
        self.apply_params()
        self.mission_changed(MISSION)

    # -- configuration ---------------------------------------------------------------------------

    def apply_params(self) -> None:
        self.cfg = self.p.speeds({p.name: p.value for p in self.params.params})
        self.model.limits = Limits(
            max_speed_h=self.cfg["max_h"],
            accel_h=self.cfg["accel"],
            climb=self.cfg["climb"],
            descent=self.cfg["descent"],
        )

    @property
    def cruise(self) -> float:
        return self.speed_override or self.cfg["cruise"]

    # -- status helpers --------------------------------------------------------------------------

    def prearm_ok(self) -> bool:
        return self.t >= self.prearm_s

    def landed_state(self) -> int:
        s = self.model.state
        if s.on_ground and self.phase.kind != "takeoff":
            return LANDED
        if self.phase.kind == "takeoff":
            return TAKING_OFF
        if self.phase.kind == "land":
            return LANDING
        return IN_AIR

    def position(self) -> Geo:
        s = self.model.state
        return self.frame.to_geo(s.e, s.n, s.u)

    def text(self, severity: int, msg: str) -> None:
        self.events.append(msg)
        self.log(f"STATUSTEXT: {msg}")
        self.send(mavlink.MAVLink_statustext_message(severity, msg[:50].encode()))

    def mission_items(self) -> list[MissionItem]:
        return self.missions.items(MISSION)

    def first_seq(self) -> int:
        return 1 if self.p.home_in_mission else 0

    def home_item(self) -> MissionItem:
        return home_mission_item(self.home)

    # -- mission store callbacks -----------------------------------------------------------------

    def mission_changed(self, mission_type: int) -> None:
        if mission_type != MISSION:
            return
        n = len(self.mission_items())
        self.run = MissionRun(seq=0)
        self.run.state = (
            mavlink.MISSION_STATE_NOT_STARTED if n > self.first_seq() else R.MISSION_STATE_NO_MISSION
        )
        if self.mode == Mode.MISSION and self.armed and not self.model.state.on_ground:
            self._hold_here()  # the plan changed under us: stop and wait, like PX4 does
        self.dirty.add("MISSION_CURRENT")

    # -- modes -----------------------------------------------------------------------------------

    def _hold_here(self) -> None:
        s = self.model.state
        self.phase = Phase("hold", (s.e, s.n, s.u if not s.on_ground else 0.0))

    def set_mode(self, mode: Mode) -> int:
        if not self.p.supports(mode):
            return R.MAV_RESULT_UNSUPPORTED
        if mode == self.mode and (mode != Mode.MISSION or self.run.state == R.MISSION_STATE_ACTIVE):
            return R.MAV_RESULT_ACCEPTED  # a repeated request must not restart anything
        s = self.model.state
        if mode == Mode.MISSION:
            res = self._enter_mission()
            if res != R.MAV_RESULT_ACCEPTED:
                return res
        self.mode = mode
        self.events.append(f"mode {self.p.mode_name(mode)}")
        if mode == Mode.MISSION:
            return R.MAV_RESULT_ACCEPTED
        if mode == Mode.RTL:
            self._start_rtl()
        elif mode == Mode.LAND:
            self.phase = Phase("land", (s.e, s.n, 0.0))
        elif mode == Mode.TAKEOFF:
            self._start_takeoff(self.cfg["takeoff_alt"], "hold")
        else:
            self._hold_here()
        return R.MAV_RESULT_ACCEPTED

    def _enter_mission(self) -> int:
        items = self.mission_items()
        first = self.first_seq()
        if len(items) <= first:
            self.text(
                mavlink.MAV_SEVERITY_CRITICAL,
                "Mission rejected: no mission" if self.p.name == "px4" else "Auto: no mission",
            )
            return R.MAV_RESULT_FAILED
        if (
            self.p.home_in_mission
            and self.armed
            and self.model.state.on_ground
            and not self._starts_with_takeoff()
        ):
            self.text(mavlink.MAV_SEVERITY_WARNING, "Auto: Missing Takeoff Cmd")
            return R.MAV_RESULT_FAILED
        self.mode = Mode.MISSION
        if self.run.seq < first or self.run.seq >= len(items):
            self.run.seq = first
        if self.run.state == R.MISSION_STATE_COMPLETE and not self.model.state.on_ground:
            self._hold_here()  # finished in the air: PX4 and ArduPilot both just hold
            return R.MAV_RESULT_ACCEPTED
        self.run.state = R.MISSION_STATE_ACTIVE
        if self.armed:
            self._start_item()
        self.dirty.add("MISSION_CURRENT")
        return R.MAV_RESULT_ACCEPTED

    def _starts_with_takeoff(self) -> bool:
        for it in self.mission_items()[self.first_seq() :]:
            if it.command in NAV_COMMANDS:
                return it.command == NAV_TAKEOFF
        return False

    # -- arming ----------------------------------------------------------------------------------

    def arm(self, force: bool) -> int:
        if self.armed:
            return R.MAV_RESULT_ACCEPTED
        if not force and not self.prearm_ok():
            if self.p.name == "ardupilot":
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "PreArm: EKF attitude is bad")
            else:
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "Preflight Fail: Attitude estimate not ready")
            return self.p.arm_fail_result
        if not force and not self.p.armable(self.mode):
            if self.p.name == "ardupilot":
                self.text(
                    mavlink.MAV_SEVERITY_CRITICAL, f"Arm: {self.p.mode_name(self.mode)} mode not armable"
                )
            else:
                self.text(mavlink.MAV_SEVERITY_CRITICAL, "Arming denied: mode not suitable for arming")
            return self.p.arm_fail_result
        self.armed = True
        self.took_off = False
        self.ground_since = self.t
        self.speed_override = None
        # Both autopilots reset home to the arming position.
        self.set_home(self.position())
        self.text(
            mavlink.MAV_SEVERITY_INFO,
            "Arming motors" if self.p.name == "ardupilot" else "Armed by external command",
        )
        if self.mode == Mode.MISSION and self.run.state == R.MISSION_STATE_ACTIVE:
            self._start_item()
        elif self.mode == Mode.MISSION:
            self._enter_mission()
        else:
            self._hold_here()
        self.dirty.add("HEARTBEAT")
        return R.MAV_RESULT_ACCEPTED

    def disarm(self, force: bool, reason: str = "") -> int:
        if not self.armed:
            return R.MAV_RESULT_ACCEPTED
        if not force and not self.model.state.on_ground:
            self.text(mavlink.MAV_SEVERITY_CRITICAL, "Disarm denied: not landed")
            return R.MAV_RESULT_DENIED if self.p.name == "px4" else R.MAV_RESULT_FAILED
        self.armed = False
        self.phase = Phase()
        self.text(mavlink.MAV_SEVERITY_INFO, reason or "Disarmed by external command")
        if self.run.state == R.MISSION_STATE_COMPLETE and self.p.home_in_mission:
            self.run = MissionRun(state=R.MISSION_STATE_NOT_STARTED)  # ArduPilot: back to seq 0
            self.dirty.add("MISSION_CURRENT")
        self.dirty.add("HEARTBEAT")
        return R.MAV_RESULT_ACCEPTED

    def set_home(self, g: Geo) -> None:
        self.home = Geo(g.lat, g.lon, g.alt)
        if self.p.home_in_mission:
            items = self.mission_items()
            if items:
                items[0] = self.home_item()
        self.dirty.add("HOME_POSITION")

    # -- phases ----------------------------------------------------------------------------------

    def _start_takeoff(self, alt_rel: float, after: str) -> None:
        s = self.model.state
        self.phase = Phase("takeoff", (s.e, s.n, max(alt_rel, 1.0)), after=after)
        self.text(mavlink.MAV_SEVERITY_INFO, f"Takeoff to {alt_rel:.1f} m")

    def _start_rtl(self) -> None:
        s = self.model.state
        if s.on_ground:
            self.phase = Phase("land", (s.e, s.n, 0.0))
            return
        home_e, home_n, home_u = self.frame.to_enu(self.home.lat, self.home.lon, self.home.alt)
        alt = max(s.u, self.cfg["rtl_alt"] + home_u)
        self.phase = Phase("rtl_climb", (home_e, home_n, alt))
        self.text(mavlink.MAV_SEVERITY_INFO, f"RTL: start return at {round(alt)} m")

    def _item_target(self, it: MissionItem) -> tuple[float, float, float]:
        s = self.model.state
        e, n = s.e, s.n
        if it.frame in GLOBAL_FRAMES and (it.x or it.y):
            e, n, _ = self.frame.to_enu(it.lat_deg, it.lon_deg, 0.0)
        u = s.u
        if math.isfinite(it.z):
            if it.frame in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT):
                u = it.z - self.frame.origin.alt
            else:  # relative-alt and terrain frames (terrain is flat at home altitude here)
                _, _, home_u = self.frame.to_enu(self.home.lat, self.home.lon, self.home.alt)
                u = it.z + home_u
        return e, n, u

    def _start_item(self) -> None:
        """Begin items[run.seq]; do-commands execute immediately and the run advances."""
        items = self.mission_items()
        for _ in range(len(items) + 1):
            if self.run.seq >= len(items):
                self._mission_complete()
                return
            it = items[self.run.seq]
            self.run.item_reached = False
            self.run.hold_until = None
            self.dirty.add("MISSION_CURRENT")
            if it.command in NAV_COMMANDS:
                self._start_nav(it)
                return
            if not self._do_command(it):
                return
            self._reached(it.seq)
            self.run.seq += 1

    def _start_nav(self, it: MissionItem) -> None:
        s = self.model.state
        e, n, u = self._item_target(it)
        if it.command == NAV_TAKEOFF:
            self.phase = Phase("takeoff", (s.e, s.n, max(u, 1.0)), after="mission")
        elif it.command == NAV_RTL:
            self._start_rtl()
        elif it.command == NAV_LAND:
            self.phase = Phase("goto", (e, n, s.u)) if (it.x or it.y) else Phase("land", (s.e, s.n, 0.0))
        elif s.on_ground:
            # PX4 climbs to the first waypoint altitude (at least MIS_TAKEOFF_ALT) when started landed.
            self.phase = Phase("takeoff", (s.e, s.n, max(u, self.cfg["takeoff_alt"])), after="mission_nav")
        else:
            self.phase = Phase("goto", (e, n, u))

    def _do_command(self, it: MissionItem) -> bool:
        """Apply a do-command; return False if the run jumped (caller restarts at run.seq)."""
        if it.command == DO_CHANGE_SPEED and it.param2 > 0:
            self.speed_override = min(it.param2, self.cfg["max_h"])
        elif it.command == DO_JUMP:
            left = self.run.jumps.get(it.seq, int(it.param2))
            if left != 0:
                self.run.jumps[it.seq] = left - 1 if left > 0 else left
                self._reached(it.seq)
                self.run.seq = int(it.param1)
                self._start_item()
                return False
        return True

    def _reached(self, seq: int) -> None:
        self.send(mavlink.MAVLink_mission_item_reached_message(seq))
        self.events.append(f"reached {seq}")
        if self.p.name == "ardupilot":
            self.text(mavlink.MAV_SEVERITY_INFO, f"Reached command #{seq}")

    def _advance(self) -> None:
        self._reached(self.run.seq)
        self.run.seq += 1
        self._start_item()

    def _mission_complete(self) -> None:
        self.run.seq = max(self.first_seq(), len(self.mission_items()) - 1)
        self.run.state = R.MISSION_STATE_COMPLETE
        self.dirty.add("MISSION_CURRENT")
        landed = self.model.state.on_ground
        if self.p.name == "px4":
            self.text(
                mavlink.MAV_SEVERITY_INFO, "Mission finished" if landed else "Mission finished, loitering"
            )
        else:
            self.text(mavlink.MAV_SEVERITY_INFO, "Mission complete")
        if not landed:
            self._hold_here()
        else:
            self.phase = Phase()

    # -- per-step update -------------------------------------------------------------------------

    def step(self, dt: float) -> None:
        self.t += dt
        if self.armed:
            self.battery_pct = max(0.0, self.battery_pct - dt * 100.0 / 1200.0)
        sp = self._setpoint()
        was_on_ground = self.model.state.on_ground
        self.model.step(dt, sp if self.armed else None, self.armed)
        s = self.model.state
        if was_on_ground and not s.on_ground:
            self.took_off = True
            self.dirty.add("EXTENDED_SYS_STATE")
        if not was_on_ground and s.on_ground:
            self.ground_since = self.t
            self.dirty.add("EXTENDED_SYS_STATE")
            if self.armed:
                self.text(mavlink.MAV_SEVERITY_INFO, "Landing detected")
        if self.armed:
            self._progress()
            self._auto_disarm()

    def _setpoint(self) -> Setpoint | None:
        ph = self.phase
        e, n, u = ph.target
        if ph.kind == "takeoff":
            return Setpoint(e, n, u, 0.0)
        if ph.kind in ("goto", "rtl_climb", "rtl_return"):
            s = self.model.state
            if ph.kind == "rtl_climb":
                return Setpoint(s.e, s.n, u, 0.0)
            return Setpoint(e, n, u, self.cruise)
        if ph.kind == "hold":
            return Setpoint(e, n, u, self.cruise)
        if ph.kind == "land":
            s = self.model.state
            vz = -self.cfg["descent"] if s.u > 10.0 else -self.cfg["land"]
            return Setpoint(e, n, 0.0, self.cruise, vz=vz)
        return None

    def _progress(self) -> None:
        s, ph = self.model.state, self.phase
        e, n, u = ph.target
        hdist = math.hypot(e - s.e, n - s.n)
        in_mission = self.mode == Mode.MISSION and self.run.state == R.MISSION_STATE_ACTIVE
        if ph.kind == "takeoff" and s.u >= u - 0.3:
            self.text(mavlink.MAV_SEVERITY_INFO, "Takeoff complete")
            if ph.after == "mission" and in_mission:
                self._advance()
            elif ph.after == "mission_nav" and in_mission:
                self._start_nav(self.mission_items()[self.run.seq])
            else:
                if self.mode == Mode.TAKEOFF:
                    self.mode = Mode.HOLD  # PX4: takeoff mode ends in hold
                self._hold_here()
        elif ph.kind == "rtl_climb" and s.u >= u - 0.5:
            self.phase = Phase("rtl_return", (e, n, u))
        elif ph.kind == "rtl_return" and hdist < 1.0:
            self.phase = Phase("land", (e, n, 0.0))
        elif ph.kind == "land" and s.on_ground:
            self.phase = Phase("idle", (s.e, s.n, 0.0))
            if in_mission:
                self._advance()
        elif ph.kind == "goto" and in_mission:
            self._mission_goto(hdist, abs(u - s.u))

    def _mission_goto(self, hdist: float, vdist: float) -> None:
        it = self.mission_items()[self.run.seq]
        acc = it.param2 if it.command == NAV_WAYPOINT and it.param2 > 0 else self.cfg["acc_rad"]
        if it.command == NAV_LAND:
            if hdist < acc:
                self.phase = Phase("land", (self.phase.target[0], self.phase.target[1], 0.0))
            return
        if not self.run.item_reached:
            if hdist > acc or vdist > 1.0:
                return
            self.run.item_reached = True
            if it.command == NAV_LOITER_UNLIM:
                self._reached(it.seq)  # never completes: loiter here until the GCS intervenes
                self.run.hold_until = math.inf
            elif it.command in (NAV_WAYPOINT, NAV_LOITER_TIME):
                self.run.hold_until = self.t + max(0.0, it.param1)
        if self.run.hold_until is not None and self.t >= self.run.hold_until:
            self._advance()

    def _auto_disarm(self) -> None:
        s = self.model.state
        if not s.on_ground or self.phase.kind == "takeoff":
            return
        if self.phase.kind == "idle" or self.phase.kind == "hold":
            wait = self.cfg["disarm_land_s"] if self.took_off else self.cfg["disarm_idle_s"]
            if self.t - self.ground_since >= wait:
                self.disarm(
                    True, "Disarmed by landing" if self.took_off else "Disarmed: auto preflight disarming"
                )

    # -- commands --------------------------------------------------------------------------------

    def command(self, c: Command) -> int:
        p = c.params
        k = c.command
        if k == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            force = _int(p[1]) == FORCE_MAGIC
            return self.arm(force) if p[0] >= 0.5 else self.disarm(force)
        if k == mavlink.MAV_CMD_DO_SET_MODE:
            if not _int(p[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return R.MAV_RESULT_UNSUPPORTED
            mode = self.p.mode_from_params(p[1], p[2])
            return R.MAV_RESULT_UNSUPPORTED if mode is None else self.set_mode(mode)
        if k == mavlink.MAV_CMD_MISSION_START:
            if self.p.name == "px4" and _int(p[0]) > 0:
                self.run.seq = _int(p[0])
            return self.set_mode(Mode.MISSION)
        if k == mavlink.MAV_CMD_NAV_TAKEOFF:
            return self._cmd_takeoff(p)
        if k == mavlink.MAV_CMD_NAV_LAND:
            return self.set_mode(Mode.LAND)
        if k == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self.set_mode(Mode.RTL)
        if k == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            return self.set_current(_int(p[0]), reset=_int(p[1]) == 1)
        if k == DO_CHANGE_SPEED:
            if p[1] > 0:
                self.speed_override = min(p[1], self.cfg["max_h"])
            return R.MAV_RESULT_ACCEPTED
        if k == mavlink.MAV_CMD_DO_REPOSITION:
            return self._cmd_reposition(c)
        if k == mavlink.MAV_CMD_DO_SET_HOME:
            if _int(p[0]) == 1:
                self.set_home(self.position())
            else:
                self.set_home(Geo(p[4], p[5], p[6]))
            return R.MAV_RESULT_ACCEPTED
        if k == mavlink.MAV_CMD_DO_PAUSE_CONTINUE:
            if _int(p[0]) == 0:
                return self.set_mode(Mode.HOLD) if self.p.name == "px4" else self.set_mode(Mode.BRAKE)
            return self.set_mode(Mode.MISSION)
        return R.MAV_RESULT_UNSUPPORTED

    def _cmd_takeoff(self, p: tuple[float, ...]) -> int:
        if not self.armed:
            return R.MAV_RESULT_TEMPORARILY_REJECTED if self.p.name == "px4" else R.MAV_RESULT_FAILED
        if self.p.name == "ardupilot":
            if self.mode != Mode.GUIDED or not self.model.state.on_ground:
                return R.MAV_RESULT_FAILED
            alt = p[6] if math.isfinite(p[6]) and p[6] > 0 else self.cfg["takeoff_alt"]
            self._start_takeoff(alt, "hold")
            return R.MAV_RESULT_ACCEPTED
        alt = self.cfg["takeoff_alt"]
        if math.isfinite(p[6]):
            alt = p[6] - self.home.alt  # PX4: param7 is AMSL
        self.mode = Mode.TAKEOFF
        self._start_takeoff(alt, "hold")
        return R.MAV_RESULT_ACCEPTED

    def _cmd_reposition(self, c: Command) -> int:
        p = c.params
        if not self.armed or self.model.state.on_ground:
            return R.MAV_RESULT_TEMPORARILY_REJECTED
        if self.p.name == "ardupilot" and self.mode != Mode.GUIDED:
            return R.MAV_RESULT_FAILED
        if self.p.name == "px4" and self.mode != Mode.HOLD:
            self.mode = Mode.HOLD
        s = self.model.state
        e, n = s.e, s.n
        if math.isfinite(p[4]) and math.isfinite(p[5]) and (p[4] or p[5]):
            e, n, _ = self.frame.to_enu(p[4], p[5], 0.0)
        u = s.u
        if math.isfinite(p[6]):
            u = p[6] - self.frame.origin.alt if c.frame in (0, 5) else p[6]
        if p[0] > 0:
            self.speed_override = min(p[0], self.cfg["max_h"])
        self.phase = Phase("hold", (e, n, u))
        return R.MAV_RESULT_ACCEPTED

    def set_current(self, seq: int, reset: bool = False) -> int:
        items = self.mission_items()
        if reset:
            seq = self.first_seq()
        if not 0 <= seq < len(items):
            return R.MAV_RESULT_DENIED
        if self.p.home_in_mission and seq == 0:
            seq = 1 if len(items) > 1 else 0
        self.run.seq = seq
        self.run.jumps.clear()
        if self.run.state == R.MISSION_STATE_COMPLETE:
            self.run.state = R.MISSION_STATE_NOT_STARTED
        if self.mode == Mode.MISSION and self.armed:
            self.run.state = R.MISSION_STATE_ACTIVE
            self._start_item()
        self.dirty.add("MISSION_CURRENT")
        return R.MAV_RESULT_ACCEPTED

    def mission_current(self) -> tuple[int, int, int, int]:
        """(seq, total, mission_state, mission_mode) for MISSION_CURRENT."""
        n = len(self.mission_items())
        total = n - 1 if self.p.home_in_mission else n
        if n <= self.first_seq():
            return 0, 0, R.MISSION_STATE_NO_MISSION, 0
        state = self.run.state
        if self.mode != Mode.MISSION and state == R.MISSION_STATE_ACTIVE:
            state = R.MISSION_STATE_PAUSED
        mode = 1 if self.mode == Mode.MISSION else 2
        return self.run.seq, total, state, mode
