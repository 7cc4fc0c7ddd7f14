"""fly.py against a fake vehicle: Ctrl-C (a real SIGINT) during arming and during the flight
commands the --on-abort mode, on both dialects, and the link-loss accounting.

The modes asserted are the HEARTBEAT custom_mode values the real stacks report for the mode the
operator asked for (FACTS.md section 4, ArduCopter 4.7 and PX4 SIH): ArduCopter RTL 6, LAND 9, and
hold = BRAKE 17 (its LOITER descends at minimum throttle); PX4 AUTO.RTL 84148224, AUTO.LAND
100925440, hold = AUTO.LOITER 50593792.
"""

from __future__ import annotations

import asyncio
import os
import signal
import time
from collections.abc import Callable
from types import SimpleNamespace

import pytest
from fakevehicle import (
    AP_BRAKE,
    AP_GUIDED,
    AP_LAND,
    AP_RTL,
    PX4_HOLD,
    PX4_LAND,
    PX4_MISSION,
    PX4_RTL,
    FakeVehicle,
    shows_after_a_mode_command,
)
from missionkit import sample_route

from gcs_planner.mission import MissionOptions, build_mission
from gcs_planner.plan.flight_time import VehicleLimits
from gcs_planner.vehicle.display import FlightStatus
from gcs_planner.vehicle.flight_report import ref_from_route
from gcs_planner.vehicle.fly import FlyOptions, _Watch, fly_mission

ABORT = {
    ("ardupilot", "rtl"): AP_RTL,
    ("ardupilot", "land"): AP_LAND,
    ("ardupilot", "hold"): AP_BRAKE,
    ("px4", "rtl"): PX4_RTL,
    ("px4", "land"): PX4_LAND,
    ("px4", "hold"): PX4_HOLD,
}
START_MODE = {"ardupilot": AP_GUIDED, "px4": PX4_MISSION}


class Events:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def start(self) -> None: ...
    def update(self) -> None: ...
    def stop(self) -> None: ...

    def event(self, text: str) -> None:
        self.lines.append(text)


