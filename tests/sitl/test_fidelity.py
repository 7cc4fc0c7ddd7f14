"""The bundled vehicle against the real autopilots: the same questions, the same answers.

For each dialect one real SITL (../shared/sitl: PX4 SIH, ArduCopter) and one bundled vehicle
(`python -m sitl`) get exactly the same requests from the same raw pymavlink client
(`mavclient.Client`): what they stream unasked and after rate requests (rates per SIM second),
their readiness after boot, the tool's own fig5_nine exports uploaded and read back field by
field, the uploads each refuses, parameters, and two short flights (arming path, modes,
MISSION_CURRENT, MISSION_ITEM_REACHED, landed states and STATUSTEXT through the end of the
mission). Where the bundled vehicle does not match, `KNOWN` says exactly what differs and the
test asserts that difference, so a change on either side shows up.

The tests of one dialect share one pair of vehicles and run in file order. Skips, with the
reason `sitl.real.available` gives, when a build is absent.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from functools import partial
from typing import Any

import pytest
from fidelity_kit import (
    HOME,
    VARIANTS,
    Side,
    export,
    normal_texts,
    on_both,
    on_both_transfer,
    quiet,
    real_side,
    short_mission,
    sim_side,
    until,
)
from mavclient import FENCE, MISSION, Item, diff
from pymavlink.dialects.v20 import ardupilotmega as mav

from sitl import real
from sitl.personality import make_personality

KINDS = ("px4", "ardupilot")

#: The streams the tool asks for (gcs_planner.vehicle.connect), at 2 Hz in the rate test.
TOOL_STREAMS = {
    1: "SYS_STATUS", 24: "GPS_RAW_INT", 33: "GLOBAL_POSITION_INT", 42: "MISSION_CURRENT", 74: "VFR_HUD",
    147: "BATTERY_STATUS", 242: "HOME_POSITION", 245: "EXTENDED_SYS_STATE", 193: "EKF_STATUS_REPORT",
    253: "STATUSTEXT",
}  # fmt: skip

#: Where the bundled vehicle knowingly differs, per dialect; each entry is asserted as written.
KNOWN: dict[str, dict[str, Any]] = {
    "px4": {
        # A Python vehicle at speed-up 20 cannot stream ~420 messages per sim second: the streams
        # the tool does not use are capped (SimConfig.unused_stream_cap_hz); the set is the same.
        "capped_streams": {
            "ATTITUDE", "HIGHRES_IMU", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "ODOMETRY", "TIMESYNC",
            "ALTITUDE", "DISTANCE_SENSOR", "ATTITUDE_TARGET", "POSITION_TARGET_LOCAL_NED", "SERVO_OUTPUT_RAW",
        },
        "cap_hz": 2.0,
        # After landing from an RTL the real PX4 went back to AUTO.LOITER in 2 runs of 3 and to
        # AUTO.MISSION in 1 (FACTS section 4; its MISSION_CURRENT then ends with mission_mode 1);
        # the bundled one always goes to AUTO.LOITER.
        "after_landing_modes": {"AUTO.LOITER", "AUTO.MISSION"},
        # On a busy machine this UDP client misses some of the real PX4's STATUSTEXTs when several
        # come at once (seen: "Armed by external command", "Executing Mission", "Climb to 5.0
        # meters above home"; all arrive on a quiet run). PX4 logs every text it sends, so the
        # bundled vehicle's texts are compared with the real one's log, and what did arrive
        # must be an ordered part of it.
        "texts_may_be_lost": True,
        # Sent in the same sim instant, in either order on the real one (both orders seen in
        # its log); compared sorted.
        "same_moment": {"Landing detected", "Mission finished, landed"},
        "sensor_bits_vary": 0,
        # The real PX4's short flights vary from run to run far more than the bundled one's
        # (2026-12-16, 9 boots, each flying RTL then LAND as here; vehicle seconds, arm to
        # disarm): RTL 68-72 s, LAND 22-27.9 s (mean 24.4), bundled 73.0 and 26.4 s; mostly in
        # the land detector on SIH's +-1.5 m altitude noise (touchdown -> "Landing detected"
        # 3-6 s). Within 25 % of the real one's run. (Until this calibration the bundled LAND
        # flight took 30.75 s: its takeoff item was reached 2.5 s after levelling off, its
        # first leg crept from the hover, its LAND item flew to rest first; see sitl/px4.py.)
        "flight_tolerance": 0.25,
        # The parts before the end, each within what the real one spread over 6 flights:
        # arming -> takeoff reached 7.6-9.5 s (bundled 8.6), the 15 m leg to the 2 m radius
        # 5.7-6.2 s (bundled 5.65), and 6.50 s in a CI run of 2026-12-17 (two test workers beside
        # it; bundled 5.50): the real one reports the item reached with its next stream update.
        "phase_tolerance_s": {"takeoff_s": 1.5, "leg_s": 1.5},
        "may_halve": False,
        # The real PX4 queues MISSION_ITEM_REACHED and sends the newest from its next stream
        # update: the fly-through waypoint before an RTL item, done in the same instant, came
        # as [0, 2] in the helper's runs and as [0, 1, 2] in both loaded CI runs of 2026-12-16.
        # The bundled one sends the newest only ([0, 2]); the real one may add such an item.
        "reached_may_add_merged": True,
    },
    "ardupilot": {
        "capped_streams": set(),
        "cap_hz": None,
        "after_landing_modes": {"AUTO"},
        "texts_may_be_lost": False,
        "same_moment": set(),
        # SYS_STATUS: the real one reports MAV_SYS_STATUS_GEOFENCE enabled in some runs and not
        # in others (no fence, FENCE_ENABLE 0), and MAV_SYS_STATUS_LOGGING enabled in some runs
        # (0x5361fc2f) and not in others (0x5261fc2f), both disarmed at the same moment after
        # boot; the bundled one reports neither as enabled. Compared without them.
        "sensor_bits_vary": mav.MAV_SYS_STATUS_GEOFENCE | mav.MAV_SYS_STATUS_LOGGING,
        "flight_tolerance": 0.15,
        # 2 boots x RTL + LAND (2026-12-16): arming -> takeoff reached 8.0-8.25 s (bundled
        # 8.25-8.56), the leg 8.5 s (bundled 8.44-8.5); at 4 Hz telemetry each is +-0.25 s.
        "phase_tolerance_s": {"takeoff_s": 1.0, "leg_s": 1.0},
        "reached_may_add_merged": False,
        # With both vehicles and their clients busy on this 2-core machine, the real one sent one
        # of the requested streams at exactly half the rate in some runs (GPS_RAW_INT in one,
        # GLOBAL_POSITION_INT in another; all at 2.06 Hz in a quiet probe), most likely because
        # ArduPilot skips a message when its port's tx space is short (HAVE_PAYLOAD_SPACE) and
        # sends it at the next interval. The bundled one never runs short. Real: the asked rate
        # or half of it; once (CI, two test workers) EXTENDED_SYS_STATE did not come at all, and
        # at load 6.6 (other jobs beside the suite) neither it nor HOME_POSITION, the rest halved.
        "may_halve": True,
    },
}  # fmt: skip


@pytest.fixture(scope="module", params=KINDS)
def vehicles(request: pytest.FixtureRequest) -> Iterator[tuple[Side, Side]]:
    """(real, sim) of one dialect, both booted together, for the whole module."""
    kind = request.param
    why = real.available(kind)
    if why:
        pytest.skip(why)
    with real_side(kind) as r, sim_side(kind) as s:
        yield r, s


@pytest.fixture
def fresh(vehicles: tuple[Side, Side]) -> tuple[Side, Side]:
    """The pair exactly as it booted (the first tests: nothing has been asked yet)."""
    return vehicles


@pytest.fixture
def pair(vehicles: tuple[Side, Side]) -> tuple[Side, Side]:
    """The pair with PX4's unused high-rate streams stopped on both (see fidelity_kit.quiet)."""
    for side in vehicles:
        quiet(side)
    return vehicles


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= max(0.25 * max(a, b), 0.35)


