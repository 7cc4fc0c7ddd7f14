"""Arm, start, watch until landed and disarmed; Ctrl-C commands the abort action and confirms it.

MAVSDK-example shape: small watcher tasks write into FlightStatus / the track, the main loop only
decides. The start follows what the real stacks accept (ArduCopter 4.7, PX4 SIH, measured):
- PX4: select Mission mode, then arm: PX4 starts the mission at arming (one start, no race with
  its preflight auto-disarm, 10 vehicle seconds).
- ArduCopter: GUIDED, arm, then MAV_CMD_MISSION_START at once. AUTO is not armable; arming in
  STABILIZE works without a position estimate and AUTO then refuses ("requires position"); GUIDED
  refuses to arm until the EKF uses GPS (~40 s after boot), so the arm retry is the readiness
  wait; an armed copter left idle disarms after DISARM_DELAY (10 vehicle seconds).
- "Done" is landed + disarmed, not a mode: ArduCopter stays in AUTO through a mission RTL, PX4
  switches to RTL, and after landing each reports a different item in MISSION_CURRENT.
Times of the flight's events are vehicle (simulated) seconds, from GLOBAL_POSITION_INT.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import math
import signal
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from gcs_planner.errors import VehicleError
from gcs_planner.vehicle.connect import MAV_RESULT_NAMES, Vehicle
from gcs_planner.vehicle.display import Display, FlightStatus, mode_name
from gcs_planner.vehicle.flight_report import AIRBORNE_M, FlightOutcome, FlightRef, TrackPoint
from gcs_planner.vehicle.home_check import distance_m

MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
AP_GUIDED = 4
PX4_MISSION = (4, 4)  # AUTO.MISSION (main, sub)
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_MISSION_START = 300
# abort action -> (PX4 (main, sub), ArduCopter mode). ArduCopter "hold" is BRAKE: its LOITER is
# a pilot-throttle mode that descends with the sticks centred at minimum throttle (measured).
ABORT_MODES = {"rtl": ((4, 5), 6), "land": ((4, 6), 9), "hold": ((4, 3), 17)}
ARMED_SHOWN_S = 3.0  # wall s for the heartbeat to show an accepted arm (sent at 1 Hz)
ALARM_SEVERITIES = ("CRITICAL", "ALERT", "EMERGENCY")  # MAVSDK StatusTextType names
ARM_WORDS = ("arm", "prearm", "preflight", "denied", "fail", "not ready")


@dataclass
class FlyOptions:
    on_abort: str = "rtl"
    arm_timeout_s: float = 90.0  # pre-arm after boot takes ~40 s on ArduCopter at 1x
    monitor_timeout_s: float | None = None  # wall s; None = watch until landed (real vehicles)
    abort_timeout_s: float = 600.0  # wall s to confirm the abort (mode change, then landed)
    mode_timeout_s: float = 10.0  # wall s for the heartbeat to show the abort mode
    speedup: float = 1.0  # only for the ETA in wall seconds
    home_tolerance_m: float = 5.0  # the vehicle must still stand this close to the start to arm


@dataclass
class FlightLog:
    track: list[TrackPoint] = field(default_factory=list)
    outcome: FlightOutcome = field(default_factory=FlightOutcome)


class _Watch:
    """Telemetry watchers feeding FlightStatus and the track."""

    def __init__(self, v: Vehicle, ref: FlightRef, status: FlightStatus, display: Display) -> None:
        self.v, self.ref, self.s, self.display = v, ref, status, display
        self.log = FlightLog()
        self.t0 = time.monotonic()
        self.in_air_seen = False
        self.landed_state = "UNKNOWN"
        self.armed = False
        self.texts: list[str] = []
        self.reached: set[int] = set()
        self._last_xy: tuple[float, float] | None = None
        self._cps = [(c.lat, c.lon, c.radius_m) for c in ref.checkpoints]

    def start(self) -> None:
        v = self.v
        for coro in (
            self._track(),
            self._progress(),
            self._armed(),
            self._landed(),
            self._battery(),
            self._texts(),
            self._link(),
        ):
            v.spawn(coro)

    async def _track(self) -> None:
        async for msg in self.v.direct.subscribe_message("GLOBAL_POSITION_INT"):
            if msg.system_id != self.v.sysid:
                continue
            f = json.loads(msg.fields_json)
            lat, lon = f["lat"] / 1e7, f["lon"] / 1e7
            if lat == 0 and lon == 0:
                continue
            gs = math.hypot(f.get("vx", 0), f.get("vy", 0)) / 100.0
            p = TrackPoint(
                f["time_boot_ms"] / 1000.0,
                time.monotonic() - self.t0,
                lat,
                lon,
                f["relative_alt"] / 1000.0,
                f["alt"] / 1000.0,
                gs,
            )
            self.log.track.append(p)
            self._on_position(p)

    def now_s(self) -> float:
        """The vehicle's time of its newest position (NaN before the first)."""
        return self.log.track[-1].t_s if self.log.track else math.nan

    def _on_position(self, p: TrackPoint) -> None:
        s = self.s
        s.rel_alt_m, s.ground_speed_m_s, s.lat, s.lon = p.rel_alt_m, p.ground_speed_m_s, p.lat, p.lon
        if p.rel_alt_m > AIRBORNE_M:
            self.in_air_seen = True
            if self._last_xy is not None:
                s.flown_m += distance_m(self._last_xy[0], self._last_xy[1], p.lat, p.lon)
            self._last_xy = (p.lat, p.lon)
            for i, (la, lo, r) in enumerate(self._cps):
                if i not in self.reached and distance_m(la, lo, p.lat, p.lon) <= r:
                    self.reached.add(i)
            s.checkpoints_done = len(self.reached)
        self._remaining(p)

    def _remaining(self, p: TrackPoint) -> None:
        ended = self.log.outcome.max_progress[0] > self.s.current_item  # ArduPilot goes back to 0
        nav = [] if ended else [n for n in self.ref.nav if n.seq >= self.s.current_item]
        if not nav:
            self.s.remaining_m, self.s.eta_s = 0.0, 0.0
            return
        d = distance_m(p.lat, p.lon, nav[0].lat, nav[0].lon)
        for a, b in itertools.pairwise(nav):
            d += distance_m(a.lat, a.lon, b.lat, b.lon)
        holds = sum(n.hold_s for n in nav)
        self.s.remaining_m = d
        self.s.eta_s = d / self.ref.speed_m_s + holds if self.ref.speed_m_s > 0 else math.nan

    async def _progress(self) -> None:
        async for pr in self.v.mission.subscribe_mission_progress():
            o = self.log.outcome
            if pr.current > o.max_progress[0]:
                o.progress_changes.append((self.now_s(), pr.current))
            # after the end ArduCopter points back at item 0 (RTL) or 1 (LAND): keep the last one
            o.max_progress = (max(pr.current, o.max_progress[0]), pr.total)
            self.s.current_item, self.s.total_items = o.max_progress

    async def _armed(self) -> None:
        async for armed in self.v.tel.subscribe_armed():
            if armed != self.armed:
                self.display.event(f"{'armed' if armed else 'disarmed'}")
                self.log.outcome.armed_changes.append((self.now_s(), armed))
            self.armed = self.s.armed = armed

    async def _landed(self) -> None:
        async for st in self.v.tel.subscribe_landed_state():
            if st.name != self.landed_state:
                self.log.outcome.landed_changes.append((self.now_s(), st.name))
            self.landed_state = self.s.landed_state = st.name
            if st.name == "IN_AIR":
                self.in_air_seen = True

    async def _battery(self) -> None:
        async for b in self.v.tel.subscribe_battery():
            self.s.battery_pct, self.s.battery_v = b.remaining_percent, b.voltage_v

    async def _texts(self) -> None:
        async for st in self.v.tel.subscribe_status_text():
            line = f"{st.type.name}: {st.text}"
            self.texts.append(st.text)
            self.log.outcome.statustext.append(line)
            self.display.event(f"vehicle: {line}")

    async def _link(self) -> None:
        async for connected in self.v.system.is_connected_state():
            now = time.monotonic()
            if not connected and self.s.connected:
                self.s.connected, self.s.lost_since = False, now
                self.display.event("LINK LOST: the vehicle continues its mission on its own; still listening")
            elif connected and not self.s.connected:
                since = self.s.lost_since if self.s.lost_since is not None else now
                lost = now - since
                self.log.outcome.link_losses.append((since - self.t0, lost))
                self.s.connected, self.s.lost_since = True, None
                self.s.lost_total_s += lost
                self.display.event(f"link back after {lost:.1f} s; monitoring resumed")

    def close_open_loss(self) -> None:
        if not self.s.connected and self.s.lost_since is not None:
            now = time.monotonic()
            self.log.outcome.link_losses.append((self.s.lost_since - self.t0, now - self.s.lost_since))

    def mission_ended(self) -> bool:
        """The autopilot reported its mission at its end item (RTL, LAND) or past its last: a landing
        before that is a failsafe's or the pilot's, not the mission's, however gently it touched down.
        ArduCopter never goes past a LAND item (MISSION_CURRENT stays on it, 12 of 13)."""
        current, total = self.log.outcome.max_progress
        end = self.ref.phase_seqs[1]
        return total > 0 and (current >= total or 0 < end <= current)

    def landed_early(self) -> str:
        current, total = self.log.outcome.max_progress
        where = f"at mission item {current} of {total}" if total else "with no mission progress reported"
        texts = [t.strip() for t in self.log.outcome.statustext]
        # the first failsafe named is the one that brought it down (ArduCopter says "WARNING: Battery
        # Failsafe", and after the landing "CRITICAL: PreArm: Battery failsafe"); else its last alarm
        failsafes = [t for t in texts if "failsafe" in t.lower()]
        alarms = [t for t in texts if t.split(":", 1)[0] in ALARM_SEVERITIES]
        said = failsafes[0] if failsafes else (alarms[-1] if alarms else "")
        why = f"; the vehicle said '{said}'" if said else ""
        return f"the vehicle landed {where}, before its mission ended{why}"

    def mode(self) -> str:
        return mode_name(self.v.autopilot, self.v.heartbeat.custom_mode)

    def arm_reason(self) -> str:
        for text in reversed(self.texts):
            if any(w in text.lower() for w in ARM_WORDS):
                return text
        return ""


