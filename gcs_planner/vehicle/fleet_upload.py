"""A fleet flown at once: one connection per vehicle, every mission uploaded and verified side by
side, and only when every vehicle holds its own do they fly, each from its sequenced takeoff time
(plan/deconflict.py), on one live display. One Ctrl-C aborts the flights in progress and keeps the
vehicles still waiting for their slot on the ground.

The vehicles are given (`--connect` URL each) or started here: bundled simulated vehicles (system
ids 1..K) or real PX4 / ArduCopter SITL instances (sitl/real.py claims one instance each)."""

from __future__ import annotations

import asyncio
import contextlib
import math
import threading
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from gcs_planner.errors import GcsError, VehicleError
from gcs_planner.plan.deconflict import SEPARATION_M
from gcs_planner.vehicle.upload import (
    Prepared,
    UploadJob,
    UploadResult,
    _mission_for,
    _monitor_timeout_s,
    launch,
    prepare,
    start_bundled,
    start_real,
    stop_real,
)

NOT_STARTED = "interrupted before its takeoff slot: it stayed on the ground"


@dataclass(frozen=True)
class FleetVehicle:
    """What one vehicle of the fleet did, for fleet.json and the closing lines."""

    vehicle: int
    url: str
    autopilot: str
    state: str  # "flown", "not started", "verified" (uploaded, no --start)
    exit_code: int
    flights: int  # missions flown (its sorties, or one)
    reached: tuple[str, ...] = ()
    missed: tuple[str, ...] = ()


async def run_fleet(jobs: list[UploadJob], takeoff_at_s: list[float], live: bool) -> list[list[UploadResult]]:
    """Connect to every job's URL, upload and verify all, then fly all from their takeoff times
    (vehicle seconds from the first takeoff, scaled by each job's speed-up); a vehicle with
    sorties flies them one after the other. Per vehicle, the result of each flight. GcsError names
    the vehicle that failed before any takeoff; no vehicle is started then."""
    from gcs_planner.vehicle.connect import connect

    async with contextlib.AsyncExitStack() as stack:
        vehicles = []
        for k, job in enumerate(jobs, 1):  # one at a time: no half-entered connection left behind
            try:
                v = await stack.enter_async_context(
                    connect(job.url, job.connect_timeout_s, job.forced, warn=job.echo)  # type: ignore[arg-type]
                )
            except GcsError as exc:
                raise VehicleError(f"vehicle {k}: {exc}; no vehicle was started") from None
            job.echo(f"connected to {v.autopilot} (heartbeat: {v.autopilot_reported}) at {job.url}")
            vehicles.append(v)
        outcomes = await asyncio.gather(
            *(prepare(v, job, *_flight(job, 1)) for v, job in zip(vehicles, jobs, strict=True)),
            return_exceptions=True,
        )
        _refuse_partial(outcomes)
        preps: list[Prepared] = [p for p in outcomes if isinstance(p, Prepared)]
        if not all(job.start for job in jobs):
            for job in jobs:
                job.echo("not started (pass --start to fly)")
            return [[UploadResult(0, p.verification, None, p.out_dir)] for p in preps]
        return await _fly_all(vehicles, jobs, preps, takeoff_at_s, live)


def _flight(job: UploadJob, s: int) -> tuple[Any, Path, int]:
    """(route, record directory, sortie number or 0) of the job's flight `s` (1-based)."""
    if not job.sorties:
        return job.route, job.out_dir, 0
    return job.sorties[s - 1], job.out_dir / f"sortie-{s}", s


def _refuse_partial(outcomes: list[Any]) -> None:
    """A fleet flies whole or not at all: the first failure, named by its vehicle, with what the
    others now hold (each exactly what it reported)."""
    failed = [(k, o) for k, o in enumerate(outcomes, 1) if isinstance(o, BaseException)]
    if not failed:
        return
    k, exc = failed[0]
    if not isinstance(exc, GcsError):
        raise exc
    held = [str(j) for j, o in enumerate(outcomes, 1) if isinstance(o, Prepared)]
    others = f"; {len(failed) - 1} more vehicle(s) failed too" if len(failed) > 1 else ""
    holding = ""
    if len(held) == 1:
        holding = f" (vehicle {held[0]} holds its verified mission)"
    elif held:
        holding = f" (vehicles {', '.join(held)} hold their verified missions)"
    raise VehicleError(f"vehicle {k}: {exc}{others}; no vehicle was started{holding}")