# -- 1. what each sends unasked, at boot ---------------------------------------------------------


def test_unasked_telemetry(fresh: tuple[Side, Side]) -> None:
    """The same periodic message set; rates per sim second within 25 % (capped: at the cap)."""
    known = KNOWN[fresh[0].kind]
    (rr, _), (sr, _) = on_both(fresh, lambda side: side.client.rates(20.0))
    events = {"STATUSTEXT", "COMMAND_ACK", "PARAM_VALUE"}
    periodic_r = {k for k, hz in rr.items() if hz >= 0.2 and k not in events}
    periodic_s = {k for k, hz in sr.items() if hz >= 0.2 and k not in events}
    assert periodic_s == periodic_r, (sorted(periodic_s - periodic_r), sorted(periodic_r - periodic_s))
    for name in periodic_r:
        if name in known["capped_streams"]:
            capped = rr[name] > known["cap_hz"] * 1.5 and _close(sr[name], known["cap_hz"])
            assert capped, (name, rr[name], sr[name])
        else:
            assert _close(sr[name], rr[name]), (name, rr[name], sr[name])


def test_boot_heartbeat(fresh: tuple[Side, Side]) -> None:
    """base_mode, custom_mode and system_status of a booted, idle vehicle."""
    real_hb, sim_hb = (
        (m.type, m.autopilot, m.base_mode, m.custom_mode, m.system_status)
        for m in (side.client.heartbeat() for side in fresh)
    )
    assert sim_hb == real_hb


