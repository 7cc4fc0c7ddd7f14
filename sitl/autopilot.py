"""The shared autopilot machinery: time, arming, modes, the mission run and the task queue.

What the vehicle is doing is a queue of small tasks (fly a path, wait, descend, call back); a
mission item, a mode or a command replaces the queue. Each dialect subclasses `Autopilot`
(`px4.Px4Autopilot`, `ardupilot.ArduCopterAutopilot`) for the parts where the real autopilots
differ: which modes exist and what they do, the arming checks, how a mission starts, what is
said and reported as each item starts and completes, and what happens after landing.

All times are simulation seconds. Messages the autopilot sends at once (COMMAND_ACK,
STATUSTEXT, MISSION_ITEM_REACHED) go out via `send`; state changes telemetry should publish
right away are flagged in `dirty`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .flight_model import Descent, FlightModel, Geo, Hover, LocalFrame, Path
from .mission_protocol import GLOBAL_FRAMES, MissionItem, MissionProtocol
from .params import ParamStore
from .personality import (
    DO_CHANGE_SPEED,
    DO_JUMP,
    MISSION,
    NAV_COMMANDS,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_UNLIM,
    NAV_RTL,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    Flight,
    Mode,
    Personality,
    turn_angle_deg,
)
from .profile import plan, stop_to_stop_time

R = mavlink
LANDED = mavlink.MAV_LANDED_STATE_ON_GROUND
IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR
TAKING_OFF = mavlink.MAV_LANDED_STATE_TAKEOFF
LANDING = mavlink.MAV_LANDED_STATE_LANDING
FORCE_MAGIC = 21196
ENU = tuple[float, float, float]


def _int(v: float) -> int:
    """Command params arrive as floats and may be NaN ('unused'); treat that as 0."""
    return int(v) if math.isfinite(v) else 0


@dataclass
class Command:
    """COMMAND_LONG and COMMAND_INT normalised: for COMMAND_INT, p5/p6 are degrees."""

    command: int
    params: tuple[float, float, float, float, float, float, float]
    frame: int = mavlink.MAV_FRAME_GLOBAL
    is_int: bool = False
    source: tuple[int, int] = (255, 190)


# -- tasks ---------------------------------------------------------------------------------------


class Task:
    """One step of what the vehicle is doing; `step` returns True when the task is over."""

    def start(self, ap: Autopilot) -> None:
        """Called once when the task becomes current."""

    def step(self, ap: Autopilot, dt: float) -> bool:
        raise NotImplementedError


@dataclass
class Fly(Task):
    """Fly a path the autopilot plans when the task starts (from where the vehicle is then).
    With `radius`, `entered` records when the vehicle first came within it of the path's end."""

    make: Callable[[Autopilot], Path | None]
    radius: float = 0.0
    path: Path | None = None
    entered: float | None = None

    def start(self, ap: Autopilot) -> None:
        self.path = self.make(ap)
        ap.model.fly(self.path)

    def step(self, ap: Autopilot, dt: float) -> bool:
        if self.path is None:
            return True
        if self.entered is None and self.radius > 0:
            s, end = ap.model.state, self.path.end
            if math.hypot(end[0] - s.e, end[1] - s.n) <= self.radius:
                self.entered = ap.t
        return self.path.done


@dataclass
class HoldFrom(Task):
    """Hold until `seconds` after the vehicle entered the acceptance radius of `fly`'s end
    (PX4 starts a waypoint's hold time there, while it is still braking)."""

    fly: Fly
    seconds: float

    def start(self, ap: Autopilot) -> None:
        ap.hover_here()

    def step(self, ap: Autopilot, dt: float) -> bool:
        t0 = self.fly.entered if self.fly.entered is not None else ap.t
        return ap.t >= t0 + self.seconds - 1e-9


@dataclass
class Wait(Task):
    seconds: float
    hover: bool = True
    until: float = 0.0

    def start(self, ap: Autopilot) -> None:
        self.until = ap.t + self.seconds
        if self.hover:
            ap.hover_here()

    def step(self, ap: Autopilot, dt: float) -> bool:
        return ap.t >= self.until - 1e-9


@dataclass
class Call(Task):
    fn: Callable[[], None]

    def step(self, ap: Autopilot, dt: float) -> bool:
        self.fn()
        return True


