"""End-to-end with MAVSDK 4 (native binding) as the GCS, both personalities, plus link faults."""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import FenceType, GeofenceAsync, GeofenceData, Point, Polygon
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync, MavlinkMessage
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync, MissionRawError, MissionRawResult
from mavsdk.asyncio.plugins.telemetry import LandedState, TelemetryAsync
from ports import claim_tcp_port, claim_udp_port
from sitl_testkit import HOME, offset

from gcs_planner.vehicle.transfer import STEP_ATTEMPTS
from sitl import SimConfig, SimVehicle

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


class Drone:
    def __init__(self, system: Any) -> None:
        self.system = system
        self.tel = TelemetryAsync(system)
        self.mission = MissionRawAsync(system)
        self.action = ActionAsync(system)
        self.fence = GeofenceAsync(system)


@asynccontextmanager
async def mavsdk_session(url: str, timeout_s: float = 5.0) -> AsyncIterator[Drone | None]:
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(url)
        system = await m.first_autopilot(timeout_s=timeout_s)
        yield None if system is None else Drone(system)


def run(coro: Any, timeout: float = 40.0) -> Any:
    return asyncio.run(asyncio.wait_for(coro, timeout))


def udp_vehicle(**kw: Any) -> tuple[SimVehicle, str]:
    port = claim_udp_port()
    kw.setdefault("home", HOME)
    v = SimVehicle(SimConfig(udp_target=("127.0.0.1", port), **kw)).start()
    return v, f"udpin://127.0.0.1:{port}"


def _item(seq: int, cmd: int, lat: float, lon: float, alt: float, p4: float = 0.0) -> MissionItem:
    return MissionItem(
        seq=seq, frame=6, command=cmd, current=int(seq == 0), autocontinue=1, param1=0.0, param2=0.0,
        param3=0.0, param4=p4, x=round(lat * 1e7), y=round(lon * 1e7), z=alt, mission_type=0,
    )  # fmt: skip


def plan(ardupilot: bool) -> list[MissionItem]:
    pts = [
        (22, *HOME[:2], 10.0, math.nan),
        (16, *offset(40, 0), 10.0, 0.0),
        (16, *offset(40, 40), 12.0, 0.0),
        (21, *HOME[:2], 0.0, 0.0),
    ]
    if ardupilot:
        pts.insert(0, (16, *HOME[:2], 0.0, 0.0))  # seq 0 is home on ArduPilot
    return [_item(i, c, la, lo, z, p4) for i, (c, la, lo, z, p4) in enumerate(pts)]


def held_by_arducopter(items: list[MissionItem]) -> list[MissionItem]:
    """What the real ArduCopter 4.7 gives back for these items (FACTS.md section 0, probes
    `frames` and `values` on ../shared/sitl): frame 6 is held as 3, NAV_TAKEOFF's param4 as 0
    and NAV_LAND's param4 as 1."""
    out = []
    for it in items:
        d = {k: getattr(it, k) for k in MISSION_ITEM_FIELDS}
        d["frame"] = {6: 3, 5: 0}.get(d["frame"], d["frame"])
        if it.command == 22:
            d["param4"] = 0.0
        elif it.command == 21:
            d["param4"] = 1.0
        out.append(MissionItem(**d))
    return out


MISSION_ITEM_FIELDS = (
    "seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4", "x", "y",
    "z", "mission_type",
)  # fmt: skip


def _same(a: MissionItem, b: MissionItem) -> bool:
    fa = (a.seq, a.frame, a.command, a.x, a.y, a.z, a.param1, a.param2, a.param3)
    fb = (b.seq, b.frame, b.command, b.x, b.y, b.z, b.param1, b.param2, b.param3)
    return fa == fb and (a.param4 == b.param4 or (math.isnan(a.param4) and math.isnan(b.param4)))


async def request_interval(d: Drone, msg_id: int, hz: float) -> None:
    fields = {
        "target_system": 1, "target_component": 1, "command": 511, "confirmation": 0,
        "param1": msg_id, "param2": 1e6 / hz, "param3": 0, "param4": 0, "param5": 0, "param6": 0, "param7": 0,
    }  # fmt: skip
    msg = MavlinkMessage(
        message_name="COMMAND_LONG", system_id=245, component_id=190, target_system_id=1,
        target_component_id=1, fields_json=json.dumps(fields),
    )  # fmt: skip
    await MavlinkDirectAsync(d.system).send_message(msg)


async def wait_health(d: Drone, timeout: float = 10.0) -> Any:
    deadline = time.monotonic() + timeout
    while True:
        h = await d.tel.health()
        if h.is_armable and h.is_global_position_ok and h.is_home_position_ok:
            return h
        assert time.monotonic() < deadline, vars(h)
        await asyncio.sleep(0.1)


async def fly(d: Drone, items: list[MissionItem], first_progress: int) -> list[tuple[int, int]]:
    progress: list[tuple[int, int]] = []

    async def watch() -> None:
        async for p in d.mission.subscribe_mission_progress():
            progress.append((p.current, p.total))

    task = asyncio.ensure_future(watch())
    await d.action.arm()
    await d.mission.start_mission()
    async for armed in d.tel.subscribe_armed():
        if not armed:
            break
    await asyncio.sleep(0.3)
    task.cancel()
    assert await d.tel.landed_state() == LandedState.ON_GROUND
    return progress