def test_readiness(fresh: tuple[Side, Side]) -> None:
    """SYS_STATUS sensor bits, EKF_STATUS_REPORT / ESTIMATOR_STATUS flags and when arming would
    pass. ArduCopter refuses to arm in GUIDED until its EKF uses GPS (~41.5 s sim; its PREARM bit
    follows the mode); PX4 is ready ~4.2 s after boot."""
    kind = fresh[0].kind
    prearm = mav.MAV_SYS_STATUS_PREARM_CHECK

    def ask(side: Side) -> dict[str, Any]:
        c = side.client
        for mid in (1, 193, 230):  # SYS_STATUS, EKF_STATUS_REPORT, ESTIMATOR_STATUS
            c.set_interval(mid, 2.0)
        out: dict[str, Any] = {}
        if kind == "ardupilot":
            assert c.sim < 38.0, "too late to see ArduCopter before it is ready"
            assert c.command(mav.MAV_CMD_DO_SET_MODE, 1, 4).result == mav.MAV_RESULT_ACCEPTED  # GUIDED
            i = c.mark()
            out["early_arm"] = c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result
            c.settle()
            out["refusal"] = [t for t in c.texts(i) if t.startswith("Arm: ")][-1:]
            ready = c.wait("SYS_STATUS", 60.0, lambda m: m.onboard_control_sensors_health & prearm)
            out["ready"], out["ready_t"] = ready is not None, c.sim
            c.sim_wait(1.5)
            ekf = [m.flags for m in c.since(0, "EKF_STATUS_REPORT")]
            out["ekf_flags"] = sorted(set(ekf), key=ekf.index)[-2:]
        else:
            c.sim_wait(3.0)
            out["estimator_flags"] = c.wait("ESTIMATOR_STATUS", 5.0).flags
        m = c.wait("SYS_STATUS", 5.0)
        bits = (
            m.onboard_control_sensors_present,
            m.onboard_control_sensors_enabled,
            m.onboard_control_sensors_health,
        )
        out["sensors"] = tuple(hex(v & ~KNOWN[kind]["sensor_bits_vary"]) for v in bits)
        return out

    r, s_ = on_both(fresh, ask)
    if kind == "ardupilot":
        assert abs(s_.pop("ready_t") - r.pop("ready_t")) <= 3.0
    assert s_ == r


# -- 2. rate requests ------------------------------------------------------------------------------


def test_mission_current_before_upload(pair: tuple[Side, Side]) -> None:
    """(seq, total, mission_state, mission_mode) with no mission, and the rate request's ACK
    (PX4 refuses a MISSION_CURRENT rate: FAILED)."""

    def ask(side: Side) -> tuple[int, ...]:
        ack = side.client.set_interval(42, 2.0).result
        m = side.client.wait("MISSION_CURRENT", 5.0)
        return ack, m.seq, m.total, m.mission_state, m.mission_mode

    got = on_both(pair, ask)
    assert got[1] == got[0]


def _is_interval_of(mid: int, m: Any) -> bool:
    return bool(m.message_id == mid)


def test_rate_requests(pair: tuple[Side, Side]) -> None:
    """SET_MESSAGE_INTERVAL for the tool's streams: the same ACKs, the same rates in sim time,
    GET_MESSAGE_INTERVAL and unknown ids answered alike."""

    def ask(side: Side) -> tuple[dict[int, int], dict[str, float], dict[Any, Any]]:
        c = side.client
        acks = {mid: c.set_interval(mid, 2.0).result for mid in TOOL_STREAMS}
        rates = c.rates(16.0)[0]
        intervals: dict[Any, Any] = {}
        for mid in TOOL_STREAMS:
            i = c.mark()
            ack = c.command(mav.MAV_CMD_GET_MESSAGE_INTERVAL, mid)
            mi = c.wait("MESSAGE_INTERVAL", 2.0, partial(_is_interval_of, mid), since=i)
            intervals[mid] = (ack.result, None if mi is None else mi.interval_us)
        intervals["unknown"] = c.set_interval(12345, 2.0).result
        return acks, rates, intervals

    (r_acks, r_rates, r_iv), (s_acks, s_rates, s_iv) = on_both(pair, ask)
    assert s_acks == r_acks
    may_halve = KNOWN[pair[0].kind]["may_halve"]
    starved: list[str] = []
    for name in TOOL_STREAMS.values():
        if name != "STATUSTEXT":
            real_hz, sim_hz = r_rates.get(name, 0.0), s_rates.get(name, 0.0)
            if may_halve and real_hz > 0 and _close(2 * real_hz, sim_hz) and _close(sim_hz, 2.0):
                continue  # the real one short of tx space (KNOWN)
            if may_halve and real_hz == 0.0 and _close(sim_hz, 2.0):
                starved.append(name)  # short of tx space for the whole window (KNOWN)
                continue
            assert _close(sim_hz, real_hz), (name, real_hz, sim_hz, r_rates, s_rates)
    # seen: one stream in CI with two workers, two at load 6.6 with other jobs beside it
    assert len(starved) <= 2, (starved, r_rates, s_rates)
    assert s_iv == r_iv