def fly(v: FakeVehicle, on_abort: str = "rtl", interrupt=None, delay_s: float = 0.1, **opts):
    """fly_mission on `v`; `interrupt(v)` -> True when to send SIGINT, `delay_s` later (checked on
    every change of the vehicle's state)."""
    route = sample_route()
    v.home = (route.home_lat, route.home_lon)
    v.position.set(v._position(0.0))
    end = opts.pop("end", "auto")
    mission = build_mission(route, MissionOptions(end=end), v.autopilot)  # type: ignore[arg-type]
    ref = ref_from_route(route, mission, VehicleLimits(v.autopilot))  # type: ignore[arg-type]
    display = Events()
    sent = []

    def on_state(veh: FakeVehicle) -> None:
        if interrupt is not None and not sent and interrupt(veh):
            sent.append(time.monotonic())
            asyncio.get_running_loop().call_later(delay_s, os.kill, os.getpid(), signal.SIGINT)

    v.on_state = on_state

    async def main():
        if interrupt is not None and interrupt(v):  # before anything happens
            on_state(v)
        try:
            return await fly_mission(
                v,  # type: ignore[arg-type]
                ref,
                FlyOptions(
                    **{
                        "on_abort": on_abort,
                        "arm_timeout_s": 5,
                        "abort_timeout_s": 5,
                        "mode_timeout_s": 1.5,
                        **opts,
                    }
                ),
                display,
                FlightStatus(),
            )
        finally:
            await v.close()

    log = asyncio.run(asyncio.wait_for(main(), 30))
    return log, display


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
@pytest.mark.parametrize("action", ["rtl", "land", "hold"])
def test_ctrl_c_in_flight_commands_the_abort_mode(dialect: str, action: str) -> None:
    v = FakeVehicle(dialect)
    log, display = fly(v, action, interrupt=lambda veh: veh.in_air, delay_s=0.5)
    o = log.outcome
    assert v.modes == [START_MODE[dialect], ABORT[(dialect, action)]], v.modes
    assert o.aborted == action and o.reason == "interrupted (Ctrl-C)"
    assert o.abort_confirmed, o.abort_detail
    if action == "hold":
        assert v.armed.value and v.in_air  # holding in the air, not landing
        assert (
            o.abort_detail
            == f"HOLD commanded and confirmed (mode {'BRAKE' if dialect == 'ardupilot' else 'HOLD'})"
        )
    else:
        assert not v.armed.value and not v.in_air
        assert o.abort_detail.endswith("; landed and disarmed")
    assert f"abort: commanding {action.upper()}" in display.lines
    assert not o.completed


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
@pytest.mark.parametrize("action", ["rtl", "land", "hold"])
def test_ctrl_c_while_arming_commands_the_abort_mode(dialect: str, action: str) -> None:
    """Armed, not yet in the air (it never takes off): the abort mode is commanded all the same."""
    v = FakeVehicle(dialect, takeoff=False)
    log, _ = fly(v, action, interrupt=lambda veh: veh.armed.value)
    assert v.modes == [START_MODE[dialect], ABORT[(dialect, action)]], v.modes
    assert log.outcome.reason == "interrupted before the mission started"
    assert log.outcome.aborted == action


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_ctrl_c_before_arming_commands_nothing_more(dialect: str) -> None:
    """The vehicle refuses to arm (pre-arm checks): Ctrl-C stops the tool, the vehicle is left
    disarmed on the ground in the start mode, no abort mode is commanded."""
    v = FakeVehicle(dialect, arm_result=1)  # TEMPORARILY_REJECTED
    log, _ = fly(v, "land", interrupt=lambda veh: True, delay_s=1.5)  # while it retries
    assert v.modes == [START_MODE[dialect]]
    assert log.outcome.aborted is None and log.outcome.reason == "interrupted before the mission started"
    assert not v.armed.value


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_an_unconfirmed_abort_is_reported(dialect: str) -> None:
    v = FakeVehicle(dialect)
    shows_after_a_mode_command(v, START_MODE[dialect])
    log, _ = fly(v, "rtl", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert "RTL commanded (ACCEPTED), mode change NOT confirmed" in log.outcome.abort_detail
    assert not log.outcome.abort_confirmed


def _lands_by_itself(v: FakeVehicle, touch_down: Callable[[], None]) -> Callable[[FakeVehicle], bool]:
    """An `interrupt` that never interrupts: 0.3 s after the takeoff the vehicle lands by itself."""

    def land_later(veh: FakeVehicle) -> bool:
        if veh.in_air and not getattr(veh, "_landing", False):
            veh._landing = True  # type: ignore[attr-defined]
            asyncio.get_running_loop().call_later(0.3, touch_down)
        return False

    return land_later


def test_a_flight_to_the_end_is_completed() -> None:
    v = FakeVehicle("px4")
    log, display = fly(v, "rtl", interrupt=_lands_by_itself(v, v.finish_mission))
    assert log.outcome.completed and log.outcome.aborted is None and log.outcome.reason == ""
    assert log.outcome.max_progress == (4, 4)
    assert log.outcome.link_losses == [] and not any("LINK" in line for line in display.lines)
    assert v.modes == [PX4_MISSION]


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_landing_on_the_end_item_completes_though_progress_stops_there(dialect: str) -> None:
    """ArduCopter lands on its LAND item with MISSION_CURRENT still on it (12 of 13, measured on
    the real SITL): the end item current, then a landing, is the mission's end."""
    route = sample_route()
    end = [it.seq for it in build_mission(route, MissionOptions(end="land"), dialect).flight_items][-1]
    v = FakeVehicle(dialect)

    def land_on_the_end_item() -> None:
        v.progress.set(SimpleNamespace(current=end, total=end + 1))
        v._touch_down()

    log, _ = fly(v, "rtl", interrupt=_lands_by_itself(v, land_on_the_end_item), end="land")
    assert log.outcome.completed and log.outcome.max_progress == (end, end + 1), log.outcome.reason


def test_a_vehicle_that_reports_no_mission_progress_never_completes() -> None:
    """Without MISSION_CURRENT nothing says the mission ended: landed and disarmed is not enough."""
    v = FakeVehicle("px4")
    v.progress.value = SimpleNamespace(current=0, total=0)
    v.progress.set = lambda _value: None  # type: ignore[method-assign]
    log, _ = fly(v, "rtl", interrupt=_lands_by_itself(v, v.finish_mission))
    o = log.outcome
    assert not o.completed and o.landed and o.disarmed
    assert o.reason.startswith(
        "the vehicle landed with no mission progress reported, before its mission ended"
    )


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_a_failsafe_landing_mid_mission_is_not_completed(dialect: str) -> None:
    """The CI run where a starved PX4 SIH lost its sensors and landed at item 0: landed and
    disarmed, but the mission never ended, so the flight is not 'completed' (upload exits 4)."""
    v = FakeVehicle(dialect)
    texts = v.texts

    def failsafe() -> None:
        said = (
            ("CRITICAL", "Failsafe activated"),
            ("CRITICAL", "Battery unhealthy"),
            ("CRITICAL", "Failsafe"),
        )
        for severity, text in said:
            texts.set(SimpleNamespace(type=SimpleNamespace(name=severity), text=text))
        v._touch_down()

    log, display = fly(v, "rtl", interrupt=_lands_by_itself(v, failsafe))
    o = log.outcome
    assert not o.completed and o.landed and o.disarmed and o.aborted is None
    assert o.reason == (
        "the vehicle landed at mission item 2 of 4, before its mission ended; "
        "the vehicle said 'CRITICAL: Failsafe activated'"
    )
    assert o.reason in display.lines


# -- link-loss accounting: wall seconds between MAVSDK's "disconnected" and "connected" ----------


@pytest.mark.parametrize("blackout_s", [0.4, 1.2])
def test_a_link_loss_is_timed_to_the_wall_clock(blackout_s: float) -> None:
    v = FakeVehicle("ardupilot")
    marks: dict[str, float] = {}

    def drop(veh: FakeVehicle) -> bool:
        if veh.in_air and "lost" not in marks:
            marks["lost"] = time.monotonic()
            veh.connected.set(False)

            def back() -> None:
                marks["back"] = time.monotonic()
                veh.connected.set(True)
                asyncio.get_running_loop().call_later(0.2, veh._touch_down)

            asyncio.get_running_loop().call_later(blackout_s, back)
        return False

    log, display = fly(v, "rtl", interrupt=drop)
    ((at_s, lost_s),) = log.outcome.link_losses
    true_s = marks["back"] - marks["lost"]
    # the watcher sees each change one event-loop step late at most: a few ms
    assert abs(lost_s - true_s) < 0.05, (lost_s, true_s)
    assert at_s >= 0
    assert any(line.startswith("LINK LOST") for line in display.lines)
    assert f"link back after {lost_s:.1f} s; monitoring resumed" in display.lines


def test_two_link_losses_are_two_losses() -> None:
    """The link back ends the loss: the next one is seen and timed on its own."""
    v = FakeVehicle("px4")
    marks: list[float] = []

    def loss(then) -> None:
        marks.append(time.monotonic())
        v.connected.set(False)
        asyncio.get_running_loop().call_later(0.4, back, then)

    def back(then) -> None:
        marks.append(time.monotonic())
        v.connected.set(True)
        then()

    def drop(veh: FakeVehicle) -> bool:
        if veh.in_air and not marks:
            later = asyncio.get_running_loop().call_later
            loss(lambda: later(0.3, loss, lambda: later(0.2, v._touch_down)))
        return False

    log, display = fly(v, "rtl", interrupt=drop)
    assert len(marks) == 4, marks
    (at1, lost1), (at2, lost2) = log.outcome.link_losses
    for lost, (t_lost, t_back) in [(lost1, marks[0:2]), (lost2, marks[2:4])]:
        assert abs(lost - (t_back - t_lost)) < 0.05, (lost, t_back - t_lost)
    assert abs((at2 - at1) - (marks[2] - marks[0])) < 0.05, (at1, at2)
    assert sum(line.startswith("LINK LOST") for line in display.lines) == 2


def test_a_link_loss_is_placed_on_the_watch_clock() -> None:
    """A loss is (seconds from the start of the watch, seconds lost): one that begins 1.5 s into the
    flight begins 1.5 s or more after the watch did, and no later than from just before the flight."""
    v = FakeVehicle("ardupilot")
    marks: dict[str, float] = {}

    def lose() -> None:
        marks["lost"] = time.monotonic()
        v.connected.set(False)

        def back() -> None:
            v.connected.set(True)
            asyncio.get_running_loop().call_later(0.2, v._touch_down)

        asyncio.get_running_loop().call_later(0.3, back)

    def drop(veh: FakeVehicle) -> bool:
        if veh.in_air and "up" not in marks:
            marks["up"] = time.monotonic()
            asyncio.get_running_loop().call_later(1.5, lose)
        return False

    t0 = time.monotonic()
    log, _ = fly(v, "rtl", interrupt=drop)
    ((at_s, lost_s),) = log.outcome.link_losses
    assert 1.5 <= at_s <= marks["lost"] - t0 + 0.05, (at_s, marks["lost"] - t0)
    assert 0.3 - 0.05 < lost_s < 0.3 + 0.05, lost_s


def test_a_loss_still_open_at_the_end_is_counted() -> None:
    v = FakeVehicle("px4")
    marks: dict[str, float] = {}

    def drop(veh: FakeVehicle) -> bool:
        if veh.in_air and "lost" not in marks:
            marks["lost"] = time.monotonic()
            veh.connected.set(False)
            asyncio.get_running_loop().call_later(0.5, veh._touch_down)
        return False

    t0 = time.monotonic()
    log, _ = fly(v, "rtl", interrupt=drop)
    ((at_s, lost_s),) = log.outcome.link_losses
    assert 0.5 - 0.05 < lost_s <= time.monotonic() - marks["lost"], lost_s
    assert 0.0 < at_s < marks["lost"] - t0 + 0.05, at_s  # from the start of the watch
    assert time.monotonic() - t0 < 10


def test_on_abort_choices_reach_the_flight(tmp_path) -> None:
    """--on-abort is checked before anything else and carried into the flight options."""
    from typer.testing import CliRunner

    from gcs_planner.cli.main import app

    res = CliRunner().invoke(
        app, ["upload", "missing.geojson", "--connect", "udpin://:1", "--on-abort", "brake"]
    )
    assert (
        res.exit_code == 2
        and res.stderr.strip() == "error: --on-abort: 'brake' is not one of rtl, hold, land"
    )


def test_an_abort_command_without_an_ack_is_sent_again() -> None:
    v = FakeVehicle("ardupilot")
    real = v.on_command
    lost: list[int] = []

    async def first_lost(command, p):
        if command == 176 and v.in_air and not lost:
            lost.append(1)
            return -1  # no ACK, nothing changed
        return await real(command, p)

    v.on_command = first_lost  # type: ignore[method-assign]
    log, _ = fly(v, "land", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert v.modes == [AP_GUIDED, AP_LAND] and log.outcome.abort_confirmed


def test_a_temporarily_rejected_abort_command_is_sent_again() -> None:
    """Any answer but ACCEPTED is tried again (up to three times): MAV_RESULT_TEMPORARILY_REJECTED
    (1) is the vehicle asking for exactly that."""
    v = FakeVehicle("px4")
    real = v.on_command
    rejected: list[int] = []

    async def busy_once(command, p):
        if command == 176 and v.in_air and not rejected:
            rejected.append(1)
            return 1  # TEMPORARILY_REJECTED, nothing changed
        return await real(command, p)

    v.on_command = busy_once  # type: ignore[method-assign]
    log, _ = fly(v, "land", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert rejected and v.modes == [PX4_MISSION, PX4_LAND] and log.outcome.abort_confirmed


def test_another_mode_is_no_confirmation() -> None:
    """ArduCopter answers RTL but shows BRAKE (say, a failsafe of its own): not confirmed."""
    v = FakeVehicle("ardupilot")
    shows_after_a_mode_command(v, AP_BRAKE)
    log, _ = fly(v, "rtl", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert "RTL commanded (ACCEPTED), mode change NOT confirmed (mode BRAKE)" in log.outcome.abort_detail


def test_a_hold_shown_as_another_mode_is_no_confirmation() -> None:
    """ArduCopter answers BRAKE but shows RTL (a failsafe of its own): only BRAKE, or GUIDED (which
    holds position too), confirms a hold."""
    v = FakeVehicle("ardupilot")
    shows_after_a_mode_command(v, AP_RTL)
    log, _ = fly(v, "hold", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert log.outcome.abort_detail == "HOLD commanded (ACCEPTED), mode change NOT confirmed (mode RTL)"
    assert not log.outcome.abort_confirmed


def test_a_hold_shown_as_guided_is_confirmed() -> None:
    """ArduCopter answers BRAKE and stays in GUIDED, which holds position too: the hold is confirmed."""
    v = FakeVehicle("ardupilot")
    shows_after_a_mode_command(v, AP_GUIDED)
    log, _ = fly(v, "hold", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert log.outcome.abort_confirmed
    assert log.outcome.abort_detail == "HOLD commanded and confirmed (mode GUIDED)"


def test_px4_showing_land_after_rtl_is_no_confirmation() -> None:
    v = FakeVehicle("px4")
    shows_after_a_mode_command(v, PX4_LAND)
    log, _ = fly(v, "rtl", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert "RTL commanded (ACCEPTED), mode change NOT confirmed (mode LAND)" in log.outcome.abort_detail


def test_an_ignored_hold_is_not_confirmed_and_the_command_is_tried_three_times() -> None:
    v = FakeVehicle("ardupilot")
    real = v.on_command
    tries: list[int] = []

    async def ignores(command, p):
        if command == 176 and v.in_air:
            tries.append(1)
            return -1  # no ACK; the vehicle stays in AUTO
        return await real(command, p)

    v.on_command = ignores  # type: ignore[method-assign]
    log, _ = fly(v, "hold", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert len(tries) == 3
    assert log.outcome.abort_detail == "HOLD commanded (no ACK), mode change NOT confirmed (mode AUTO)"


def test_the_landing_after_an_abort_is_seen_at_once() -> None:
    """RTL after Ctrl-C: the tool sees the vehicle down and disarmed within a poll of 0.1 s and ends
    (after its last 0.3 s of samples); it does not keep the operator waiting a second more. The
    bound leaves 0.45 s for a loaded machine's scheduling; a poll of 1.1 s ended 1.10 s after the
    touchdown (3 runs of 3)."""
    v = FakeVehicle("ardupilot")
    real_down = v._touch_down
    marks: dict[str, float] = {}

    def down() -> None:
        marks["down"] = time.monotonic()
        real_down()

    v._touch_down = down  # type: ignore[method-assign]
    log, _ = fly(v, "rtl", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    ended_s = time.monotonic() - marks["down"]
    assert log.outcome.abort_confirmed, log.outcome.abort_detail
    assert ended_s < 0.3 + 0.1 + 0.45, ended_s


def test_the_wait_for_the_landing_does_not_spin() -> None:
    """The wait polls every 0.1 s: the three seconds the vehicle takes to land after RTL cost the
    tool a small part of a core (a spinning wait takes all it can get)."""
    v = FakeVehicle("ardupilot", land_after_s=3.0)
    marks: dict[str, float] = {}

    def abort_at(veh: FakeVehicle) -> bool:
        if veh.in_air and "cpu" not in marks:
            marks["cpu"] = time.process_time()
        return veh.in_air

    log, _ = fly(v, "rtl", interrupt=abort_at, delay_s=0.5)
    cpu_s = time.process_time() - marks["cpu"]
    assert log.outcome.abort_confirmed, log.outcome.abort_detail
    assert cpu_s < 1.0, cpu_s


def test_landed_means_on_the_ground_and_disarmed() -> None:
    """Disarmed but still in the air is not landed; on the ground but armed is not done yet."""
    v = FakeVehicle("px4")

    def cut_motors() -> None:  # disarmed in the air (a failsafe), never on the ground
        v._set_armed(False)

    v._touch_down = cut_motors  # type: ignore[method-assign]
    log, _ = fly(v, "rtl", interrupt=lambda veh: veh.in_air, delay_s=0.5, abort_timeout_s=1.0)
    assert log.outcome.abort_detail.endswith("; NOT yet landed (stopped watching)")
    assert not log.outcome.abort_confirmed

    v = FakeVehicle("ardupilot")

    def land_then_disarm() -> None:
        v.in_air = False
        v.landed.set(SimpleNamespace(name="ON_GROUND"))
        asyncio.get_running_loop().call_later(1.0, v._set_armed, False)

    v._touch_down = land_then_disarm  # type: ignore[method-assign]
    log, _ = fly(v, "land", interrupt=lambda veh: veh.in_air, delay_s=0.5)
    assert log.outcome.abort_confirmed and log.outcome.disarmed

    v = FakeVehicle("ardupilot")

    def disarm_unknown() -> None:  # disarmed, the landed state no longer known: not landed either
        v.landed.set(SimpleNamespace(name="UNKNOWN"))
        v._set_armed(False)

    v._touch_down = disarm_unknown  # type: ignore[method-assign]
    log, _ = fly(v, "rtl", interrupt=lambda veh: veh.in_air, delay_s=0.5, abort_timeout_s=1.0)
    assert log.outcome.abort_detail.endswith("; NOT yet landed (stopped watching)")
    assert not log.outcome.abort_confirmed


def _watched(current: int, total: int, end: int, texts: tuple[str, ...] = ()) -> SimpleNamespace:
    """What `_Watch.mission_ended` and `landed_early` read: the progress seen, the end item, texts."""
    outcome = SimpleNamespace(max_progress=(current, total), statustext=list(texts))
    return SimpleNamespace(log=SimpleNamespace(outcome=outcome), ref=SimpleNamespace(phase_seqs=(2, end)))


@pytest.mark.parametrize(
    ("current", "total", "end", "ended"),
    [
        (12, 12, 11, True),  # PX4: past the last item
        (13, 12, 11, True),  # past it, however far
        (13, 12, -1, True),  # ... with no end item known
        (1, 1, -1, True),  # a one-item mission done, no end item known
        (11, 12, 11, True),  # on its end item (RTL)
        (12, 13, 12, True),  # ArduCopter stays on its LAND item
        (12, 14, 11, True),  # past the end item, short of the last
        (1, 3, 1, True),  # an end item at seq 1 counts like any other
        (10, 12, 11, False),  # one short of the end item
        (11, 13, 12, False),
        (0, 5, 0, False),  # seq 0 is never an end item: not there yet
        (3, 12, -1, False),  # no end item known: only the last item ends it
        (0, 0, -1, False),  # no progress reported at all
        (0, 0, 0, False),
    ],
)
def test_the_mission_ends_at_its_end_item_or_past_its_last(
    current: int, total: int, end: int, ended: bool
) -> None:
    assert _Watch.mission_ended(_watched(current, total, end)) is ended  # type: ignore[arg-type]


def test_an_early_landing_names_the_first_failsafe_else_the_last_alarm() -> None:
    def early(current: int, total: int, *texts: str) -> str:
        return _Watch.landed_early(_watched(current, total, 11, texts))  # type: ignore[arg-type]

    before = "the vehicle landed at mission item 3 of 12, before its mission ended"
    failsafe = ("INFO: Armed", "WARNING: Battery Failsafe", "CRITICAL: PreArm: Battery failsafe")
    assert early(3, 12, *failsafe) == f"{before}; the vehicle said 'WARNING: Battery Failsafe'"
    alarms = (
        "CRITICAL: first alarm",
        "INFO: landing",
        "ALERT: second",
        "EMERGENCY: third: detail",
        "INFO: x",
    )
    assert early(3, 12, *alarms) == f"{before}; the vehicle said 'EMERGENCY: third: detail'"
    assert early(3, 12, "  CRITICAL: padded  ") == f"{before}; the vehicle said 'CRITICAL: padded'"
    assert early(3, 12, "INFO: Landing detected", "WARNING: not an alarm") == before
    assert early(0, 0) == "the vehicle landed with no mission progress reported, before its mission ended"
