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
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from gcs_planner.errors import VehicleError
from gcs_planner.mission import Mission, MissionItem, mission_items_fence, mission_items_rally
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
    """Clear mission, fence and rally on the vehicle; True if the vehicle acknowledged."""
    ok = True
    try:
        await asyncio.wait_for(v.mission.clear_mission(), 10)
    except Exception:
        ok = False
    # not every autopilot clears the fence separately; the mission is what matters
    with contextlib.suppress(Exception):
        await asyncio.wait_for(v.geofence.clear_geofence(), 10)
    return ok


def _result_name(exc: BaseException) -> str:
    res = getattr(exc, "result", None)
    return getattr(res, "name", str(exc) or type(exc).__name__)


TRANSIENT = ("TIMEOUT", "timed out", "PROTOCOL_ERROR", "BUSY")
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


async def upload_once(
    v: Vehicle, mission: Mission, log: Callable[[str], None] = print, timeout_s: float = 60.0
) -> Verification:
    """Clear, upload mission + fence + rally, download, compare; on any failure clear, then raise."""
    if mission.dialect != v.autopilot:
        raise VehicleError(f"mission is for {mission.dialect} but the vehicle is {v.autopilot}")
    fence = mission_items_fence(mission)
    rally = mission_items_rally(mission)
    ver = Verification(False, len(mission.items), len(fence), len(rally))
    ardu = v.autopilot == "ardupilot"
    ver.home_slot = (
        "seq 0 is the vehicle's home (ArduPilot): its command and frame are compared" if ardu else "none"
    )
    step = "clearing the old mission"

    async def do(name: str, make: Callable[[], Awaitable[Any]]) -> Any:
        """One protocol step, repeated on a transient failure: every step is idempotent (a clear, a
        whole upload that replaces, a download), and on a lossy radio it is cheaper to repeat one
        than the whole transfer."""
        nonlocal step
        step = name
        for attempt in range(1, STEP_ATTEMPTS + 1):
            try:
                return await asyncio.wait_for(make(), timeout_s)
            except Exception as exc:
                why = (
                    f"timed out after {timeout_s:g} s" if isinstance(exc, TimeoutError) else _result_name(exc)
                )
                if attempt == STEP_ATTEMPTS or not any(k in why for k in TRANSIENT):
                    raise
                log(f"warning: {name}: {why}; retrying this step ({attempt + 1}/{STEP_ATTEMPTS})")
        raise AssertionError("unreachable")

    try:
        await do("clearing the old mission", v.mission.clear_mission)
        await do("uploading the mission", lambda: v.mission.upload_mission(to_mavsdk(mission.items)))
        if fence:
            await do("uploading the geofence", lambda: v.mission.upload_geofence(to_mavsdk(fence)))
        if rally:
            await do("uploading the rally points", lambda: v.mission.upload_rally_points(to_mavsdk(rally)))
        log(
            f"uploaded {len(mission.items)} mission items, {len(fence)} fence vertices, "
            f"{len(rally)} rally points"
        )
        got = await do("downloading the mission for verification", v.mission.download_mission)
        ver.mismatches = differences("mission", mission.items, got, v.autopilot)
        if fence:
            got_fence = await do("downloading the geofence for verification", v.mission.download_geofence)
            ver.mismatches += differences("fence", fence, got_fence, v.autopilot)
        if rally:
            got_rally = await do(
                "downloading the rally points for verification", v.mission.download_rallypoints
            )
            ver.mismatches += differences("rally", rally, got_rally, v.autopilot)
    except (Exception, asyncio.CancelledError) as exc:
        if isinstance(exc, TimeoutError):
            ver.error = f"{step}: timed out after {timeout_s:g} s"
        elif isinstance(exc, asyncio.CancelledError):
            ver.error = f"{step}: interrupted"
        else:
            ver.error = f"{step}: vehicle answered {_result_name(exc)}"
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