def test_interval_default_and_off(pair: tuple[Side, Side]) -> None:
    """Interval 0 (PX4: back to its default rate; ArduCopter: off, its default) and -1 (off)."""

    def ask(side: Side) -> tuple[float, bool]:
        c = side.client
        c.set_interval(74, 0)  # VFR_HUD: default
        c.set_interval(147, -1)  # BATTERY_STATUS: off
        rates = c.rates(8.0)[0]
        c.set_interval(74, 2.0)
        c.set_interval(147, 2.0)
        return rates.get("VFR_HUD", 0.0), rates.get("BATTERY_STATUS", 0.0) > 0

    (r_hud, r_bat), (s_hud, s_bat) = on_both(pair, ask)
    assert s_bat == r_bat and _close(s_hud, r_hud), ((r_hud, r_bat), (s_hud, s_bat))


def test_request_data_stream_all(pair: tuple[Side, Side]) -> None:
    """REQUEST_DATA_STREAM ALL at 2 Hz: ArduCopter starts its legacy streams, PX4 ignores it."""

    def ask(side: Side) -> set[str]:
        c = side.client
        before = {k for k, hz in c.rates(6.0)[0].items() if hz >= 0.2}
        c.mav.request_data_stream_send(c.sysid, 1, mav.MAV_DATA_STREAM_ALL, 2, 1)
        c.sim_wait(2.0)
        after = {k for k, hz in c.rates(8.0)[0].items() if hz >= 1.0}
        c.mav.request_data_stream_send(c.sysid, 1, mav.MAV_DATA_STREAM_ALL, 2, 0)
        c.sim_wait(2.0)
        return after - before

    sets = on_both(pair, ask)
    assert sets[1] == sets[0], (sorted(sets[1] - sets[0]), sorted(sets[0] - sets[1]))


# -- 3. missions: the tool's exports read back -----------------------------------------------------


def _ready_for_missions(pair: tuple[Side, Side]) -> None:
    """ArduCopter refuses uploads for the first seconds after boot and has no home slot yet."""
    on_both(pair, lambda side: side.client.sim_wait(max(0.0, 25.0 - side.client.sim)))


def _same_items(pair: tuple[Side, Side], real_items: list[Item] | None, sim_items: list[Item] | None) -> None:
    """Identical field by field. ArduCopter's seq 0 is home as each vehicle stored it last; the
    real one's home wanders with its EKF (seen: lon 1015011978 vs 1015012000 and z 12.0999994 vs
    12.1000004 between runs), so seq 0's x / y / z are checked against each vehicle's own
    HOME_POSITION (within a metre) instead of against each other."""
    assert real_items is not None and sim_items is not None
    if pair[0].kind == "ardupilot" and real_items and sim_items and real_items[0].mission_type == MISSION:
        for side, items in zip(pair, (real_items, sim_items), strict=True):
            i = side.client.mark()
            side.client.command(mav.MAV_CMD_REQUEST_MESSAGE, 242)
            home = side.client.wait("HOME_POSITION", 3.0, since=i)
            h = items[0]
            near = abs(h.x - home.latitude) <= 100 and abs(h.y - home.longitude) <= 100
            assert near and abs(h.z - home.altitude / 1000) < 0.1, (side.name, h, home)
        real_items = [dataclasses.replace(real_items[0], x=0, y=0, z=0.0), *real_items[1:]]
        sim_items = [dataclasses.replace(sim_items[0], x=0, y=0, z=0.0), *sim_items[1:]]
    assert diff(real_items, sim_items) == []


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_export_read_back_identical(pair: tuple[Side, Side], variant: str) -> None:
    """Upload the tool's export to both, download both: identical field by field, the same
    requests during the upload and the same texts."""
    _ready_for_missions(pair)
    items = export(pair[0].kind, variant)
    mtype = VARIANTS[variant][0]

    def ask(side: Side) -> tuple[Any, ...]:
        i = side.client.mark()
        res, requests = side.client.upload(items, mtype)
        downloaded = side.client.download(mtype)
        side.client.settle()
        return res, requests, normal_texts(side.client.texts(i)), downloaded

    (r_res, r_req, r_txt, r_items), (s_res, s_req, s_txt, s_items) = on_both_transfer(
        pair, ask, lambda out: out[:1]
    )
    assert r_res == mav.MAV_MISSION_ACCEPTED
    assert (s_res, s_req, s_txt) == (r_res, r_req, r_txt)
    _same_items(pair, r_items, s_items)


@pytest.mark.parametrize("sent", [1, 3], ids=["again", "ahead"])
def test_an_item_out_of_sequence(pair: tuple[Side, Side], sent: int) -> None:
    """Item 2 asked for, item `sent` answered (a late ground station's duplicate, or one ahead):
    ArduCopter says INVALID_SEQUENCE and goes on asking, PX4 asks again without a word; the same
    ACKs, texts and stored plan on both."""
    _ready_for_missions(pair)
    items = export(pair[0].kind, "default")

    def ask(side: Side) -> tuple[Any, ...]:
        i = side.client.mark()
        acks = side.client.upload_answering(items, MISSION, {2: sent})
        side.client.settle()
        return acks, normal_texts(side.client.texts(i)), side.client.download(MISSION)

    (r_acks, r_txt, r_items), (s_acks, s_txt, s_items) = on_both(pair, ask)
    # A late answer to a re-request can add an INVALID_SEQUENCE: which results, not how many.
    assert (sorted(set(s_acks)), s_acks[-1:], s_txt) == (sorted(set(r_acks)), r_acks[-1:], r_txt)
    assert r_acks[-1:] == [mav.MAV_MISSION_ACCEPTED]
    _same_items(pair, r_items, s_items)


