"""Mission protocol details against a raw pymavlink GCS (both personalities)."""

from __future__ import annotations

import math
import time

from pymavlink.dialects.v20 import ardupilotmega as mav
from sitl_testkit import HOME, download, offset, upload

from sitl.mission_protocol import MissionTiming

REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
WP = mav.MAV_CMD_NAV_WAYPOINT
FENCE = mav.MAV_MISSION_TYPE_FENCE
RALLY = mav.MAV_MISSION_TYPE_RALLY
#: The real PX4 asks for the first item of a link's first upload with MISSION_REQUEST and switches
#: to MISSION_REQUEST_INT once a MISSION_ITEM_INT arrives (FACTS.md section 1a, probe tool_plans).
REQUESTS = ["MISSION_REQUEST", "MISSION_REQUEST_INT"]


def _mission(n: int = 3) -> list[tuple]:
    items = [(REL, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, *HOME[:2], 10.0)]
    for i in range(1, n):
        items.append((REL, WP, 0, 0, 0, 0, *offset(20.0 * i, 0.0), 10.0 + i))
    return items


def test_upload_download_roundtrip_int(sim):
    _, gcs = sim()
    items = _mission(4)
    assert upload(gcs, items).type == mav.MAV_MISSION_ACCEPTED
    got = download(gcs)
    assert [m.command for m in got] == [it[1] for it in items]
    assert [m.x for m in got] == [round(it[6] * 1e7) for it in items]
    assert math.isnan(got[0].param4) and got[3].z == 13.0


def test_float_mission_item_accepted_and_mission_request_answered(sim):
    _, gcs = sim()
    items = _mission(2)
    gcs.mav.mission_count_send(1, 1, 2, 0)
    req = gcs.recv(REQUESTS)
    assert req.get_type() == "MISSION_REQUEST" and req.seq == 0  # nothing INT seen on this link yet
    # Answer with the deprecated float MISSION_ITEM: the vehicle must accept it and stay with MISSION_REQUEST.
    _, cmd, p1, p2, p3, p4, lat, lon, alt = items[0]
    gcs.mav.mission_item_send(1, 1, 0, 3, cmd, 1, 1, p1, p2, p3, p4, lat, lon, alt, 0)
    req = gcs.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT"])
    assert req.get_type() == "MISSION_REQUEST" and req.seq == 1
    _frame, cmd, p1, p2, p3, p4, lat, lon, alt = items[1]
    gcs.mav.mission_item_send(1, 1, 1, 3, cmd, 0, 1, p1, p2, p3, p4, lat, lon, alt, 0)
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED
    got = download(gcs, use_int=False)
    assert got[1].get_type() == "MISSION_ITEM"
    assert abs(got[1].x - lat) < 1e-6 and abs(got[1].y - lon) < 1e-6


def test_request_retransmitted_on_timeout_then_gives_up(sim):
    """The retry timer is the link's (wall-clock, mission_protocol's docstring): what is pinned is
    the count and that the vehicle gives up no earlier than four retry periods after the count
    (a bound a loaded machine cannot break: it only makes things later), not how much later."""
    _, gcs = sim(mission_timing=MissionTiming(retry_s=0.2, retries=3))
    t0 = time.monotonic()
    gcs.mav.mission_count_send(1, 1, 2, 0)
    seen = []
    while True:
        m = gcs.recv([*REQUESTS, "MISSION_ACK"], 3.0)
        assert m is not None
        if m.get_type() == "MISSION_ACK":
            break
        seen.append(m.seq)
    assert seen == [0, 0, 0, 0]  # first request + 3 retries, never answered
    assert m.type == mav.MAV_MISSION_OPERATION_CANCELLED
    assert time.monotonic() - t0 >= 4 * 0.2
    assert download(gcs) == []  # nothing committed


def test_lost_item_rerequested_and_upload_completes(sim):
    _, gcs = sim(mission_timing=MissionTiming(retry_s=0.2, retries=5))
    items = _mission(3)
    gcs.mav.mission_count_send(1, 1, 3, 0)
    answered_once = False
    while True:
        m = gcs.recv([*REQUESTS, "MISSION_ACK"], 3.0)
        if m.get_type() == "MISSION_ACK":
            break
        if m.seq == 1 and not answered_once:
            answered_once = True  # pretend our item 1 was lost: don't answer, expect a re-request
            continue
        frame, cmd, p1, p2, p3, p4, lat, lon, alt = items[m.seq]
        gcs.mav.mission_item_int_send(
            1, 1, m.seq, frame, cmd, 0, 1, p1, p2, p3, p4, round(lat * 1e7), round(lon * 1e7), alt, 0
        )
    assert m.type == mav.MAV_MISSION_ACCEPTED
    assert len(download(gcs)) == 3