async def _fly_all(
    vehicles: list[Any], jobs: list[UploadJob], preps: list[Prepared], takeoff_at_s: list[float], live: bool
) -> list[list[UploadResult]]:
    from gcs_planner.vehicle.battery import BatteryWatch
    from gcs_planner.vehicle.display import FleetDisplay, FlightStatus
    from gcs_planner.vehicle.fly import stop_on_signal

    statuses = [FlightStatus(total_items=len(p.mission.items), phase="waiting") for p in preps]
    display = FleetDisplay(statuses, live)
    asking = asyncio.Lock()  # one question on the terminal at a time

    async def fly(k: int, v: Any, job: UploadJob, prep: Prepared, battery: Any) -> UploadResult:
        """One flight; its failure (the mission changed before arming) is its vehicle's alone."""
        try:
            return await launch(v, job, prep, battery, display.view(k), statuses[k - 1])
        except GcsError as exc:
            job.echo(f"error: {exc}")
            return UploadResult(exc.exit_code, prep.verification, None, prep.out_dir)

    async def one(k: int, v: Any, job: UploadJob, prep: Prepared, at_s: float) -> list[UploadResult]:
        if await _interrupted(stop, at_s / job.speedup):
            return [_not_started(job, prep, NOT_STARTED)]
        battery = BatteryWatch(v)
        battery.start()
        results = [await fly(k, v, job, prep, battery)]
        for s in range(2, len(job.sorties) + 1):
            if results[-1].exit_code or stop.is_set():
                break
            async with asking:
                go = await _ask(job, k, s, stop)
            if not go:
                job.echo(f"stopped before sortie {s} of {len(job.sorties)} (nothing more uploaded)")
                break
            try:  # the others fly on: this vehicle's failure ends only its own sorties
                prep = await prepare(v, job, *_flight(job, s))
            except GcsError as exc:
                job.echo(f"error: sortie {s}: {exc}")
                results.append(UploadResult(exc.exit_code, None, None, _flight(job, s)[1]))
                break
            statuses[k - 1] = FlightStatus(total_items=len(prep.mission.items), phase="waiting")
            if not await _clear_to_take_off(k, statuses, prep, job, stop):
                results.append(_not_started(job, prep, "interrupted while waiting for a clear start"))
                break
            results.append(await fly(k, v, job, prep, battery))
        return results

    try:
        with stop_on_signal() as stop:  # held while takeoffs wait for their slot
            return list(
                await asyncio.gather(
                    *(
                        one(k, v, job, prep, at)
                        for k, (v, job, prep, at) in enumerate(
                            zip(vehicles, jobs, preps, takeoff_at_s, strict=True), 1
                        )
                    )
                )
            )
    finally:
        display.close()


async def _interrupted(stop: asyncio.Event, wait_s: float) -> bool:
    """Wait `wait_s`; True when Ctrl-C came first."""
    try:
        await asyncio.wait_for(stop.wait(), max(0.0, wait_s))
    except TimeoutError:
        return False
    return True


def _not_started(job: UploadJob, prep: Prepared, why: str) -> UploadResult:
    job.echo(f"not started: {why}")
    prep.rec.update(flight={"state": "not started", "reason": why})
    return UploadResult(130, prep.verification, None, prep.out_dir)


async def _ask(job: UploadJob, k: int, s: int, stop: asyncio.Event) -> bool:
    """The operator's go for vehicle `k`'s sortie `s` (it is down and disarmed). The question waits in
    a thread of its own so the other vehicles' telemetry keeps flowing; Ctrl-C is a no."""
    ask = f"sortie {s - 1} landed: change the battery, then go on with sortie {s} of {len(job.sorties)}?"
    if job.confirm is None:
        job.echo(f"{ask} (--yes: going on)")
        return True
    loop = asyncio.get_running_loop()
    answer: asyncio.Future[bool] = loop.create_future()
    confirm = job.confirm

    def read() -> None:
        try:
            got = confirm(f"[vehicle {k}] {ask}")
        except BaseException:  # EOF, Ctrl-C in the prompt: no
            got = False
        loop.call_soon_threadsafe(_settle, answer, got)

    threading.Thread(target=read, name="sortie-prompt", daemon=True).start()
    stopped: asyncio.Future[Any] = asyncio.ensure_future(stop.wait())
    await asyncio.wait([answer, stopped], return_when=asyncio.FIRST_COMPLETED)
    stopped.cancel()
    return answer.done() and answer.result() and not stop.is_set()