def test_float_protocol_read_back(pair: tuple[Side, Side]) -> None:
    """MISSION_ITEM (float) up and MISSION_REQUEST down: the same requests, items and warnings
    (ArduCopter computes float coordinates in single precision)."""
    _ready_for_missions(pair)
    items = export(pair[0].kind, "default")

    def ask(side: Side) -> tuple[Any, ...]:
        i = side.client.mark()
        res, requests = side.client.upload(items, MISSION, use_int=False)
        downloaded = side.client.download(MISSION, use_int=False)
        side.client.settle()
        return res, requests, normal_texts(side.client.texts(i)), downloaded

    (r_res, r_req, r_txt, r_items), (s_res, s_req, s_txt, s_items) = on_both_transfer(
        pair, ask, lambda out: out[:1]
    )
    assert (s_res, s_req, s_txt) == (r_res, r_req, r_txt)
    _same_items(pair, r_items, s_items)


# -- 4. what each refuses --------------------------------------------------------------------------


def _renumber(items: list[Item]) -> list[Item]:
    return [dataclasses.replace(it, seq=k, current=int(k == 0)) for k, it in enumerate(items)]


def _polygon(n: int) -> list[Item]:
    lat, lon = round(HOME[0] * 1e7), round(HOME[1] * 1e7)
    angles = [2 * math.pi * k / n for k in range(n)]
    pts = [(lat + round(3000 * math.sin(a)), lon + round(3000 * math.cos(a))) for a in angles]
    return [
        Item(k, 0, 5001, int(k == 0), 0, float(n), 0, 0, 0, x, y, 0.0, FENCE) for k, (x, y) in enumerate(pts)
    ]


def _refusal_case(kind: str, case: str) -> tuple[int, list[Item]]:
    base = export(kind, "default")
    wp = next(i for i, it in enumerate(base) if it.command == 16 and it.seq > 0)

    def with_item(**changes: Any) -> list[Item]:
        out = list(base)
        out[wp] = dataclasses.replace(out[wp], **changes)
        return out

    cases: dict[str, tuple[int, list[Item]]] = {
        "nan-param1": (MISSION, with_item(param1=math.nan)),
        "nan-param4": (MISSION, with_item(param4=math.nan)),
        "unknown-command": (MISSION, with_item(command=9999)),
        "frame-99": (MISSION, with_item(frame=99)),
        "fence-too-many-items": (FENCE, _polygon((64 if kind == "px4" else 70) + 1)),
        # ArduCopter: 70 vertices are 4 + 562 + 1 = 567 bytes of fence storage (> 560): refused;
        # PX4: 64 vertices fit exactly.
        "fence-storage": (FENCE, _polygon(70 if kind == "ardupilot" else 64)),
        "fence-2-vertices": (FENCE, _renumber([*_polygon(2), *export(kind, "fence")])),
        "empty": (MISSION, []),
    }
    return cases[case]


@pytest.mark.parametrize(
    "case",
    ["nan-param1", "nan-param4", "unknown-command", "frame-99", "fence-too-many-items", "fence-storage",
     "fence-2-vertices", "empty"],
)  # fmt: skip
def test_upload_refusals(pair: tuple[Side, Side], case: str) -> None:
    """The same MAV_MISSION_RESULT, the same texts, and the previous plan kept after a refusal."""
    _ready_for_missions(pair)
    kind = pair[0].kind
    mtype, items = _refusal_case(kind, case)
    baseline = export(kind, "default" if mtype == MISSION else "fence")

    def ask(side: Side) -> tuple[Any, ...]:
        base_res, _ = side.client.upload(baseline, mtype)
        side.client.settle()  # its "Flight plan received" / "Fence Indexed OK" may follow the ACK
        i = side.client.mark()
        res, _ = side.client.upload(items, mtype)
        side.client.settle()
        return base_res, res, normal_texts(side.client.texts(i)), side.client.download(mtype)

    real, sim = on_both_transfer(pair, ask, lambda out: out[:2])
    assert real[0] == sim[0] == mav.MAV_MISSION_ACCEPTED  # the plan a refusal must keep
    (_, r_res, r_txt, r_items), (_, s_res, s_txt, s_items) = real, sim
    assert (s_res, s_txt) == (r_res, r_txt)
    _same_items(pair, r_items, s_items)


