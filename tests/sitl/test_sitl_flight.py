"""Flight model, mission execution, personality rules and link faults (raw pymavlink)."""

from __future__ import annotations

import itertools
import math
import time

from ports import claim_tcp_port
from pymavlink.dialects.v20 import ardupilotmega as mav
from sitl_testkit import HOME, Gcs, offset, upload

from sitl import SimConfig, SimVehicle
from sitl.flight_model import FlightModel, Path
from sitl.personality import Mode
from sitl.profile import plan, scurve

REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
MIS = mav.MAV_FRAME_MISSION
WP = mav.MAV_CMD_NAV_WAYPOINT
TAKEOFF = mav.MAV_CMD_NAV_TAKEOFF


def test_flight_model_flies_its_profile_and_wind_caps_ground_speed():
    """A path is flown exactly as its jerk-limited profile (PX4 defaults: 5 m/s, 3 m/s², 4 m/s³),
    never faster than the peak, ending at rest on the end point; a headwind caps the ground speed."""
    prof = plan(100.0, 0.0, 0.0, 5.0, scurve(3.0, 4.0), 4.0)
    assert abs(prof.length - 100.0) < 1e-6 and prof.cruise_speed == 5.0
    m = FlightModel()
    m.state.on_ground = False
    m.state.u = 10.0
    m.fly(Path((0.0, 0.0, 10.0), (0.0, 100.0, 10.0), prof))
    t, top = 0.0, 0.0
    while not m.idle:
        m.step(0.05, True)
        t += 0.05
        top = max(top, m.state.ground_speed)
        assert abs(m.state.e) < 1e-9 and abs(m.state.u - 10.0) < 1e-9  # on the line
    assert abs(t - prof.duration) < 0.06 and top <= 5.0 + 1e-9
    assert abs(m.state.n - 100.0) < 1e-6 and m.state.ground_speed < 1e-6
    assert abs(m.state.yaw) < 0.01  # heading north
    # 10 m/s headwind with a 12 m/s airspeed limit: only 2 m/s over the ground.
    w = FlightModel(wind_en=(0.0, -10.0))
    assert abs(w.ground_speed_cap(0.0, 1.0, 12.0) - 2.0) < 1e-9
    assert abs(w.ground_speed_cap(0.0, -1.0, 12.0) - 22.0) < 1e-9


def _arm_and_start(v: SimVehicle, gcs: Gcs) -> None:
    """Each autopilot's own path, once the vehicle's own checks pass (FACTS.md section 5): PX4
    arms in Hold and MISSION_START starts the mission; ArduCopter arms in GUIDED (its EKF must use
    GPS first, ~41.5 s sim) and MISSION_START switches to AUTO."""
    ardupilot = v.autopilot.p.name == "ardupilot"
    assert _wait(lambda: v.autopilot.arm_refusal(Mode.GUIDED if ardupilot else None) is None, 5.0)
    if ardupilot:
        assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 4).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.command(mav.MAV_CMD_MISSION_START, 0, 0).result == mav.MAV_RESULT_ACCEPTED


def _wait(pred, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.02)
    return False


