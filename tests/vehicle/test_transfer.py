"""Upload + read-back against a fake vehicle: one corruption per compared field and per mission
type (mission, fence, rally), on both dialects, each failing the verification and ending with the
vehicle cleared; Ctrl-C during the upload clears it too and commands no mode.
"""

from __future__ import annotations

import asyncio
import dataclasses
import math
import os
import signal

import pytest
from fakevehicle import FIELDS, FakeVehicle
from missionkit import sample_route

from gcs_planner.mission import MissionOptions, build_mission
from gcs_planner.mission.items import RallyPoint
from gcs_planner.vehicle.transfer import UploadFailed, upload_and_verify, verify_held

KINDS = {0: "mission", 1: "fence", 2: "rally"}


def mission(dialect: str):
    m = build_mission(sample_route(), MissionOptions(), dialect)  # type: ignore[arg-type]
    assert m.fence and any(not z.inclusion for z in m.fence)
    return dataclasses.replace(m, rally=(RallyPoint(m.home_lat + 1e-4, m.home_lon, 20.0), RallyPoint(
        m.home_lat, m.home_lon + 1e-4, 25.0)))  # fmt: skip


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, 30))


def held(v: FakeVehicle) -> dict[str, int]:
    return {KINDS[t]: len(items) for t, items in v.mission.store.items()}


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_a_clean_transfer_verifies(dialect: str) -> None:
    v = FakeVehicle(dialect)
    m = mission(dialect)
    ver = run(upload_and_verify(v, m, lambda _s: None))  # type: ignore[arg-type]
    assert ver.ok and ver.mismatches == [] and not ver.cleared
    assert held(v) == {"mission": len(m.items), "fence": ver.fence_items, "rally": 2}
    assert ver.rally_items == 2 and ver.fence_items > 4
    assert run(verify_held(v, m, lambda _s: None)) == []  # type: ignore[arg-type]


def corrupted(value: float | int, name: str) -> float | int:
    if name in ("param1", "param2", "param3", "param4", "z"):
        return float(value) + 1.0 if math.isfinite(float(value)) else 1.0
    return int(value) + 1


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
@pytest.mark.parametrize("mtype", [0, 1, 2])
@pytest.mark.parametrize("name", FIELDS)
def test_one_corrupted_field_fails_and_clears(dialect: str, mtype: int, name: str) -> None:
    v = FakeVehicle(dialect)
    m = mission(dialect)
    k = 1  # not ArduCopter's home slot (seq 0 of the mission), which the vehicle owns

    def corrupt(t: int, got: list) -> None:
        if t == mtype:
            setattr(got[k], name, corrupted(getattr(got[k], name), name))

    v.mission.corrupt = corrupt
    log: list[str] = []
    with pytest.raises(UploadFailed) as err:
        run(upload_and_verify(v, m, log.append))  # type: ignore[arg-type]
    ver = err.value.verification
    assert not ver.ok and ver.cleared
    assert ver.mismatches and ver.mismatches[0].startswith(f"{KINDS[mtype]} item {k}: {name}"), ver.mismatches
    assert str(err.value).startswith(f"verification failed: {KINDS[mtype]} item {k}: {name}")
    assert str(err.value).endswith("the vehicle's mission was cleared")
    assert held(v) == {"mission": 0, "fence": 0, "rally": 0}, v.mission.calls
    assert (
        "upload_mission" in v.mission.calls and v.mission.calls.count("clear_mission") == 2
    )  # before, after


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
@pytest.mark.parametrize("mtype", [0, 1, 2])
def test_a_missing_or_extra_item_fails_and_clears(dialect: str, mtype: int) -> None:
    for change in ("drop", "add"):
        v = FakeVehicle(dialect)

        def corrupt(t: int, got: list, change=change) -> None:
            if t == mtype:
                if change == "drop":
                    got.pop()
                else:
                    got.append(got[-1])

        v.mission.corrupt = corrupt
        with pytest.raises(UploadFailed, match=f"verification failed: {KINDS[mtype]}: sent"):
            run(upload_and_verify(v, mission(dialect), lambda _s: None))  # type: ignore[arg-type]
        assert held(v) == {"mission": 0, "fence": 0, "rally": 0}


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_a_refused_step_clears(dialect: str) -> None:
    for step in ("upload_geofence", "upload_rally_points", "download_geofence", "download_rallypoints"):
        v = FakeVehicle(dialect)
        v.mission.fail[step] = "DENIED"
        with pytest.raises(UploadFailed, match="vehicle answered DENIED; the vehicle's mission was cleared"):
            run(upload_and_verify(v, mission(dialect), lambda _s: None))  # type: ignore[arg-type]
        assert held(v) == {"mission": 0, "fence": 0, "rally": 0}, (step, v.mission.calls)


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_ctrl_c_during_the_upload_clears_and_commands_no_mode(dialect: str) -> None:
    """A real SIGINT while the fence upload hangs: asyncio.run cancels, the tool clears the
    vehicle (the vehicle stands on the ground: no mode is commanded) and the interrupt goes on."""
    v = FakeVehicle(dialect)
    v.mission.hang.add("upload_geofence")

    async def upload() -> None:
        asyncio.get_running_loop().call_later(0.2, os.kill, os.getpid(), signal.SIGINT)
        await upload_and_verify(v, mission(dialect), lambda _s: None)  # type: ignore[arg-type]

    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # else asyncio.run takes no Ctrl-C
    with pytest.raises(KeyboardInterrupt):
        asyncio.run(asyncio.wait_for(upload(), 30))  # a Ctrl-C lost somewhere fails, it does not hang
    assert held(v) == {"mission": 0, "fence": 0, "rally": 0}, v.mission.calls
    after = v.mission.calls[v.mission.calls.index("upload_geofence") + 1 :]
    assert after[:2] == ["clear_mission", "clear_geofence"], v.mission.calls
    assert v.modes == [] and v.commands == []