def _settle(answer: asyncio.Future[bool], got: bool) -> None:
    if not answer.done():
        answer.set_result(got)


async def _clear_to_take_off(
    k: int, statuses: list[Any], prep: Prepared, job: UploadJob, stop: asyncio.Event
) -> bool:
    """A later sortie climbs through the other vehicles' layers at home, outside the planned
    timeline (battery changes take what they take): it waits until every other vehicle is on the
    ground or too far from home to get there within the climb. False on Ctrl-C."""
    from gcs_planner.vehicle.home_check import distance_m

    home = prep.ref.home
    climb_s = prep.ref.planned.phases["takeoff"] if prep.ref.planned is not None else 60.0
    said: list[int] = []
    while True:
        near = []
        for j, st in enumerate(statuses, 1):
            if j == k or not st.armed or not math.isfinite(st.lat):
                continue
            speed = max(
                st.ground_speed_m_s if math.isfinite(st.ground_speed_m_s) else 0.0, prep.ref.speed_m_s
            )
            if distance_m(home[0], home[1], st.lat, st.lon) < SEPARATION_M + speed * climb_s:
                near.append(j)
        if not near:
            return True
        if near != said:
            job.echo(f"holding the takeoff: vehicle {', '.join(map(str, near))} flying near home")
            said = near
        if await _interrupted(stop, 2.0 / job.speedup):
            return False


def fleet_record(
    jobs: list[UploadJob], results: list[list[UploadResult]], autopilot: str
) -> list[FleetVehicle]:
    """Per vehicle: what it did and which checkpoints it reached over its sorties."""
    out = []
    for k, (job, rs) in enumerate(zip(jobs, results, strict=True), 1):
        cps = [c for r in rs for c in (r.report or {}).get("checkpoints", [])]
        flown = sum(r.report is not None for r in rs)
        code = max(r.exit_code for r in rs)
        state = "flown" if flown else "not started" if code else "verified"
        out.append(
            FleetVehicle(
                k, job.url, autopilot, state, code, flown,
                tuple(c["name"] for c in cps if c["reached"]),
                tuple(c["name"] for c in cps if not c["reached"]),
            )
        )  # fmt: skip
    return out


def fleet_summary(
    jobs: list[UploadJob], results: list[list[UploadResult]], autopilot: str, deconfliction: Any
) -> tuple[list[FleetVehicle], dict[str, Any]]:
    """fleet.json: each vehicle's record, the deconfliction flown, and whether the fleet reached
    every checkpoint it was given exactly once."""
    done = fleet_record(jobs, results, autopilot)
    reached = [n for d in done for n in d.reached]
    given = {n for d in done for n in (*d.reached, *d.missed)}
    return done, {
        "vehicles": [asdict(d) for d in done],
        "deconfliction": deconfliction.as_dict(),
        "checkpoints_reached": len(reached),
        "every_checkpoint_once": sorted(reached) == sorted(given) and len(set(reached)) == len(reached),
    }


def run_sitl_fleet(
    jobs: list[UploadJob], autopilot: str, takeoff_at_s: list[float], live: bool
) -> list[list[UploadResult]]:
    """One bundled vehicle per job at the planned home (system ids 1..K): fly all, stop all."""
    sims: list[Any] = []
    try:
        for k, job in enumerate(jobs, 1):
            mission = _mission_for(job, autopilot)
            if job.monitor_timeout_s is None:
                job.monitor_timeout_s = _monitor_timeout_s(job, mission, autopilot)
            sims.append(start_bundled(job, mission, autopilot, sysid=k))
            job.echo(f"sitl: simulated {autopilot} vehicle {k} (sysid {k}), {job.url}")
        return asyncio.run(run_fleet(jobs, takeoff_at_s, live))
    finally:
        for sim in sims:
            sim.stop()


def run_real_sitl_fleet(
    jobs: list[UploadJob], kind: str, takeoff_at_s: list[float], live: bool, speedup: float | None
) -> list[list[UploadResult]]:
    """One real SITL instance per job at the planned home (`-i k-1` for PX4, `-I` for ArduCopter,
    each its own ports and system id): fly all, stop every one by PID whatever happens."""
    started: list[tuple[UploadJob, Any]] = []
    try:
        for k, job in enumerate(jobs, 1):
            started.append((job, start_real(job, kind, speedup, f"vehicle {k}: ")))
        return asyncio.run(run_fleet(jobs, takeoff_at_s, live))
    finally:
        for job, sitl in started:
            stop_real(job, sitl)