def test_wrong_sequence_is_ignored_and_expected_rerequested(sim):
    _, gcs = sim()
    gcs.mav.mission_count_send(1, 1, 2, 0)
    assert gcs.recv(REQUESTS).seq == 0
    gcs.mav.mission_item_int_send(1, 1, 1, REL, WP, 0, 1, 0, 0, 0, 0, 1, 1, 10, 0)
    again = gcs.recv([*REQUESTS, "MISSION_ACK"])
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 0


def test_final_ack_repeated_when_last_item_resent(sim):
    _, gcs = sim()
    assert upload(gcs, _mission(2)).type == mav.MAV_MISSION_ACCEPTED
    lat, lon = offset(20, 0)
    gcs.mav.mission_item_int_send(
        1, 1, 1, REL, WP, 0, 1, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 11, 0
    )
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED


def test_fence_rally_mission_are_separate_stores_and_clear_per_type(sim):
    _, gcs = sim()
    fence = [
        (mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, 3, 0, 0, 0, *offset(n, e), 0)
        for n, e in ((100, 100), (-100, 100), (-100, -100))
    ]
    rally = [(REL, mav.MAV_CMD_NAV_RALLY_POINT, 0, 0, 0, 0, *offset(30, 30), 20)]
    assert upload(gcs, _mission(3)).type == mav.MAV_MISSION_ACCEPTED
    assert upload(gcs, fence, FENCE).mission_type == FENCE
    assert upload(gcs, rally, RALLY).type == mav.MAV_MISSION_ACCEPTED
    assert (len(download(gcs)), len(download(gcs, FENCE)), len(download(gcs, RALLY))) == (3, 3, 1)
    assert download(gcs, FENCE)[0].command == mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    gcs.mav.mission_clear_all_send(1, 1, FENCE)
    ack = gcs.recv("MISSION_ACK")
    assert ack.type == mav.MAV_MISSION_ACCEPTED and ack.mission_type == FENCE
    assert (len(download(gcs)), len(download(gcs, FENCE)), len(download(gcs, RALLY))) == (3, 0, 1)
    gcs.mav.mission_clear_all_send(1, 1, mav.MAV_MISSION_TYPE_ALL)
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED
    assert (len(download(gcs)), len(download(gcs, RALLY))) == (0, 0)


def test_count_zero_clears_and_out_of_range_request_rejected(sim):
    _, gcs = sim()
    assert upload(gcs, _mission(2)).type == mav.MAV_MISSION_ACCEPTED
    assert upload(gcs, []).type == mav.MAV_MISSION_ACCEPTED
    gcs.mav.mission_request_int_send(1, 1, 5, 0)
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_INVALID_SEQUENCE


def test_failed_upload_keeps_previous_mission(sim):
    _, gcs = sim()
    assert upload(gcs, _mission(3)).type == mav.MAV_MISSION_ACCEPTED
    gcs.mav.mission_count_send(1, 1, 5, 0)
    assert gcs.recv("MISSION_REQUEST_INT").seq == 0
    gcs.mav.mission_ack_send(1, 1, mav.MAV_MISSION_OPERATION_CANCELLED, 0)  # GCS cancels
    time.sleep(0.5)
    assert len(download(gcs)) == 3


def test_reject_upload_count_then_accepts(sim):
    _, gcs = sim(reject_upload=1)
    assert upload(gcs, _mission(2)).type == mav.MAV_MISSION_DENIED
    assert upload(gcs, _mission(2)).type == mav.MAV_MISSION_ACCEPTED


def test_corrupt_download_changes_one_latitude(sim):
    _, gcs = sim(corrupt_download=True)
    items = _mission(4)
    upload(gcs, items)
    got = download(gcs)
    diffs = [i for i, (m, it) in enumerate(zip(got, items, strict=True)) if m.x != round(it[6] * 1e7)]
    assert diffs == [3]
    assert all(m.y == round(it[7] * 1e7) for m, it in zip(got, items, strict=True))