def test_clear_all_types(pair: tuple[Side, Side]) -> None:
    """MISSION_CLEAR_ALL per type and for MAV_MISSION_TYPE_ALL (ArduCopter: UNSUPPORTED)."""
    _ready_for_missions(pair)
    kind = pair[0].kind

    def ask(side: Side) -> tuple[Any, ...]:
        c = side.client
        c.upload(export(kind, "default"), MISSION)
        c.upload(export(kind, "fence"), FENCE)
        all_ = (
            c.clear(mav.MAV_MISSION_TYPE_ALL),
            len(c.download(MISSION) or []),
            len(c.download(FENCE) or []),
        )
        fence = (c.clear(FENCE), len(c.download(FENCE) or []))
        return all_ + fence + (c.clear(MISSION), len(c.download(MISSION) or []))

    real_got, sim_got = on_both(pair, ask)
    assert sim_got == real_got


# -- 5. parameters ---------------------------------------------------------------------------------

PARAMS = {
    "px4": [
        "MPC_XY_CRUISE",
        "MPC_ACC_HOR",
        "MPC_JERK_AUTO",
        "MPC_Z_V_AUTO_UP",
        "MPC_LAND_SPEED",
        "NAV_ACC_RAD",
        "RTL_RETURN_ALT",
        "COM_DISARM_LAND",
        "COM_DISARM_PRFLT",
        "MIS_TAKEOFF_ALT",
        "RTL_TYPE",
        "MAV_SYS_ID",
        "SYS_AUTOSTART",
    ],
    "ardupilot": [
        "WPNAV_SPEED",
        "WPNAV_ACCEL",
        "WPNAV_JERK",
        "WPNAV_SPEED_UP",
        "WPNAV_SPEED_DN",
        "WPNAV_RADIUS",
        "LAND_SPEED",
        "LAND_ALT_LOW",
        "RTL_ALT",
        "RTL_SPEED",
        "RTL_LOIT_TIME",
        "DISARM_DELAY",
        "MAV_SYSID",
    ],
}


def test_parameters(pair: tuple[Side, Side]) -> None:
    """The same wire value (PX4 integers byte-encoded in the float) and the same wire type."""

    def ask(side: Side) -> dict[str, Any]:
        vals = {}
        for name in PARAMS[side.kind]:
            m = side.client.param(name)
            vals[name] = None if m is None else (m.param_value, m.param_type)
        return vals

    real_got, sim_got = on_both(pair, ask)
    assert sim_got == real_got


# -- 6. arming and two short flights -------------------------------------------------------------


def _mode_name(kind: str, custom_mode: int) -> str:
    p = make_personality(kind)
    mode = p.mode_from_custom(custom_mode)
    return "?" if mode is None else p.mode_name(mode)


def test_arming_refusals(pair: tuple[Side, Side]) -> None:
    """Arming where the autopilot will not (ArduCopter in AUTO, PX4 in AUTO.LAND on the ground):
    the same result, texts and system_status."""
    kind = pair[0].kind

    def ask(side: Side) -> tuple[Any, ...]:
        c = side.client
        mode = (1, 3) if kind == "ardupilot" else (1, 4, 6)  # AUTO / AUTO.LAND, disarmed
        assert c.command(mav.MAV_CMD_DO_SET_MODE, *mode).result == mav.MAV_RESULT_ACCEPTED
        c.sim_wait(1.0)
        i = c.mark()
        ack = c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        c.settle()
        return ack.result, normal_texts(c.texts(i)), c.heartbeat().system_status

    real_got, sim_got = on_both(pair, ask)
    assert sim_got == real_got


