"""A fleet flown at once: one connection per vehicle, every mission uploaded and verified side by
side, and only when every vehicle holds its own do they fly, each from its sequenced takeoff time
(plan/deconflict.py), on one live display. One Ctrl-C aborts the flights in progress and keeps the
vehicles still waiting for their slot on the ground.

The vehicles are given (`--connect` URL each) or started here: bundled simulated vehicles (system
ids 1..K) or real PX4 / ArduCopter SITL instances (sitl/real.py claims one instance each)."""

from __future__ import annotations

import asyncio
import contextlib
from dataclasses import dataclass
from typing import Any

from gcs_planner.errors import GcsError, VehicleError
from gcs_planner.vehicle.upload import (
    Prepared,
    UploadJob,
    UploadResult,
    _mission_for,
    _monitor_timeout_s,
    launch,
    prepare,
    start_bundled,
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
    reached: tuple[str, ...] = ()
    missed: tuple[str, ...] = ()


async def run_fleet(jobs: list[UploadJob], takeoff_at_s: list[float], live: bool) -> list[UploadResult]:
    """Connect to every job's URL, upload and verify all, then fly all from their takeoff times
    (vehicle seconds from the first takeoff, scaled by each job's speed-up). GcsError names the
    vehicle that failed; no vehicle is started then."""
    from gcs_planner.vehicle.connect import connect

    async with contextlib.AsyncExitStack() as stack:
        vehicles = []
        for job in jobs:  # one at a time: a failure leaves no half-entered connection behind
            v = await stack.enter_async_context(
                connect(job.url, job.connect_timeout_s, job.forced, warn=job.echo)  # type: ignore[arg-type]
            )
            job.echo(f"connected to {v.autopilot} (heartbeat: {v.autopilot_reported}) at {job.url}")
            vehicles.append(v)
        outcomes = await asyncio.gather(
            *(prepare(v, job, job.route, job.out_dir) for v, job in zip(vehicles, jobs, strict=True)),
            return_exceptions=True,
        )
        _refuse_partial(outcomes)
        preps: list[Prepared] = [p for p in outcomes if isinstance(p, Prepared)]
        if not all(job.start for job in jobs):
            for job in jobs:
                job.echo("not started (pass --start to fly)")
            return [UploadResult(0, p.verification, None, p.out_dir) for p in preps]
        return await _fly_all(vehicles, jobs, preps, takeoff_at_s, live)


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
    holding = f" (vehicle {', '.join(held)} hold their verified missions)" if held else ""
    raise VehicleError(f"vehicle {k}: {exc}{others}; no vehicle was started{holding}")


async def _fly_all(
    vehicles: list[Any], jobs: list[UploadJob], preps: list[Prepared], takeoff_at_s: list[float], live: bool
) -> list[UploadResult]:
    from gcs_planner.vehicle.battery import BatteryWatch
    from gcs_planner.vehicle.display import FleetDisplay, FlightStatus
    from gcs_planner.vehicle.fly import stop_on_signal

    statuses = [FlightStatus(total_items=len(p.mission.items), phase="waiting") for p in preps]
    display = FleetDisplay(statuses, live)

    async def one(k: int, v: Any, job: UploadJob, prep: Prepared, at_s: float) -> UploadResult:
        with contextlib.suppress(TimeoutError):  # the slot came: fly; else Ctrl-C came first
            await asyncio.wait_for(stop.wait(), at_s / job.speedup)
            job.echo(f"not started: {NOT_STARTED}")
            prep.rec.update(flight={"state": "not started", "reason": NOT_STARTED})
            return UploadResult(130, prep.verification, None, prep.out_dir)
        battery = BatteryWatch(v)
        battery.start()
        return await launch(v, job, prep, battery, display.view(k), statuses[k - 1])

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


def fleet_record(jobs: list[UploadJob], results: list[UploadResult], autopilot: str) -> list[FleetVehicle]:
    """Per vehicle: what it did and which checkpoints it reached."""
    out = []
    for k, (job, r) in enumerate(zip(jobs, results, strict=True), 1):
        cps = (r.report or {}).get("checkpoints", [])
        state = "flown" if r.report is not None else "not started" if r.exit_code else "verified"
        out.append(
            FleetVehicle(
                k, job.url, autopilot, state, r.exit_code,
                tuple(c["name"] for c in cps if c["reached"]),
                tuple(c["name"] for c in cps if not c["reached"]),
            )
        )  # fmt: skip
    return out


def run_sitl_fleet(
    jobs: list[UploadJob], autopilot: str, takeoff_at_s: list[float], live: bool
) -> list[UploadResult]:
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
) -> list[UploadResult]:
    """One real SITL instance per job at the planned home (`-i k-1` for PX4, `-I` for ArduCopter,
    each its own ports and system id): fly all, stop every one by PID whatever happens."""
    from gcs_planner.mission.files import write_atomic
    from sitl import real

    started: list[tuple[UploadJob, Any]] = []
    try:
        for k, job in enumerate(jobs, 1):
            mission = _mission_for(job, kind)
            home = (mission.home_lat, mission.home_lon, float(mission.home_amsl_m))
            try:
                sitl = real.start(kind, home, speedup)  # type: ignore[arg-type]
            except real.RealSitlError as exc:
                raise VehicleError(f"--sitl {kind}: vehicle {k}: {exc}") from None
            started.append((job, sitl))
            job.url, job.speedup = sitl.url, sitl.speedup
            if job.monitor_timeout_s is None:
                job.monitor_timeout_s = _monitor_timeout_s(job, mission, kind)
            job.echo(
                f"sitl: real {kind} SITL instance {sitl.instance} (sysid {sitl.sysid}), "
                f"speedup {sitl.speedup:g}, {sitl.url}"
            )
        return asyncio.run(run_fleet(jobs, takeoff_at_s, live))
    finally:
        for job, sitl in started:
            log = sitl.log_tail(400)
            sitl.stop()
            job.out_dir.mkdir(parents=True, exist_ok=True)
            write_atomic(job.out_dir / "sitl.log", log + "\n")


def run_connected_fleet(jobs: list[UploadJob], takeoff_at_s: list[float], live: bool) -> list[UploadResult]:
    """The vehicles at the jobs' own URLs (`--connect` once per vehicle)."""
    return asyncio.run(run_fleet(jobs, takeoff_at_s, live))