def _mode_is(v: Vehicle, action: str) -> bool:
    px4, ap = ABORT_MODES[action]
    cm = v.heartbeat.custom_mode
    if v.autopilot == "ardupilot":
        return cm == ap or (action == "hold" and cm == AP_GUIDED)  # GUIDED holds position too
    return ((cm >> 16) & 0xFF, (cm >> 24) & 0xFF) == px4


async def _set_mode(v: Vehicle, action: str) -> int:
    px4, ap = ABORT_MODES[action]
    if v.autopilot == "ardupilot":
        return await v.set_mode_custom(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, ap)
    return await v.set_mode_custom(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, *px4)


async def _wait(cond: Callable[[], bool], timeout_s: float, step: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            return False
        await asyncio.sleep(step)
    return True


async def _select_mode(v: Vehicle, w: _Watch, px4: tuple[int, int], ap: int, name: str) -> None:
    """Command a mode and wait for the heartbeat to show it."""
    res = await v.set_mode_custom(
        MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, *(px4 if v.autopilot == "px4" else (ap,))
    )

    def shown() -> bool:
        cm = v.heartbeat.custom_mode
        return cm == ap if v.autopilot == "ardupilot" else ((cm >> 16) & 0xFF, (cm >> 24) & 0xFF) == px4

    if res != 0 or not await _wait(shown, 5):
        raise VehicleError(
            f"cannot switch to {name}: {MAV_RESULT_NAMES.get(res, 'no ACK')} (mode {w.mode()})"
        )


async def _arm(v: Vehicle, w: _Watch, opts: FlyOptions, display: Display) -> None:
    """Arm in the start mode, retrying while the vehicle's own pre-arm checks refuse (their
    STATUSTEXT is the reason shown); PX4 starts the mission when it arms in Mission mode."""
    if v.autopilot == "ardupilot":
        await _select_mode(v, w, PX4_MISSION, AP_GUIDED, "GUIDED (ArduCopter arms there for a mission)")
    else:
        await _select_mode(v, w, PX4_MISSION, AP_GUIDED, "Mission mode")
    deadline = time.monotonic() + opts.arm_timeout_s
    last_said = 0.0
    while True:
        res = await v.command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        if res == 0:
            # the ACK comes before the heartbeat that shows it armed (1 Hz): without this wait
            # the start would take the vehicle for disarmed and arm (re-select the mode) again
            await _wait(lambda: w.armed, ARMED_SHOWN_S)
            return
        result = MAV_RESULT_NAMES.get(res, "no ACK")
        reason = w.arm_reason() or result
        now = time.monotonic()
        if now > deadline:
            raise VehicleError(
                f"vehicle did not arm within {opts.arm_timeout_s:g} s: {result}"
                + (f" ({reason})" if reason != result else "")
            )
        if now - last_said > 5:
            display.event(f"arming refused ({result}): {reason}; retrying")
            last_said = now
        await asyncio.sleep(1.0)


async def check_at_start(w: _Watch, tolerance_m: float, wait_s: float = 5.0) -> None:
    """Refuse to arm unless the vehicle still stands at the planned start: it climbs where it
    stands and flies from there to the first waypoint, a leg checked against the obstacles only
    from the start (the home check before the upload could be minutes old)."""
    if not await _wait(lambda: bool(w.log.track), wait_s):
        raise VehicleError(f"no position from the vehicle within {wait_s:g} s; not arming")
    p = w.log.track[-1]
    lat, lon = w.ref.home[0], w.ref.home[1]
    d = distance_m(p.lat, p.lon, lat, lon)
    if d > tolerance_m:
        raise VehicleError(
            f"vehicle at ({p.lat:.7f}, {p.lon:.7f}) is {d:.1f} m from the planned start "
            f"({lat:.7f}, {lon:.7f}); the limit is {tolerance_m:g} m (--home-tolerance-m): not arming "
            "(was it moved after the upload?)"
        )


async def _arm_and_start(v: Vehicle, w: _Watch, opts: FlyOptions, display: Display) -> None:
    """Arm and start (see the module docstring); again if it disarmed before taking off."""
    await check_at_start(w, opts.home_tolerance_m)
    for attempt in range(3):
        await _arm(v, w, opts, display)
        if v.autopilot == "ardupilot":
            res = await v.command(MAV_CMD_MISSION_START, 0.0, 0.0)
            if res != 0:
                reason = w.arm_reason() or (w.texts[-1] if w.texts else "")
                await v.command(MAV_CMD_COMPONENT_ARM_DISARM, 0.0)
                why = MAV_RESULT_NAMES.get(res, "no ACK")
                raise VehicleError(f"vehicle refused to start the mission: {why} {reason}".strip())
        display.event("mission started")
        # The armed state comes with the next HEARTBEAT, after the ACK: without this wait a
        # vehicle that is armed but not yet seen so counted as "disarmed before taking off".
        await _wait(lambda: w.armed or w.in_air_seen, 5)
        took_off = await _wait(lambda: w.in_air_seen or not w.armed, 30)
        if took_off and w.in_air_seen:
            return
        if attempt < 2:
            display.event("vehicle disarmed before taking off; arming again")
            await asyncio.sleep(0.5)
    raise VehicleError("vehicle did not take off after 3 arm + start attempts")


async def _abort(
    v: Vehicle, w: _Watch, action: str, opts: FlyOptions, display: Display, stop: asyncio.Event
) -> None:
    """Command the abort action, confirm the mode change, then (rtl/land) wait for landed + disarmed."""
    o = w.log.outcome
    o.aborted = action
    display.event(f"abort: commanding {action.upper()}")
    res = -1
    for _ in range(3):
        res = await _set_mode(v, action)
        if res == 0:
            break
    stop.clear()
    confirmed = await _wait(lambda: _mode_is(v, action) or stop.is_set(), opts.mode_timeout_s)
    if not confirmed or stop.is_set():
        ack = MAV_RESULT_NAMES.get(res, "no ACK")
        o.abort_detail = f"{action.upper()} commanded ({ack}), mode change NOT confirmed (mode {w.mode()})"
        display.event(o.abort_detail)
        return
    detail = f"{action.upper()} commanded and confirmed (mode {w.mode()})"
    display.event(detail)
    if action in ("rtl", "land"):
        w.s.phase = f"abort: {action}"
        landed = await _wait(
            lambda: (not w.armed and w.landed_state == "ON_GROUND") or stop.is_set(),
            opts.abort_timeout_s,
            0.1,
        )
        if landed and not stop.is_set():
            detail += "; landed and disarmed"
            o.abort_confirmed = True
        else:
            detail += "; NOT yet landed (stopped watching)"
    else:
        o.abort_confirmed = True
    o.abort_detail = detail
    display.event(detail)


_FLYING: list[asyncio.Event] = []  # the stop events of the flights in progress
_SAVED: dict[int, Any] = {}  # the signal handlers before the first of them


def _stop_all() -> None:
    """Ctrl-C (or SIGTERM) aborts every flight in progress, each with its --on-abort action."""
    for event in _FLYING:
        event.set()


async def fly_mission(
    v: Vehicle, ref: FlightRef, opts: FlyOptions, display: Display, status: FlightStatus
) -> FlightLog:
    """Arm, start, monitor until landed and disarmed (or Ctrl-C -> abort action, or timeout)."""
    w = _Watch(v, ref, status, display)
    status.checkpoints_total = len(ref.checkpoints)
    status.speedup = opts.speedup
    w.start()
    with stop_on_signal() as stop:
        return await _fly(v, w, opts, display, status, stop)


@contextlib.contextmanager
def stop_on_signal() -> Iterator[asyncio.Event]:
    """An event Ctrl-C (or SIGTERM) sets, for as long as the block runs. The first block open takes
    the signals for all (a fleet flies several, and holds one open while a takeoff waits its slot);
    the last one closed gives them back."""
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    if not _FLYING:
        _SAVED.update({sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)})
        for sig in _SAVED:  # SIGTERM aborts like Ctrl-C: the vehicle is commanded, the report written
            with contextlib.suppress(NotImplementedError, RuntimeError):
                loop.add_signal_handler(sig, _stop_all)
    _FLYING.append(stop)
    try:
        yield stop
    finally:
        _FLYING.remove(stop)
        if not _FLYING:
            for sig, handler in _SAVED.items():
                with contextlib.suppress(NotImplementedError, RuntimeError, ValueError, TypeError):
                    loop.remove_signal_handler(sig)
                    signal.signal(sig, handler)  # asyncio leaves SIG_DFL behind, not the CLI's handler
            _SAVED.clear()