def _fly(side: Side, items: list[Item], wall_s: float = 120.0) -> dict[str, Any]:
    """Upload, arm the autopilot's own way, fly to the disarm; record what it said."""
    c, kind = side.client, side.kind
    for mid, hz in ((42, 4.0), (245, 4.0), (33, 4.0)):
        c.set_interval(mid, hz)
    until(lambda: c.sim > 45.0 if kind == "ardupilot" else c.sim > 6.0, 60.0)
    c.command(mav.MAV_CMD_DO_SET_MODE, *((1, 4) if kind == "ardupilot" else (1, 4, 3)))  # GUIDED / Hold
    c.settle()
    assert c.upload(items, MISSION)[0] == mav.MAV_MISSION_ACCEPTED
    c.settle()
    i, log_mark = c.mark(), side.log_mark()
    if kind == "ardupilot":  # GUIDED, arm, MISSION_START at once (DISARM_DELAY runs in sim time)
        c.command(mav.MAV_CMD_DO_SET_MODE, 1, 4)
        arm = c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        start = c.command(mav.MAV_CMD_MISSION_START, 0, 0)
    else:  # AUTO.MISSION, then arming starts it
        c.command(mav.MAV_CMD_DO_SET_MODE, 1, 4, 4)
        arm, start = c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1), None

    def armed() -> bool:
        hbs = c.since(i, "HEARTBEAT")
        return bool(hbs) and bool(hbs[-1].base_mode & 128)

    took_off = until(armed, 10.0)
    landed = took_off and until(lambda: not armed(), wall_s)
    until(lambda: any(t.startswith("Disarm") for t in c.texts(i)), 5.0)  # PX4 queues texts
    c.settle()
    modes: list[tuple[str, bool, int]] = []
    mode_t: list[float] = []  # the sim time each entry of `modes` was first seen
    mcs: list[tuple[tuple[int, int, int], float]] = []
    reached: list[int] = []
    landed_states: list[int] = []
    with c.cv:
        window = [(sim_t, m) for _, sim_t, m in c.msgs[i:]]
    for sim_t, m in window:
        t = m.get_type()
        if t == "HEARTBEAT":
            key = (_mode_name(kind, m.custom_mode), bool(m.base_mode & 128), m.system_status)
            if not modes or modes[-1] != key:
                modes.append(key)
                mode_t.append(sim_t)
        elif t == "MISSION_CURRENT":
            mc = (m.seq, m.mission_state, m.mission_mode)
            # from the start of the mission on: what comes before depends on command timing
            if (mcs or m.mission_state == mav.MISSION_STATE_ACTIVE) and (not mcs or mcs[-1][0] != mc):
                mcs.append((mc, sim_t))
        elif t == "MISSION_ITEM_REACHED" and (not reached or reached[-1] != m.seq):
            reached.append(m.seq)
        elif t == "EXTENDED_SYS_STATE" and (not landed_states or landed_states[-1] != m.landed_state):
            landed_states.append(m.landed_state)
    armed_at = [s for s, m in window if m.get_type() == "HEARTBEAT" and m.base_mode & 128]
    reached_t: dict[int, float] = {}  # each item's first MISSION_ITEM_REACHED, from the arming
    for sim_t, m in window:
        if m.get_type() == "MISSION_ITEM_REACHED" and armed_at and sim_t >= armed_at[0]:
            reached_t.setdefault(m.seq, sim_t - armed_at[0])
    takeoff = next(it.seq for it in items if it.command == mav.MAV_CMD_NAV_TAKEOFF)
    after = sorted(t for seq, t in reached_t.items() if seq > takeoff)
    # A state that lasted less than a second of sim time is a transition seen or not by chance
    # (PX4 at its RTL item: (seq, COMPLETE, 1) briefly before (seq, COMPLETE, 2) in some runs).
    steady = [k for n, (k, t) in enumerate(mcs) if n == len(mcs) - 1 or mcs[n + 1][1] - t >= 1.0]
    return {
        "acks": (arm.result if arm else None, start.result if start else None),
        "modes": modes,
        "mode_t": mode_t,
        "mission_current": steady,
        "reached": sorted(set(reached), key=reached.index),
        "landed_states": landed_states,
        "texts": normal_texts(c.texts(i)),
        "logged_texts": normal_texts(side.logged_texts(log_mark)),
        # armed to disarmed in the vehicle's clock: from t0 it would also count the arming commands'
        # round trips, wall time that a loaded machine stretches (x the speed-up: 30 s against 23.6)
        "flight_s": armed_at[-1] - armed_at[0] if armed_at else 0.0,
        # arming -> the takeoff item reached; -> the waypoint after it reached (or the end item
        # reported with it)
        "takeoff_s": reached_t.get(takeoff),
        "leg_s": after[0] - reached_t[takeoff] if after and takeoff in reached_t else None,
        "landed": landed,
    }


def _subsequence(short: list[str], long: list[str]) -> bool:
    it = iter(long)
    return all(any(x == y for y in it) for x in short)


def _canonical(texts: list[str], same_moment: set[str]) -> list[str]:
    """Runs of adjacent texts that the autopilot sends in one instant, sorted."""
    out: list[str] = []
    run: list[str] = []
    for t in [*texts, None]:
        if t is not None and t.rstrip("\t") in same_moment:  # PX4's texts end with a tab
            run.append(t)
            continue
        out += sorted(run)
        run = []
        if t is not None:
            out.append(t)
    return out


def _phases(modes: list[tuple[str, bool, int]], times: list[float]) -> list[tuple[str, bool, int]]:
    """Each (mode, armed, system_status) in the order it first appears, the final one left out,
    and so is every state seen for less than 1.5 s of sim time: a state shorter than a heartbeat
    (1 Hz sim on both) is seen or not by chance (ArduCopter: GUIDED before the arm + start chain,
    armed on the ground between its landing and its disarm, 0.7-1.2 s on the real one)."""
    out: list[tuple[str, bool, int]] = []
    for k, m in enumerate(modes[:-1]):
        if times[k + 1] - times[k] >= 1.5 and m not in out:
            out.append(m)
    return out


