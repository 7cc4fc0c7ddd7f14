"""Upload a mission (and its geofence / rally points), read it back and compare item by item.

The rule: the vehicle never keeps a mission that differs from what the tool reports. Any failed
transfer or mismatch clears the vehicle's mission (all types) before VehicleError is raised.
A download must equal what the autopilot stores for what was sent (`stored.py`: the rewrites each
autopilot makes, measured on the real stacks), field by field: seq, frame, command, autocontinue,
mission_type, params 1-4 and z as float32 (NaN equals NaN), x/y as int32. ArduPilot's seq 0 is
the vehicle's own home; the planned-vs-vehicle home distance is `home_check`'s job.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from gcs_planner.errors import VehicleError
from gcs_planner.mission import Mission, MissionItem, mission_items_fence, mission_items_rally
from gcs_planner.mission.items import MISSION_TYPE_RALLY
from gcs_planner.vehicle.connect import Vehicle
from gcs_planner.vehicle.stored import COMPARED, differences


@dataclass
class Verification:
    ok: bool
    mission_items: int
    fence_items: int
    rally_items: int
    compared_fields: tuple[str, ...] = COMPARED
    home_slot: str = ""
    mismatches: list[str] = field(default_factory=list)
    error: str = ""
    cleared: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "mission_items": self.mission_items,
            "fence_items": self.fence_items,
            "rally_items": self.rally_items,
            "compared_fields": list(self.compared_fields),
            "home_slot": self.home_slot,
            "mismatches": self.mismatches,
            "error": self.error,
            "vehicle_mission_cleared": self.cleared,
        }


def to_mavsdk(items: Sequence[MissionItem]) -> list[Any]:
    from mavsdk.asyncio.plugins.mission_raw import MissionItem as RawItem

    return [
        RawItem(
            seq=it.seq,
            frame=it.frame,
            command=it.command,
            current=it.current,
            autocontinue=it.autocontinue,
            param1=it.param1,
            param2=it.param2,
            param3=it.param3,
            param4=it.param4,
            x=it.x_int,
            y=it.y_int,
            z=it.z,
            mission_type=it.mission_type,
        )
        for it in items
    ]


async def clear_all(v: Vehicle) -> bool:
    """Clear mission, fence and rally on the vehicle; True if the vehicle acknowledged the
    mission's clear (the one that matters: nothing is flown)."""
    ok = True
    try:
        await asyncio.wait_for(v.mission.clear_mission(), 10)
    except Exception:
        ok = False
    # not every autopilot clears the fence separately; the mission is what matters
    with contextlib.suppress(Exception):
        await asyncio.wait_for(v.geofence.clear_geofence(), 10)
    with contextlib.suppress(Exception):  # rally points steer an RTL: none may stay from a failed transfer
        await asyncio.wait_for(_clear_rally(v), 10)
    return ok


async def _clear_rally(v: Vehicle) -> None:
    """MISSION_CLEAR_ALL for the rally type (MAVSDK's mission_raw clears only the mission), sent
    only when the vehicle holds rally points or cannot say."""
    with contextlib.suppress(Exception):
        if not await asyncio.wait_for(v.mission.download_rallypoints(), 10):
            return
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkMessage

    fields = {"target_system": v.sysid, "target_component": 1, "mission_type": MISSION_TYPE_RALLY}
    msg = MavlinkMessage(
        message_name="MISSION_CLEAR_ALL",
        system_id=245,
        component_id=190,
        target_system_id=v.sysid,
        target_component_id=1,
        fields_json=json.dumps(fields),
    )
    await v.direct.send_message(msg)


def _result_name(exc: BaseException) -> str:
    res = getattr(exc, "result", None)
    return getattr(res, "name", str(exc) or type(exc).__name__)


#: Failures of the link, not refusals of the plan. INVALID_SEQUENCE: ArduCopter re-requests an
#: item after 1 s; when its request crosses our answer on a slow link, MAVSDK sends that item again
#: and ArduCopter answers the duplicate with INVALID_SEQUENCE (seen on the real SITL), which ends
#: MAVSDK's upload. A new upload starts again from MISSION_COUNT, which ArduCopter allows.
TRANSIENT = ("TIMEOUT", "timed out", "PROTOCOL_ERROR", "BUSY", "INVALID_SEQUENCE")
FENCE_FULL = ("TOO_MANY_MISSION_ITEMS", "NO_SPACE")
STEP_ATTEMPTS = 4  # tries of one transfer step on a transient failure (lossy link)


async def upload_and_verify(
    v: Vehicle,
    mission: Mission,
    log: Callable[[str], None] = print,
    timeout_s: float = 60.0,
    attempts: int = 3,
) -> Verification:
    """`upload_once`, retried from scratch when the failure looks like the link (lossy radio)."""
    for attempt in range(1, attempts + 1):
        try:
            return await upload_once(v, mission, log, timeout_s)
        except UploadFailed as exc:
            if attempt == attempts or not any(k in exc.verification.error for k in TRANSIENT):
                raise
            log(f"warning: {exc.verification.error}; retrying the whole transfer ({attempt + 1}/{attempts})")
    raise AssertionError("unreachable")