async def _fly(
    v: Vehicle, w: _Watch, opts: FlyOptions, display: Display, status: FlightStatus, stop: asyncio.Event
) -> FlightLog:
    display.start()
    o = w.log.outcome
    try:
        await _wait(lambda: v.heartbeat.wall > 0, 3)
        status.phase = "arming"
        arm_task = asyncio.ensure_future(_arm_and_start(v, w, opts, display))
        while not arm_task.done():
            if stop.is_set():
                arm_task.cancel()
                with contextlib.suppress(BaseException):
                    await arm_task
                if w.armed:
                    await _abort(v, w, opts.on_abort, opts, display, stop)
                o.reason = "interrupted before the mission started"
                return w.log
            await asyncio.sleep(0.05)
        arm_task.result()
        status.phase = "flying"
        deadline = None if opts.monitor_timeout_s is None else time.monotonic() + opts.monitor_timeout_s
        while True:
            status.mode = w.mode()
            display.update()
            if w.in_air_seen and not w.armed and w.landed_state in ("ON_GROUND", "UNKNOWN"):
                # the last progress report may trail the disarm by a message or two
                o.completed = await _wait(w.mission_ended, 1.0)
                if not o.completed:
                    o.reason = w.landed_early()
                    display.event(o.reason)
                break
            if stop.is_set():
                o.reason = "interrupted (Ctrl-C)"
                await _abort(v, w, opts.on_abort, opts, display, stop)
                break
            if deadline is not None and time.monotonic() > deadline:
                o.reason = f"monitoring timed out after {opts.monitor_timeout_s:g} s"
                display.event(o.reason)
                await _abort(v, w, opts.on_abort, opts, display, stop)
                break
            await asyncio.sleep(0.1)
        await asyncio.sleep(0.3)  # let the last samples arrive
    finally:
        status.mode = w.mode()
        status.phase = "done"
        w.close_open_loss()
        o.landed = w.landed_state == "ON_GROUND" or (not w.armed and w.in_air_seen)
        o.disarmed = not w.armed
        o.reached_reported = o.max_progress[0]
        display.stop()
    return w.log