def _compare_flight(kind: str, real_f: dict[str, Any], sim_f: dict[str, Any]) -> None:
    assert real_f["landed"] and sim_f["landed"], (real_f, sim_f)
    for key in ("acks", "landed_states"):
        assert sim_f[key] == real_f[key], f"{key}: sim {sim_f[key]} != real {real_f[key]}"
    sim_r, real_r = list(sim_f["reached"]), list(real_f["reached"])
    if sim_r != real_r and KNOWN[kind]["reached_may_add_merged"]:
        # each item only the real one reported was done together with the next (KNOWN)
        extra = [x for x in real_r if x not in sim_r]
        assert _subsequence(sim_r, real_r) and all(x + 1 in sim_r for x in extra), (sim_r, real_r)
    else:
        assert sim_r == real_r, f"reached: sim {sim_r} != real {real_r}"
    real_mc, sim_mc = real_f["mission_current"], sim_f["mission_current"]
    if (
        real_f["modes"][-1][0] == "AUTO.MISSION" != sim_f["modes"][-1][0]
        and real_mc
        and real_mc[-1][1:] == (mav.MISSION_STATE_COMPLETE, 1)
    ):
        # The real PX4 landed back in AUTO.MISSION (KNOWN after_landing_modes): in mission mode
        # its last MISSION_CURRENT says mission_mode 1.
        real_mc = real_mc[:-1]
    assert sim_mc == real_mc, f"mission_current: sim {sim_mc} != real {real_f['mission_current']}"
    same = KNOWN[kind]["same_moment"]
    sim_t, real_t, logged = (
        _canonical(f[k], same) for f, k in ((sim_f, "texts"), (real_f, "texts"), (real_f, "logged_texts"))
    )
    texts = f"texts: sim {sim_t} != real {real_t} (logged {logged})"
    if KNOWN[kind]["texts_may_be_lost"]:
        assert sim_t == logged, texts
        assert _subsequence(real_t, logged), texts
    else:
        assert sim_t == real_t, texts
    sim_phases, real_phases = (_phases(f["modes"], f["mode_t"]) for f in (sim_f, real_f))
    assert sim_phases == real_phases, (sim_f["modes"], sim_f["mode_t"], real_f["modes"], real_f["mode_t"])
    assert real_phases, real_f["modes"]  # at least the flight itself (armed, ACTIVE)
    after = KNOWN[kind]["after_landing_modes"]
    assert real_f["modes"][-1][0] in after and sim_f["modes"][-1][0] in after
    for phase, within in KNOWN[kind]["phase_tolerance_s"].items():
        real_s, sim_s = real_f[phase], sim_f[phase]
        assert real_s is not None and sim_s is not None, (phase, real_s, sim_s)
        assert abs(sim_s - real_s) <= within, f"{phase}: sim {sim_s:.2f} s, real {real_s:.2f} s"
    # A one-minute flight: mostly takeoff and landing, the parts with the largest constants.
    tolerance = KNOWN[kind]["flight_tolerance"]
    assert abs(sim_f["flight_s"] - real_f["flight_s"]) <= tolerance * real_f["flight_s"], (
        real_f["flight_s"],
        sim_f["flight_s"],
    )


def test_flight_rtl_end(pair: tuple[Side, Side]) -> None:
    """The arming path, the modes, MISSION_CURRENT, MISSION_ITEM_REACHED, the landed states and
    STATUSTEXT from arming to the disarm after an RTL item; the flight time within 15 % (PX4: 25 %,
    see KNOWN)."""
    kind = pair[0].kind
    real_f, sim_f = on_both(pair, lambda side: _fly(side, short_mission(kind, "rtl")))
    _compare_flight(kind, real_f, sim_f)


def test_flight_land_end(pair: tuple[Side, Side]) -> None:
    """The same through a LAND item (PX4 stays in mission mode; ArduCopter restarts the mission)."""
    kind = pair[0].kind
    real_f, sim_f = on_both(pair, lambda side: _fly(side, short_mission(kind, "land")))
    _compare_flight(kind, real_f, sim_f)


# -- 7. the bundled vehicle alone, where the real one cannot be asked ------------------------------


def test_sim_refuses_the_fence_that_hangs_arducopter() -> None:
    """A fence of exactly 561 bytes hangs the real ArduCopter 4.7 (PANIC: Fence corrupt); the
    bundled one refuses it with MAV_MISSION_ERROR, stays alive and logs what the real one does."""
    with sim_side("ardupilot") as s:
        s.client.sim_wait(25.0)
        lat, lon = round(HOME[0] * 1e7), round(HOME[1] * 1e7)

        def poly(n: int, cmd: int, first: int) -> list[Item]:
            return [
                Item(first + k, 0, cmd, 0, 0, float(n), 0, 0, 0, lat + 100 * k, lon + k % 2 * 100, 0.0, FENCE)
                for k in range(n)
            ]

        items = poly(34, 5001, 0) + poly(35, 5002, 34)  # 4 + 274 + 282 + 1 = 561 bytes
        res, _ = s.client.upload(items, FENCE)
        assert res == mav.MAV_MISSION_ERROR
        assert s.client.heartbeat() is not None
        assert until(lambda: "hangs here" in s.log(), 3.0), s.log()
        res, _ = s.client.upload(poly(34, 5001, 0) + poly(34, 5002, 34), FENCE)  # 553 bytes: fits
        assert res == mav.MAV_MISSION_ACCEPTED