def test_mission_set_current_and_mission_current(sim):
    _, gcs = sim()
    upload(gcs, _mission(4))
    gcs.mav.mission_set_current_send(1, 1, 2)
    assert gcs.recv("MISSION_CURRENT", 3.0, cond=lambda m: m.seq == 2) is not None
    ack = gcs.command(mav.MAV_CMD_DO_SET_MISSION_CURRENT, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    cur = gcs.recv("MISSION_CURRENT", 3.0, cond=lambda m: m.seq == 1)
    assert cur.total == 4 and cur.mission_state == mav.MISSION_STATE_NOT_STARTED
    assert gcs.command(mav.MAV_CMD_DO_SET_MISSION_CURRENT, 9).result == mav.MAV_RESULT_DENIED


# -- ArduPilot personality -------------------------------------------------------------------------


def test_ardupilot_home_at_seq0_and_nan_rejected(sim):
    _, gcs = sim(autopilot="ardupilot", speedup=20)
    # The real ArduCopter has no home slot (a download gives count 0) until its EKF sets the
    # origin, ~20 s sim after boot; then seq 0 is home as it has it: 12.1 m for a 12.0 m home
    # (FACTS.md section 1b, probes home_slot_boot / home_slot_upload).
    deadline = time.monotonic() + 5.0
    while not (got := download(gcs)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert len(got) == 1 and got[0].frame == mav.MAV_FRAME_GLOBAL
    assert got[0].x == round(HOME[0] * 1e7) and abs(got[0].z - HOME[2]) < 0.15
    dummy = (REL, WP, 0, 0, 0, 0, 0.0, 0.0, 0.0)
    items = [dummy, *_mission(3)]  # TAKEOFF with NaN param4 is allowed
    assert upload(gcs, items).type == mav.MAV_MISSION_ACCEPTED
    got = download(gcs)
    assert len(got) == 4 and got[0].x == round(HOME[0] * 1e7)  # seq 0 overwritten with home
    bad = [dummy, (REL, WP, 0, math.nan, 0, 0, *offset(10, 0), 10)]
    assert upload(gcs, bad).type == mav.MAV_MISSION_INVALID_PARAM2
    assert len(download(gcs)) == 4


def test_ardupilot_streams_only_when_requested(sim):
    _, gcs = sim(autopilot="ardupilot")
    kinds = {m.get_type() for m in gcs.drain(1.2)}
    # Unasked, the real ArduCopter sends HEARTBEAT, TIMESYNC (0.1 Hz sim), its boot STATUSTEXTs
    # and HOME_POSITION when home changes; no telemetry stream (FACTS.md section 3a).
    assert kinds <= {"HEARTBEAT", "HOME_POSITION", "TIMESYNC", "STATUSTEXT"}, kinds
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 100_000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.mav.request_data_stream_send(1, 1, mav.MAV_DATA_STREAM_EXTENDED_STATUS, 4, 1)
    msgs = gcs.drain(1.0)
    n_pos = sum(m.get_type() == "GLOBAL_POSITION_INT" for m in msgs)
    assert 6 <= n_pos <= 13
    assert any(m.get_type() == "SYS_STATUS" for m in msgs)
    assert any(m.get_type() == "MISSION_CURRENT" for m in msgs)


def test_message_interval_and_request_message(sim):
    _, gcs = sim()
    gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 20_000)
    gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, -1)
    msgs = gcs.drain(1.0)
    n_att = sum(m.get_type() == "ATTITUDE" for m in msgs)
    assert n_att >= 35, n_att
    assert not any(m.get_type() == "GLOBAL_POSITION_INT" for m in msgs)
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    ver = gcs.recv("AUTOPILOT_VERSION")
    for cap in (
        mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
        mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY,
        mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT,
    ):
        assert ver.capabilities & cap
    assert gcs.command(31337).result == mav.MAV_RESULT_UNSUPPORTED


def test_params_read_set_and_list(sim):
    import struct

    _, gcs = sim()
    gcs.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 7.5, mav.MAV_PARAM_TYPE_REAL32)
    assert gcs.recv("PARAM_VALUE").param_value == 7.5
    gcs.mav.param_request_read_send(1, 1, b"SYS_AUTOSTART", -1)
    v = gcs.recv("PARAM_VALUE")
    assert v.param_type == mav.MAV_PARAM_TYPE_INT32
    # PX4 bytewise encoding; 10040 is the SIH quadrotor airframe the real PX4 SITL boots
    assert struct.unpack("<i", struct.pack("<f", v.param_value))[0] == 10040
    gcs.mav.param_request_list_send(1, 1)
    names = {m.param_id for m in gcs.drain(1.0) if m.get_type() == "PARAM_VALUE"}
    assert {"MIS_TAKEOFF_ALT", "MPC_XY_CRUISE", "NAV_ACC_RAD"} <= names


def test_heartbeat_px4_encoding(sim):
    _, gcs = sim()
    hb = gcs.recv("HEARTBEAT")
    assert hb.autopilot == mav.MAV_AUTOPILOT_PX4 and hb.type == mav.MAV_TYPE_QUADROTOR
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode == (4 << 16) | (3 << 24)  # AUTO / LOITER (Hold)
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 3, 0).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.recv("HEARTBEAT", cond=lambda m: m.custom_mode == 3 << 16) is not None
    # The real PX4 accepts AUTO.MISSION with an empty mission (FACTS.md section 5)
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 4, 4).result == mav.MAV_RESULT_ACCEPTED