def test_px4_mission_hold_speed_do_items_then_loiter(sim):
    v, gcs = sim(speedup=20)
    items = [
        (REL, TAKEOFF, 0, 0, 0, math.nan, *HOME[:2], 10),
        # DO items in frame 2: the real PX4 refuses them in any positional frame (FACTS.md 1a)
        (MIS, mav.MAV_CMD_DO_CHANGE_SPEED, 1, 10, -1, 0, 0, 0, 0),
        (REL, WP, 4.0, 0, 0, 0, *offset(100, 0), 10),  # hold 4 s
        (MIS, mav.MAV_CMD_IMAGE_START_CAPTURE, 0, 2, 0, 0, 0, 0, 0),
        (REL, WP, 0, 5.0, 0, 0, *offset(100, 100), 20),
    ]
    assert upload(gcs, items).type == mav.MAV_MISSION_ACCEPTED
    t_start = v.autopilot.t
    _arm_and_start(v, gcs)
    # The real PX4 re-sends the last reached seq at ~1 Hz sim and never reports the TAKEOFF item
    # (FACTS.md section 6): it publishes one reached seq per cycle, so a DO item done in the same
    # instant as the nav item before it hides that one (TAKEOFF 0 -> DO 1, WP 2 -> DO 3).
    # The first time each seq is reported:
    reached: dict[int, float] = {}
    while 4 not in reached:
        m = gcs.recv("MISSION_ITEM_REACHED", 10.0)
        assert m is not None, v.log_lines[-10:]
        reached.setdefault(m.seq, v.autopilot.t - t_start)
    assert list(reached) == [1, 3, 4], reached
    # 100 m at 10 m/s (DO_CHANGE_SPEED; 16.9 s with SIH's velocity-loop lag and the S-curve
    # ramps) plus the 4 s hold and PX4's 0.8 s stop dwell; at its default 5 m/s: 24.8 + 4.8 s.
    leg = reached[3] - reached[1]
    assert 19.0 < leg < 25.0, leg
    cur = gcs.recv("MISSION_CURRENT", 3.0, cond=lambda m: m.mission_state == mav.MISSION_STATE_COMPLETE)
    assert cur.seq == 4 and cur.total == 5
    time.sleep(0.3)
    ap = v.autopilot
    assert ap.armed and ap.mode == Mode.MISSION and not ap.model.state.on_ground  # loiters at the end
    assert abs(ap.model.state.u - 20) < 0.5
    ext = gcs.recv("EXTENDED_SYS_STATE")
    assert ext.landed_state == mav.MAV_LANDED_STATE_IN_AIR
    # RTL by command, then auto-disarm on the ground at home.
    assert gcs.command(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.recv("HEARTBEAT", 3.0, cond=lambda m: m.custom_mode == (4 << 16) | (5 << 24)) is not None
    assert _wait(lambda: not ap.armed, 15.0), v.log_lines[-10:]
    s = ap.model.state
    assert s.on_ground and math.hypot(s.e, s.n) < 1.0


def test_px4_rtl_item_lands_and_disarms(sim):
    v, gcs = sim(speedup=20)
    items = [
        (REL, WP, 0, 0, 0, 0, *offset(30, 0), 8),  # no takeoff item: PX4 climbs first
        (MIS, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0),
    ]
    assert upload(gcs, items).type == mav.MAV_MISSION_ACCEPTED
    _arm_and_start(v, gcs)
    assert _wait(lambda: not v.autopilot.armed, 15.0), v.log_lines[-10:]
    assert "reached 1" in v.autopilot.events and v.autopilot.model.state.on_ground
    assert "Disarmed by landing" in v.autopilot.events


def test_px4_rtl_during_the_takeoff_climb_lands_and_disarms(sim):
    """An RTL while the takeoff still climbs (Ctrl-C right after the start): the real PX4 SIH
    returns, lands and disarms by landing (probed: "RTL: land at destination", "Landing detected",
    "Disarmed by landing"); the bundled one kept the climb flag and stayed armed on the ground."""
    v, gcs = sim(speedup=20)
    items = [
        (REL, TAKEOFF, 0, 0, 0, math.nan, *HOME[:2], 20),
        (REL, WP, 0, 0, 0, 0, *offset(100, 0), 20),
    ]
    assert upload(gcs, items).type == mav.MAV_MISSION_ACCEPTED
    _arm_and_start(v, gcs)
    ap = v.autopilot
    assert _wait(lambda: ap.climbing and ap.model.state.u > 5, 10.0), v.log_lines[-10:]
    assert gcs.command(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == mav.MAV_RESULT_ACCEPTED
    assert _wait(lambda: not ap.armed, 20.0), v.log_lines[-10:]
    assert "Disarmed by landing" in ap.events and ap.model.state.on_ground


def test_ardupilot_rules(sim):
    v, gcs = sim(autopilot="ardupilot", speedup=1, prearm_s=3.0)
    gcs.mav.request_data_stream_send(1, 1, mav.MAV_DATA_STREAM_EXTENDED_STATUS, 4, 1)
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_FAILED
    # ArduCopter 4.7's refusal texts right after boot (FACTS.md section 5, readiness timeline;
    # here compressed into prearm_s, so which of the two depends on the moment)
    refusals = {e for e in v.autopilot.events if e.startswith("Arm: ")}
    assert refusals & {"Arm: System not initialised", "Arm: EKF attitude is bad"}, refusals
    sys_status = gcs.recv("SYS_STATUS")
    assert not sys_status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    assert gcs.recv(
        "SYS_STATUS", 3.0, cond=lambda m: m.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    )
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 17).result == mav.MAV_RESULT_ACCEPTED  # BRAKE
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_FAILED
    assert "Arm: BRAKE mode not armable" in v.autopilot.events
    hb = gcs.recv("HEARTBEAT", cond=lambda m: m.custom_mode == 17)
    assert hb.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    # AUTO on the ground with a mission that does not start with a takeoff is refused.
    dummy = (REL, WP, 0, 0, 0, 0, 0.0, 0.0, 0.0)
    upload(gcs, [dummy, (REL, WP, 0, 0, 0, 0, *offset(20, 0), 10)])
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 4).result == mav.MAV_RESULT_ACCEPTED  # GUIDED
    assert _wait(lambda: v.autopilot.arm_refusal() is None, 3.0)  # its EKF uses GPS (end of prearm_s)
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 3).result == mav.MAV_RESULT_FAILED
    assert "Auto: Missing Takeoff Cmd" in v.autopilot.events
    # GUIDED takeoff by command (param7 = relative altitude).
    assert gcs.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5).result == mav.MAV_RESULT_ACCEPTED
    assert _wait(lambda: v.autopilot.model.state.u > 4.5, 8.0)