@dataclass
class Land(Task):
    """Descend with `speed(height)` to the ground; done at touchdown."""

    speed: Callable[[float], float]
    accel: float
    drift_to: tuple[float, float] | None = None
    drift_speed: float = 0.0

    def start(self, ap: Autopilot) -> None:
        ap.model.touchdown = None
        ap.model.fly(Descent(self.speed, self.accel, drift_to=self.drift_to, drift_speed=self.drift_speed))
        ap.landing = True
        ap.dirty.add("EXTENDED_SYS_STATE")

    def step(self, ap: Autopilot, dt: float) -> bool:
        return ap.model.state.on_ground


@dataclass
class Forever(Task):
    """Hold where the vehicle is until something else replaces the queue."""

    def start(self, ap: Autopilot) -> None:
        ap.hover_here()

    def step(self, ap: Autopilot, dt: float) -> bool:
        return False


@dataclass
class MissionRun:
    seq: int = 0
    state: int = mavlink.MISSION_STATE_NO_MISSION
    jumps: dict[int, int] = field(default_factory=dict)
    speed: float | None = None  # DO_CHANGE_SPEED in effect
    reached: int | None = None  # last MISSION_ITEM_REACHED seq
    leg_from: tuple[float, float] | None = None  # where the current leg started (ENU)