# -- retries, messages and the rally clear ------------------------------------------------------


@pytest.mark.parametrize(
    ("kind", "step", "what", "failure", "times"),
    [
        ("px4", "upload_geofence", "geofence", "TIMEOUT", 3),
        # ArduCopter's answer to a duplicate item on a slow link: repeated, not given up
        ("ardupilot", "upload_mission", "mission", "INVALID_SEQUENCE", 1),
    ],
)
def test_a_transient_step_failure_repeats_the_step(
    kind: str, step: str, what: str, failure: str, times: int
) -> None:
    v = FakeVehicle(kind)
    v.mission.fail[step] = failure
    v.mission.fail_times[step] = times
    log: list[str] = []
    ver = run(upload_and_verify(v, mission(kind), log.append))  # type: ignore[arg-type]
    assert ver.ok and v.mission.calls.count(step) == times + 1
    assert [ln for ln in log if ln.startswith("warning")] == [
        f"warning: uploading the {what}: {failure}; retrying this step ({k}/4)" for k in range(2, times + 2)
    ]
    other = "upload_mission" if step == "upload_geofence" else "upload_geofence"
    assert v.mission.calls.count(other) == 1  # only the failing step repeated


def test_a_step_that_keeps_failing_repeats_the_whole_transfer_three_times() -> None:
    v = FakeVehicle("ardupilot")
    v.mission.fail["download_mission"] = "BUSY"
    log: list[str] = []
    with pytest.raises(
        UploadFailed, match=r"^downloading the mission for verification: vehicle answered BUSY;"
    ):
        run(upload_and_verify(v, mission("ardupilot"), log.append))  # type: ignore[arg-type]
    assert v.mission.calls.count("download_mission") == 4 * 3  # each step 4 times, in 3 transfers
    assert v.mission.calls.count("upload_mission") == 3
    whole = [ln for ln in log if "whole transfer" in ln]
    assert whole == [
        f"warning: downloading the mission for verification: vehicle answered BUSY; retrying the whole "
        f"transfer ({k}/3)"
        for k in (2, 3)
    ], whole
    assert held(v) == {"mission": 0, "fence": 0, "rally": 0}


def test_a_refusal_is_not_retried() -> None:
    v = FakeVehicle("px4")
    v.mission.fail["upload_mission"] = "DENIED"
    with pytest.raises(UploadFailed):
        run(upload_and_verify(v, mission("px4"), lambda _s: None))  # type: ignore[arg-type]
    assert v.mission.calls.count("upload_mission") == 1


def test_a_hanging_step_times_out_and_clears() -> None:
    v = FakeVehicle("px4")
    v.mission.hang.add("upload_rally_points")
    log: list[str] = []
    with pytest.raises(
        UploadFailed, match=r"^uploading the rally points: timed out after 0\.05 s; the vehicle"
    ):
        run(upload_and_verify(v, mission("px4"), log.append, timeout_s=0.05))  # type: ignore[arg-type]
    assert "warning: uploading the rally points: timed out after 0.05 s; retrying this step (2/4)" in log
    assert held(v)["mission"] == 0


def test_a_full_fence_store_says_so() -> None:
    v = FakeVehicle("px4")
    v.mission.fail["upload_geofence"] = "TOO_MANY_MISSION_ITEMS"
    m = mission("px4")
    with pytest.raises(UploadFailed) as err:
        run(upload_and_verify(v, m, lambda _s: None))  # type: ignore[arg-type]
    n = err.value.verification.fence_items
    assert str(err.value) == (
        "uploading the geofence: vehicle answered TOO_MANY_MISSION_ITEMS (its fence store holds fewer than "
        f"the {n} items planned for px4; pass --no-fence to fly without the geofence); the vehicle's "
        "mission was cleared"
    )
    for step in ("upload_rally_points", "upload_mission", "download_mission", "clear_mission"):
        v = FakeVehicle("px4")
        v.mission.fail[step] = "NO_SPACE"  # not the fence: no fence advice
        with pytest.raises(UploadFailed) as err:
            run(upload_and_verify(v, m, lambda _s: None))  # type: ignore[arg-type]
        assert "vehicle answered NO_SPACE" in str(err.value) and "--no-fence" not in str(err.value), step