async def _step(
    name: str, make: Callable[[], Awaitable[Any]], log: Callable[[str], None], timeout_s: float
) -> Any:
    """One protocol step, repeated on a transient failure: every step is idempotent (a clear, a
    whole upload that replaces, a download), and on a lossy radio it is cheaper to repeat one than
    the whole transfer."""
    for attempt in range(1, STEP_ATTEMPTS + 1):
        try:
            return await asyncio.wait_for(make(), timeout_s)
        except Exception as exc:
            why = f"timed out after {timeout_s:g} s" if isinstance(exc, TimeoutError) else _result_name(exc)
            if attempt == STEP_ATTEMPTS or not any(k in why for k in TRANSIENT):
                raise
            log(f"warning: {name}: {why}; retrying this step ({attempt + 1}/{STEP_ATTEMPTS})")
    raise AssertionError("unreachable")


class _Steps:
    """The steps of one transfer, remembering which one is running (for the error line)."""

    def __init__(self, log: Callable[[str], None], timeout_s: float) -> None:
        self.log, self.timeout_s, self.name = log, timeout_s, ""

    async def __call__(self, name: str, make: Callable[[], Awaitable[Any]]) -> Any:
        self.name = name
        return await _step(name, make, self.log, self.timeout_s)


async def _held_differences(v: Vehicle, mission: Mission, do: _Steps) -> list[str]:
    fence = mission_items_fence(mission)
    rally = mission_items_rally(mission)
    got = await do("downloading the mission for verification", v.mission.download_mission)
    out = differences("mission", mission.items, got, v.autopilot)
    got_fence = await do("downloading the geofence for verification", v.mission.download_geofence)
    out += differences("fence", fence, got_fence, v.autopilot)
    if rally:
        got_rally = await do("downloading the rally points for verification", v.mission.download_rallypoints)
        out += differences("rally", rally, got_rally, v.autopilot)
    return out


async def verify_held(
    v: Vehicle, mission: Mission, log: Callable[[str], None] = print, timeout_s: float = 60.0
) -> list[str]:
    """What the vehicle holds now against `mission` (download only): one line per difference.
    Called again right before arming, so a mission another ground station changed after the
    upload is never flown."""
    return await _held_differences(v, mission, _Steps(log, timeout_s))


async def upload_once(
    v: Vehicle, mission: Mission, log: Callable[[str], None] = print, timeout_s: float = 60.0
) -> Verification:
    """Clear, upload mission + fence + rally, download, compare; on any failure clear, then raise."""
    if mission.dialect != v.autopilot:
        raise VehicleError(f"mission is for {mission.dialect} but the vehicle is {v.autopilot}")
    fence = mission_items_fence(mission)
    rally = mission_items_rally(mission)
    ver = Verification(False, len(mission.items), len(fence), len(rally))
    ver.home_slot = (
        "seq 0 is the vehicle's home (ArduPilot): its command and frame are compared"
        if v.autopilot == "ardupilot"
        else "none"
    )
    do = _Steps(log, timeout_s)
    do.name = "clearing the old mission"
    try:
        await do("clearing the old mission", v.mission.clear_mission)
        if not fence:  # an old fence would stay: the vehicle must hold none
            await do("clearing the old geofence", v.geofence.clear_geofence)
        await do("uploading the mission", lambda: v.mission.upload_mission(to_mavsdk(mission.items)))
        if fence:
            await do("uploading the geofence", lambda: v.mission.upload_geofence(to_mavsdk(fence)))
        if rally:
            await do("uploading the rally points", lambda: v.mission.upload_rally_points(to_mavsdk(rally)))
        log(
            f"uploaded {len(mission.items)} mission items, {len(fence)} fence items, "
            f"{len(rally)} rally points"
        )
        ver.mismatches = await _held_differences(v, mission, do)
    except (Exception, asyncio.CancelledError) as exc:
        if isinstance(exc, TimeoutError):
            ver.error = f"{do.name}: timed out after {timeout_s:g} s"
        elif isinstance(exc, asyncio.CancelledError):
            ver.error = f"{do.name}: interrupted"
        else:
            ver.error = f"{do.name}: vehicle answered {_result_name(exc)}"
            if do.name == "uploading the geofence" and any(k in ver.error for k in FENCE_FULL):
                ver.error += (
                    f" (its fence store holds fewer than the {len(fence)} items planned for "
                    f"{v.autopilot}; pass --no-fence to fly without the geofence)"
                )
        ver.cleared = await asyncio.shield(clear_all(v))
        if isinstance(exc, asyncio.CancelledError):
            raise
        raise UploadFailed(ver, f"{ver.error}; {_cleared_text(ver.cleared)}") from None
    if ver.mismatches:
        ver.error = f"verification failed: {ver.mismatches[0]}" + (
            f" (+{len(ver.mismatches) - 1} more)" if len(ver.mismatches) > 1 else ""
        )
        ver.cleared = await clear_all(v)
        raise UploadFailed(ver, f"{ver.error}; {_cleared_text(ver.cleared)}")
    ver.ok = True
    return ver


def _cleared_text(cleared: bool) -> str:
    if cleared:
        return "the vehicle's mission was cleared"
    return "clearing the vehicle's mission was NOT confirmed: do not fly it"


class UploadFailed(VehicleError):
    """Upload or verification failed; `verification` says how, for upload.json."""

    def __init__(self, verification: Verification, message: str):
        super().__init__(message)
        self.verification = verification