class Autopilot:
    """Shared state and mechanics; the dialect subclasses fill in the rules."""

    p: Personality

    def __init__(
        self,
        personality: Personality,
        home: Geo,
        params: ParamStore,
        missions: MissionProtocol,
        model: FlightModel,
        send: Callable[[mavlink.MAVLink_message], None],
        readiness_scale: float,
        log: Callable[[str], None],
    ) -> None:
        self.p = personality
        self.frame = LocalFrame(home)
        self.boot_home = home
        self.home = home
        self.home_set = False
        self.params = params
        self.missions = missions
        self.model = model
        self.send = send
        self.log = log
        self.t = 0.0
        self.armed = False
        self.armed_at = 0.0
        self.mode = personality.boot_mode
        self.previous_mode = personality.boot_mode
        self.tasks: deque[Task] = deque()
        self.run = MissionRun()
        self.reached_pending: int | None = None
        self.took_off = False
        self.landing = False
        self.climbing = False  # a takeoff is under way (landed state TAKEOFF)
        self.ground_since = 0.0
        self.speed_override: float | None = None
        self.dirty: set[str] = set()
        self.battery_pct = 100.0
        self.events: deque[str] = deque(maxlen=2000)  # human-readable event log, handy in tests
        self.status: dict[str, Any] = {}
        self.readiness = [
            (s.t * readiness_scale, s) for s in self.readiness_timeline()
        ]  # applied as sim time passes
        self._next_ready = 0
        params.on_change = lambda _n, _v: self.apply_params()
        self.apply_params()
        self.mission_changed(MISSION)

    # -- configuration ---------------------------------------------------------------------------

    def apply_params(self) -> None:
        self.fl: Flight = self.p.flight({p.name: p.value for p in self.params.params})
        m = self.model
        m.lag_k, m.lag_tau, m.lag_blend, m.lag_v_ref = self.fl.lag

    def readiness_timeline(self) -> Iterable[Any]:
        return ()

    @property
    def cruise(self) -> float:
        v = self.speed_override if self.speed_override is not None else self.fl.cruise
        return max(0.1, min(v, self.fl.speed_cap))

    # -- helpers ---------------------------------------------------------------------------------

    def text(self, severity: int, msg: str) -> None:
        """STATUSTEXT as this autopilot phrases it (PX4 ends every text with a tab and splits
        long ones into chunks; see `Personality.statustext_chunks`)."""
        self.events.append(msg)
        self.log(f"STATUSTEXT: {msg}")
        for chunk_id, seq, chunk in self.p.statustext_chunks(msg):
            self.send(mavlink.MAVLink_statustext_message(severity, chunk, chunk_id, seq))

    def info(self, msg: str) -> None:
        self.text(mavlink.MAV_SEVERITY_INFO, msg)

    def position(self) -> Geo:
        s = self.model.state
        return self.frame.to_geo(s.e, s.n, s.u)

    def enu(self, lat: float, lon: float, alt_amsl: float) -> ENU:
        return self.frame.to_enu(lat, lon, alt_amsl)

    def home_enu(self) -> ENU:
        return self.enu(self.home.lat, self.home.lon, self.home.alt)

    def mission_items(self) -> list[MissionItem]:
        return self.missions.items(MISSION)

    def landed_state(self) -> int:
        s = self.model.state
        if self.climbing:
            return TAKING_OFF
        if s.on_ground:
            return LANDED
        if self.landing:
            return LANDING
        return IN_AIR

    def set_home(self, g: Geo) -> None:
        self.home = Geo(g.lat, g.lon, g.alt)
        self.home_set = True
        self.missions.home_changed()
        self.dirty.add("HOME_POSITION")

    def set_mode_value(self, mode: Mode) -> None:
        if mode != self.mode:
            self.previous_mode = self.mode
        self.mode = mode
        self.events.append(f"mode {self.p.mode_name(mode)}")
        self.dirty.update(("HEARTBEAT", "MISSION_CURRENT"))

    # -- task queue ------------------------------------------------------------------------------

    def do(self, tasks: Iterable[Task]) -> None:
        """Replace what the vehicle is doing; a moving vehicle brakes first. A takeoff cut short
        (RTL during the climb) is over: without this the vehicle never disarmed after landing."""
        self.tasks = deque(tasks)
        self.landing = self.climbing = False
        self._start_task()

    def then(self, tasks: Iterable[Task]) -> None:
        self.tasks.extend(tasks)

    def _start_task(self) -> None:
        if self.tasks:
            self.tasks[0].start(self)

    def hover_here(self) -> None:
        s = self.model.state
        if s.on_ground:
            self.model.fly(None)
        else:
            self.model.fly(Hover(s.e, s.n, s.u))

    def brake(self) -> Task:
        """Stop from the current speed along the current direction (jerk-limited)."""

        def make(ap: Autopilot) -> Path | None:
            s = ap.model.state
            v = s.ground_speed
            if v < 0.05 or s.on_ground:
                return None
            f = ap.fl
            prof = plan(1e9, v, 0.0, v, f.stop, f.jerk)
            dist = prof.ramp_out.length
            prof = plan(dist, v, 0.0, v, f.stop, f.jerk)
            e1, n1 = s.e + s.ve / v * dist, s.n + s.vn / v * dist
            return Path((s.e, s.n, s.u), (e1, n1, s.u), prof)

        return Fly(make)

    def path_to(self, target: ENU, v_out: float = 0.0, v_max: float | None = None) -> Path:
        """A straight path from here to `target`, entering at the current ground speed."""
        s, f = self.model.state, self.fl
        start = (s.e, s.n, s.u)
        de, dn, du = target[0] - s.e, target[1] - s.n, target[2] - s.u
        h = math.hypot(de, dn)
        v = self.cruise if v_max is None else v_max
        v = min(v, self.model.ground_speed_cap(de, dn, f.speed_cap + 5.0))
        if h > 1e-3 and abs(du) > 1e-3:  # keep the vertical speed within its limit
            v = min(v, (f.climb if du > 0 else f.descent) * h / abs(du))
        if h > 1e-3:
            prof = plan(h, min(s.ground_speed, v), min(v_out, v), v, f.ramp, f.jerk)
            floor = f.short_leg_floor * stop_to_stop_time(h, v, f.accel, f.jerk)
            if prof.duration < floor:
                prof = prof.stretched(floor / prof.duration)
        else:
            vz = f.climb if du > 0 else f.descent
            prof = plan(abs(du), 0.0, 0.0, vz, _scurve_z(f), f.jerk_z)
        return Path(start, target, prof)

    def vertical_to(self, u: float, speed: float | None = None) -> Path:
        s, f = self.model.state, self.fl
        du = u - s.u
        vz = speed if speed is not None else (f.climb if du > 0 else f.descent)
        prof = plan(abs(du), 0.0, 0.0, vz, _scurve_z(f), f.jerk_z)
        return Path((s.e, s.n, s.u), (s.e, s.n, u), prof)

    # -- the mission run -------------------------------------------------------------------------

    def first_seq(self) -> int:
        return 1 if self.p.home_in_mission else 0

    def mission_changed(self, mission_type: int) -> None:
        if mission_type != MISSION:
            return
        n = len(self.mission_items())
        self.run = MissionRun(seq=self.first_seq() if self.p.home_in_mission else 0)
        self.run.seq = 0
        self.run.state = R.MISSION_STATE_NOT_STARTED if n > self.first_seq() else R.MISSION_STATE_NO_MISSION
        if self.mode == Mode.MISSION and self.armed and not self.model.state.on_ground:
            self.do([self.brake(), Forever()])  # the plan changed under us: stop and wait
        self.dirty.add("MISSION_CURRENT")

    def item_target(self, it: MissionItem) -> ENU:
        """Where a positional item points (lat/lon 0 = here; altitude per the item's frame)."""
        s = self.model.state
        e, n = s.e, s.n
        if it.frame in GLOBAL_FRAMES and (it.x or it.y):
            e, n, _ = self.enu(it.lat_deg, it.lon_deg, 0.0)
        u = s.u
        if math.isfinite(it.z):
            if it.frame in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT):
                u = it.z - self.frame.origin.alt
            else:  # relative-alt and terrain frames (terrain is flat at home altitude here)
                u = it.z + self.home_enu()[2]
        return e, n, u

    def next_nav(self, after: int) -> MissionItem | None:
        items = self.mission_items()
        for it in items[after + 1 :]:
            if it.command in NAV_COMMANDS:
                return it
            if it.command == DO_JUMP:
                return None
        return None

    def start_mission_items(self) -> None:
        """Execute items from run.seq: do-commands at once, up to the next nav command."""
        items = self.mission_items()
        for _ in range(len(items) + 2):
            if self.run.seq >= len(items):
                self.mission_complete()
                return
            it = items[self.run.seq]
            self.dirty.add("MISSION_CURRENT")
            self.item_starting(it)
            if it.command in NAV_COMMANDS:
                self.start_nav(it)
                return
            if it.command == DO_JUMP:
                left = self.run.jumps.get(it.seq, _int(it.param2))
                if left != 0:
                    self.run.jumps[it.seq] = left - 1 if left > 0 else left
                    self.run.seq = _int(it.param1)
                    continue
            elif it.command == DO_CHANGE_SPEED and it.param2 > 0:
                self.speed_override = it.param2
                self.run.speed = it.param2
            self.do_item_done(it)
            self.run.seq += 1

    def advance(self) -> None:
        self.run.seq += 1
        self.start_mission_items()

    def start_nav(self, it: MissionItem) -> None:
        s = self.model.state
        if it.command == NAV_TAKEOFF:
            self.do(self.takeoff_tasks(it, self.item_target(it)[2]))
        elif it.command == NAV_RTL:
            self.mission_rtl(it)
        elif it.command == NAV_LAND:
            target = self.item_target(it)
            go: list[Task] = []
            if math.hypot(target[0] - s.e, target[1] - s.n) > 0.5:
                go = [
                    Fly(lambda ap: ap.path_to((target[0], target[1], ap.model.state.u))),
                    Wait(self.fl.stop_dwell_s),
                ]
            self.do([*go, *self.land_tasks(), Call(lambda: self.nav_done(it))])
        elif s.on_ground:
            self.ground_start(it)
        else:
            self.do(self.waypoint_tasks(it))

    def waypoint_tasks(self, it: MissionItem) -> list[Task]:
        """Fly to a waypoint: stop there (hold > 0, or the next nav item is not a waypoint) or
        pass through at the corner speed the dialect's rule allows."""
        target = self.item_target(it)
        s = self.model.state
        start = self.run.leg_from or (s.e, s.n)
        nxt = self.next_nav(it.seq)
        hold = self.hold_time(it)
        accept = self.acceptance(it)
        v = self.cruise
        stop = hold > 0 or nxt is None or nxt.command not in (NAV_WAYPOINT,) or it.command != NAV_WAYPOINT
        v_out = 0.0
        if not stop and nxt is not None:
            after = self.item_target(nxt)
            turn = turn_angle_deg(start, target[:2], after[:2])
            len_in = math.hypot(target[0] - start[0], target[1] - start[1])
            len_out = math.hypot(after[0] - target[0], after[1] - target[1])
            v_out = self.p.corner_speed(self.fl, turn, len_in, len_out, v, accept)
        self.run.leg_from = (target[0], target[1])
        fly = Fly(lambda ap: ap.path_to(target, v_out), accept)
        tasks: list[Task] = [fly]
        if stop:
            tasks += self.stop_tasks(fly, hold)
        if it.command == NAV_LOITER_UNLIM:
            tasks += [Call(lambda: self.loiter_reached(it)), Forever()]
        else:
            tasks.append(Call(lambda: self.nav_done(it)))
        return tasks

    def stop_tasks(self, fly: Fly, hold: float) -> list[Task]:
        """At a stop waypoint: settle, then hold (ArduCopter starts the hold at rest)."""
        return [Wait(self.fl.stop_dwell_s), Wait(hold)]

    def hold_time(self, it: MissionItem) -> float:
        if it.command in (NAV_WAYPOINT, NAV_LOITER_TIME) and math.isfinite(it.param1):
            return max(0.0, it.param1)
        return 0.0

    def acceptance(self, it: MissionItem) -> float:
        return self.fl.acceptance_m

    def nav_done(self, it: MissionItem) -> None:
        """A nav item completed (after its hold): report it and go on."""
        self.nav_item_done(it)
        if self.mission_active() and self.run.seq == it.seq:
            self.advance()

    def mission_active(self) -> bool:
        return self.mode == Mode.MISSION and self.run.state == R.MISSION_STATE_ACTIVE

    def reached(self, seq: int) -> None:
        """Both autopilots queue MISSION_ITEM_REACHED and send it from their next stream update:
        when several items complete at once (a takeoff and the do-items after it, the last
        waypoint and an RTL item) only the last one is sent (see `step`)."""
        self.run.reached = seq
        self.reached_pending = seq
        self.events.append(f"reached {seq}")

    # -- hooks the dialects fill in --------------------------------------------------------------

    def item_starting(self, it: MissionItem) -> None:
        """An item becomes current (ArduCopter announces it)."""

    def do_item_done(self, it: MissionItem) -> None:
        self.reached(it.seq)

    def nav_item_done(self, it: MissionItem) -> None:
        self.reached(it.seq)

    def loiter_reached(self, it: MissionItem) -> None:
        """LOITER_UNLIM arrived: it never completes."""

    def mission_complete(self) -> None:
        self.run.state = R.MISSION_STATE_COMPLETE
        self.dirty.add("MISSION_CURRENT")

    def mission_rtl(self, it: MissionItem) -> None:
        raise NotImplementedError

    def ground_start(self, it: MissionItem) -> None:
        """A mission nav item (not a takeoff) while on the ground."""
        self.do([Forever()])

    def takeoff_tasks(self, it: MissionItem | None, alt_u: float) -> list[Task]:
        raise NotImplementedError

    def land_tasks(self) -> list[Task]:
        raise NotImplementedError

    def landed(self) -> None:
        """Touchdown detected (landed state ON_GROUND)."""

    # -- arming ----------------------------------------------------------------------------------

    def arm(self, force: bool) -> int:
        raise NotImplementedError

    def arm_refusal(self, mode: Mode | None = None) -> tuple[str, ...] | None:
        """None if arming in `mode` (default: the current one) would pass now, else the texts
        the autopilot sends with its refusal."""
        raise NotImplementedError

    def disarm(self, force: bool, reason: str = "") -> int:
        if not self.armed:
            return R.MAV_RESULT_ACCEPTED
        if not force and not self.model.state.on_ground:
            return self.disarm_refused()
        self.armed = False
        self.climbing = self.landing = False
        self.tasks.clear()
        self.model.fly(None)
        self.info(reason or self.disarm_text())
        self.after_disarm()
        self.dirty.update(("HEARTBEAT", "MISSION_CURRENT", "EXTENDED_SYS_STATE"))
        return R.MAV_RESULT_ACCEPTED

    def disarm_refused(self) -> int:
        return R.MAV_RESULT_FAILED

    def disarm_text(self) -> str:
        return "Disarmed"

    def after_disarm(self) -> None:
        """Mode and mission changes an autopilot makes when it disarms."""

    def armed_now(self) -> None:
        self.armed = True
        self.armed_at = self.t
        self.took_off = False
        self.ground_since = self.t
        self.speed_override = None
        self.run.speed = None
        self.set_home(self.position())  # both autopilots reset home to the arming position
        self.dirty.update(("HEARTBEAT", "EXTENDED_SYS_STATE"))

    # -- per-step update -------------------------------------------------------------------------

    def step(self, dt: float) -> None:
        self.t += dt
        while self._next_ready < len(self.readiness) and self.readiness[self._next_ready][0] <= self.t:
            self.apply_readiness(self.readiness[self._next_ready][1])
            self._next_ready += 1
        if self.armed:
            self.battery_pct = max(0.0, self.battery_pct - dt * 100.0 / 1200.0)
        was_on_ground = self.model.state.on_ground
        for i in range(50):  # tasks that end at once (calls) do not cost a step
            if not self.tasks:
                break
            task = self.tasks[0]
            if not task.step(self, dt if i == 0 else 0.0):
                break
            if self.tasks and self.tasks[0] is task:  # a task may have replaced the queue
                self.tasks.popleft()
                self._start_task()
        self.model.step(dt, self.armed)
        s = self.model.state
        if was_on_ground and not s.on_ground:
            self.took_off = True
            self.dirty.add("EXTENDED_SYS_STATE")
            self.lifted_off()
        if not was_on_ground and s.on_ground:
            self.ground_since = self.t
            self.landing = False
            self.dirty.add("EXTENDED_SYS_STATE")
            if self.armed:
                self.landed()
        if self.armed:
            self.auto_disarm()
        if self.reached_pending is not None:
            self.send(mavlink.MAVLink_mission_item_reached_message(self.reached_pending))
            self.reached_pending = None
            self.reached_sent(self.run.reached)

    def reached_sent(self, seq: int | None) -> None:
        """A MISSION_ITEM_REACHED went out (PX4 repeats it)."""

    def lifted_off(self) -> None:
        """The vehicle left the ground."""

    def apply_readiness(self, step: Any) -> None:
        for msg in step.texts:
            self.info(msg)
        self.status.update(step.set)
        if step.set.get("home"):
            self.set_home(self.position())
        self.dirty.update(("SYS_STATUS", "HEARTBEAT"))

    def auto_disarm(self) -> None:
        raise NotImplementedError

    # -- commands --------------------------------------------------------------------------------

    def command(self, c: Command) -> int:
        """Commands both dialects answer alike; the rest goes to `dialect_command`."""
        p, k = c.params, c.command
        if k == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            force = _int(p[1]) == FORCE_MAGIC
            return self.arm(force) if p[0] >= 0.5 else self.disarm(force)
        if k == mavlink.MAV_CMD_DO_SET_MODE:
            if not _int(p[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return R.MAV_RESULT_UNSUPPORTED
            mode = self.p.mode_from_params(p[1], p[2])
            return R.MAV_RESULT_UNSUPPORTED if mode is None else self.set_mode(mode)
        if k == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            return self.set_current(_int(p[0]), reset=_int(p[1]) == 1)
        if k == DO_CHANGE_SPEED:
            if p[1] > 0:
                self.speed_override = p[1]
            return R.MAV_RESULT_ACCEPTED
        if k == mavlink.MAV_CMD_DO_SET_HOME:
            self.set_home(self.position() if _int(p[0]) == 1 else Geo(p[4], p[5], p[6]))
            return R.MAV_RESULT_ACCEPTED
        return self.dialect_command(c)

    def dialect_command(self, c: Command) -> int:
        return R.MAV_RESULT_UNSUPPORTED

    def set_mode(self, mode: Mode) -> int:
        raise NotImplementedError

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
        self.run.leg_from = None
        if self.run.state == R.MISSION_STATE_COMPLETE:
            self.run.state = R.MISSION_STATE_NOT_STARTED
        if self.mode == Mode.MISSION and self.armed and not self.model.state.on_ground:
            self.run.state = R.MISSION_STATE_ACTIVE
            self.start_mission_items()
        self.dirty.add("MISSION_CURRENT")
        return R.MAV_RESULT_ACCEPTED

    def mission_current(self) -> tuple[int, int, int, int]:
        """(seq, total, mission_state, mission_mode) for MISSION_CURRENT."""
        raise NotImplementedError

    # -- readiness as telemetry sees it ----------------------------------------------------------

    def sensors(self) -> tuple[int, int, int]:
        """SYS_STATUS (present, enabled, health) bit masks."""
        raise NotImplementedError

    def gps(self) -> tuple[int, int]:
        """(fix_type, satellites)."""
        return int(self.status.get("gps_fix", 0)), int(self.status.get("satellites", 0))


def _scurve_z(f: Flight) -> Callable[[float, float, float], float]:
    from .profile import scurve

    return scurve(f.accel_z, f.jerk_z)