def test_an_error_without_a_result_is_named_by_its_message() -> None:
    v = FakeVehicle("px4")

    async def boom(_items):
        raise RuntimeError("link gone")

    v.mission.upload_geofence = boom  # type: ignore[method-assign]
    with pytest.raises(UploadFailed, match=r"^uploading the geofence: vehicle answered link gone; "):
        run(upload_and_verify(v, mission("px4"), lambda _s: None))  # type: ignore[arg-type]

    async def silent(_items):
        raise RuntimeError()

    v.mission.upload_geofence = silent  # type: ignore[method-assign]
    with pytest.raises(UploadFailed, match=r"^uploading the geofence: vehicle answered RuntimeError; "):
        run(upload_and_verify(v, mission("px4"), lambda _s: None))  # type: ignore[arg-type]


def test_two_mismatches_are_counted_and_the_dialect_checked() -> None:
    v = FakeVehicle("px4")

    def corrupt(t: int, got: list) -> None:
        if t == 0:
            got[1].param1 += 1
            got[2].z += 1
            got[3].x += 1

    v.mission.corrupt = corrupt
    with pytest.raises(UploadFailed) as err:
        run(upload_and_verify(v, mission("px4"), lambda _s: None))  # type: ignore[arg-type]
    assert " (+2 more); the vehicle's mission was cleared" in str(err.value)
    assert str(err.value).startswith("verification failed: mission item 1: param1 ")  # the first one
    assert len(err.value.verification.mismatches) == 3

    def two(t: int, got: list) -> None:
        if t == 0:
            got[1].param1 += 1
            got[2].z += 1

    v.mission.corrupt = two
    with pytest.raises(UploadFailed) as err:
        run(upload_and_verify(v, mission("px4"), lambda _s: None))  # type: ignore[arg-type]
    assert " (+1 more); the vehicle's mission was cleared" in str(err.value)
    v.mission.corrupt = lambda t, got: got[1].__setattr__("param1", got[1].param1 + 1) if t == 0 else None
    with pytest.raises(UploadFailed) as err:
        run(upload_and_verify(v, mission("px4"), lambda _s: None))  # type: ignore[arg-type]
    assert "more)" not in str(err.value)
    from gcs_planner.errors import VehicleError

    with pytest.raises(VehicleError, match=r"^mission is for px4 but the vehicle is ardupilot$"):
        run(upload_and_verify(FakeVehicle("ardupilot"), mission("px4"), lambda _s: None))  # type: ignore[arg-type]


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_the_home_slot_note_and_the_rally_clear_message(dialect: str) -> None:
    v = FakeVehicle(dialect)
    ver = run(upload_and_verify(v, mission(dialect), lambda _s: None))  # type: ignore[arg-type]
    home_note = "seq 0 is the vehicle's home (ArduPilot): its command and frame are compared"
    assert ver.home_slot == (home_note if dialect == "ardupilot" else "none")
    from gcs_planner.vehicle.transfer import clear_all

    assert run(clear_all(v)) is True  # type: ignore[arg-type]
    (sent,) = v.direct.sent
    assert sent == {"name": "MISSION_CLEAR_ALL", "ids": (245, 190, 1, 1), "target_system": 1,
                    "target_component": 1, "mission_type": 2}  # fmt: skip
    assert run(clear_all(v)) is True and len(v.direct.sent) == 1  # nothing left: nothing sent
    v.mission.fail["clear_mission"] = "DENIED"
    assert run(clear_all(v)) is False  # type: ignore[arg-type]


def test_an_ardupilot_mission_is_refused_by_px4_too() -> None:
    from gcs_planner.errors import VehicleError

    with pytest.raises(VehicleError, match=r"^mission is for ardupilot but the vehicle is px4$"):
        run(upload_and_verify(FakeVehicle("px4"), mission("ardupilot"), lambda _s: None))  # type: ignore[arg-type]


@pytest.mark.parametrize("dialect", ["px4", "ardupilot"])
def test_a_mission_without_a_fence_clears_the_old_fence(dialect: str) -> None:
    v = FakeVehicle(dialect)
    run(upload_and_verify(v, mission(dialect), lambda _s: None))  # type: ignore[arg-type]
    assert held(v)["fence"] > 0
    bare = dataclasses.replace(mission(dialect), fence=())
    v.mission.calls.clear()
    ver = run(upload_and_verify(v, bare, lambda _s: None))  # type: ignore[arg-type]
    assert ver.ok and ver.fence_items == 0 and held(v)["fence"] == 0
    assert v.mission.calls[:2] == ["clear_mission", "clear_geofence"]
    v.mission.calls.clear()
    run(upload_and_verify(v, mission(dialect), lambda _s: None))  # type: ignore[arg-type]
    assert "clear_geofence" not in v.mission.calls  # a fence upload replaces the old one