def test_ardupilot_mission_auto_during_rtl_and_seq_back_to_zero(sim):
    v, gcs = sim(autopilot="ardupilot", speedup=20)
    gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_MISSION_CURRENT, 200_000)
    items = [
        (REL, WP, 0, 0, 0, 0, 0.0, 0.0, 0.0),
        (REL, TAKEOFF, 0, 0, 0, math.nan, 0.0, 0.0, 10),
        (REL, WP, 0, 0, 0, 0, *offset(40, 0), 10),
        (REL, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0),
    ]
    assert _wait(lambda: v.autopilot.home_set, 3.0)  # ArduCopter refuses uploads before it has home
    assert upload(gcs, items).type == mav.MAV_MISSION_ACCEPTED
    _arm_and_start(v, gcs)
    assert gcs.recv("MISSION_CURRENT", 10.0, cond=lambda m: m.seq == 3) is not None
    hb = gcs.recv("HEARTBEAT")
    assert hb.custom_mode == 3  # still AUTO while executing the RTL item
    assert _wait(lambda: not v.autopilot.armed, 15.0), v.log_lines[-10:]
    assert gcs.recv("MISSION_CURRENT", 3.0, cond=lambda m: m.seq == 0) is not None


def test_link_drop_silences_both_directions_then_resumes(sim):
    """The blackout is a wall-clock fault of the link (the link's own clock, `elapsed`); what the
    ground station sees is judged by the vehicle's clock in the messages, not by when this test's
    thread happens to look: nothing the vehicle sent in the blackout arrives (a gap in time_boot_ms
    as long as the blackout, at speed-up 1), a command sent in it is never answered, and the
    link comes back."""
    drop_at, drop_for = 0.8, 1.5
    v, gcs = sim(drop_at_s=drop_at, drop_for_s=drop_for)
    assert _wait(lambda: v.link.elapsed() >= drop_at + 0.05, 3.0)
    dropped_in = v.link.stats.dropped_in
    gcs.mav.command_long_send(
        1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0
    )
    sent_in_blackout = v.link.elapsed() < drop_at + drop_for
    got = gcs.drain(max(0.0, drop_at + drop_for - v.link.elapsed()) + 1.0)
    assert sent_in_blackout and v.link.stats.dropped_in > dropped_in
    assert not [m for m in got if m.get_type() == "COMMAND_ACK"]  # the command never reached it
    stamps = [m.time_boot_ms for m in got if hasattr(m, "time_boot_ms")]
    assert stamps and max(b - a for a, b in itertools.pairwise(stamps)) >= 1000 * (drop_for - 0.3)
    assert v.link.stats.dropped_out >= 1
    assert gcs.recv("HEARTBEAT", 3.0) is not None  # and it resumes


def test_loss_is_seeded_and_roughly_right(sim):
    """PX4 streams GLOBAL_POSITION_INT at 50 Hz of simulated time unasked (FACTS.md 3a): over
    2 s of the vehicle's own clock (time_boot_ms) about 100 are sent, and half of them lost."""
    v, gcs = sim(loss_pct=50, seed=3)
    first = last = gcs.recv("GLOBAL_POSITION_INT", 3.0)
    got = 0
    while last.time_boot_ms - first.time_boot_ms < 2000:
        last = gcs.recv("GLOBAL_POSITION_INT", 3.0)
        assert last is not None
        got += 1
    sent = (last.time_boot_ms - first.time_boot_ms) / 1000.0 * 50
    assert 0.3 <= got / sent <= 0.7, (got, sent)
    assert 0.4 <= v.link.stats.dropped_out / v.link.stats.sent <= 0.6


def test_gps_noise_seeded(sim):
    lats = []
    for _ in range(2):
        _v, gcs = sim(gps_noise_m=3.0, seed=42)
        pos = [gcs.recv("GLOBAL_POSITION_INT") for _ in range(5)]
        lats.append([p.lat for p in pos])
        spread = max(abs(p.lat - round(HOME[0] * 1e7)) for p in pos) * 1e-7 * 111_111
        assert 0.1 < spread < 15.0
    # Same seed, same error sequence (samples differ in time, so compare the first only loosely).
    assert abs(lats[0][0] - lats[1][0]) < 5


def test_tcp_server_transport():
    port = claim_tcp_port()
    v = SimVehicle(SimConfig(tcp_server=port, autopilot="ardupilot", speedup=20)).start()
    try:
        gcs = Gcs(f"tcp:127.0.0.1:{port}")
        assert gcs.recv("HEARTBEAT", 3.0).autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA
        assert _wait(lambda: v.autopilot.home_set, 3.0)  # ArduCopter sets home ~20 s sim after boot
        assert gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION).result == 0
        home = gcs.recv("HOME_POSITION", 3.0)
        assert home.latitude == round(v.config.home[0] * 1e7)
        gcs.close()
    finally:
        v.stop()


def test_latency_delays_round_trip(sim):
    _, gcs = sim(latency_ms=150)
    t0 = time.monotonic()
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack is not None and time.monotonic() - t0 >= 0.29