@pytest.mark.parametrize("ardupilot", [False, True], ids=["px4-udp", "ardupilot-tcp"])
def test_mavsdk_full_mission(ardupilot: bool):
    if ardupilot:
        port = claim_tcp_port()
        v = SimVehicle(SimConfig(home=HOME, autopilot="ardupilot", speedup=15, tcp_server=port)).start()
        url = f"tcpout://127.0.0.1:{port}"
    else:
        v, url = udp_vehicle(speedup=15)

    async def scenario() -> None:
        async with mavsdk_session(url) as d:
            assert d is not None
            if ardupilot:
                # ArduPilot sends nothing but HEARTBEAT until asked. MAVSDK does not ask for SYS_STATUS
                # on its own and set_rate_health() is UNSUPPORTED, so health stays false until the GCS
                # requests SYS_STATUS itself (here through mavlink_direct).
                await d.tel.set_rate_position(5.0)
                await request_interval(d, 1, 2.0)  # SYS_STATUS
            await wait_health(d)
            if ardupilot:
                # MAVSDK's health is green ~20 s sim before the real ArduCopter's EKF uses GPS
                # (~41.5 s sim; until then AUTO is refused: "requires position", FACTS.md section 5).
                # Wait for the vehicle's own state, as gcs_planner.vehicle.connect does.
                while v.autopilot.status.get("position") is not True:
                    await asyncio.sleep(0.1)
            items = plan(ardupilot)
            await d.mission.upload_mission(items)
            got = await d.mission.download_mission()
            assert len(got) == len(items)
            stored = held_by_arducopter(items) if ardupilot else items
            assert all(_same(a, b) for a, b in zip(got[1:], stored[1:], strict=True)), [vars(g) for g in got]
            if ardupilot:
                assert got[0].x == round(HOME[0] * 1e7) and got[0].frame == 0  # home, not what we sent
            else:
                assert _same(got[0], items[0])
            poly = Polygon(
                points=[
                    Point(*offset(n, e)) for n, e in ((200, 200), (-200, 200), (-200, -200), (200, -200))
                ],
                fence_type=FenceType.INCLUSION,
            )
            await d.fence.upload_geofence(GeofenceData(polygons=[poly], circles=[]))
            fence = await d.mission.download_geofence()
            assert len(fence) == 4 and {f.command for f in fence} == {5001}
            progress = await fly(d, items, 1 if ardupilot else 0)
            total = len(items)
            if ardupilot:
                # The real ArduCopter has no COMPLETE after a LAND item: MISSION_CURRENT stays on the
                # LAND item, and after the disarm its mission pointer resets to 1 (FACTS.md section 6).
                assert progress[-1] == (total - 1, total) or (1, total) in progress[-2:], progress
                assert (total - 1, total) in progress, progress
            else:
                assert (total, total) in progress, progress
            assert not v.autopilot.armed

    try:
        run(scenario())
    finally:
        v.stop()


def test_mavsdk_upload_survives_20pct_loss():
    """MAVSDK's own transfers against the simulator at 20 % loss both ways. A transfer MAVSDK gives
    up on (its retries exhausted: TIMEOUT, PROTOCOL_ERROR, BUSY) is started again, up to
    STEP_ATTEMPTS tries in all as gcs_planner.vehicle.transfer does: at this loss a single MAVSDK
    transfer fails now and then (two in a row once in a loaded CI run), and the simulator must
    recover for the next one."""
    v, url = udp_vehicle(loss_pct=20, seed=7)

    async def retried(make):
        transient = (MissionRawResult.TIMEOUT, MissionRawResult.PROTOCOL_ERROR, MissionRawResult.BUSY)
        for attempt in range(1, STEP_ATTEMPTS + 1):
            try:
                return await make()
            except MissionRawError as exc:
                assert exc.result in transient and attempt < STEP_ATTEMPTS, exc

    async def scenario() -> None:
        async with mavsdk_session(url) as d:
            assert d is not None
            items = plan(False) + [_item(i, 16, *offset(5.0 * i, 0), 10) for i in range(4, 10)]
            await retried(lambda: d.mission.upload_mission(items))
            got = await retried(d.mission.download_mission)
            assert len(got) == len(items)

    try:
        run(scenario())
        assert v.link.stats.dropped_in > 0 and v.link.stats.dropped_out > 0
        assert 1 <= v.missions.uploads_completed <= STEP_ATTEMPTS
    finally:
        v.stop()


def test_mavsdk_reject_upload_reports_error():
    v, url = udp_vehicle(reject_upload=-1)

    async def scenario() -> None:
        async with mavsdk_session(url) as d:
            assert d is not None
            with pytest.raises(MissionRawError) as e:
                await d.mission.upload_mission(plan(False))
            assert e.value.result == MissionRawResult.DENIED

    try:
        run(scenario())
    finally:
        v.stop()


def test_mavsdk_link_drop_then_resumes():
    v, url = udp_vehicle(drop_at_s=1.5, drop_for_s=4.0)

    async def scenario() -> list[bool]:
        states: list[bool] = []
        async with mavsdk_session(url) as d:
            assert d is not None
            async for c in d.system.is_connected_state():
                states.append(c)
                if states[-2:] == [False, True]:
                    break
            await d.mission.upload_mission(plan(False))  # the link works again
        return states

    try:
        states = run(scenario(), timeout=20)
        assert False in states and states[-1] is True
    finally:
        v.stop()


def test_mavsdk_no_vehicle_times_out():
    async def scenario() -> None:
        t0 = time.monotonic()
        async with mavsdk_session(f"udpin://127.0.0.1:{claim_udp_port()}", timeout_s=1.0) as d:
            assert d is None
        assert time.monotonic() - t0 < 5

    run(scenario())
