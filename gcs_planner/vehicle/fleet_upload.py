"""A fleet flown at once: one bundled simulated vehicle per route, every upload sequence of
upload.py running side by side on its own connection, each vehicle's start delayed by its
sequenced takeoff time (plan/deconflict.py); one Ctrl-C aborts them all (fly.py)."""

from __future__ import annotations

import asyncio
from typing import Any

from gcs_planner.vehicle.upload import (
    UploadJob,
    UploadResult,
    _mission_for,
    _monitor_timeout_s,
    free_udp_port,
    run_upload,
)


async def run_fleet(jobs: list[UploadJob], delays_s: list[float]) -> list[UploadResult]:
    """Every job's sequence at once, job k starting `delays_s[k]` wall seconds later."""

    async def one(job: UploadJob, delay: float) -> UploadResult:
        await asyncio.sleep(delay)
        return await run_upload(job)

    return list(await asyncio.gather(*(one(j, d) for j, d in zip(jobs, delays_s, strict=True))))


def run_sitl_fleet(jobs: list[UploadJob], autopilot: str, takeoff_at_s: list[float]) -> list[UploadResult]:
    """Start one bundled vehicle per job at the planned home (system ids 1..K), fly all, stop all."""
    from sitl import SimConfig, SimVehicle

    sims: list[Any] = []
    try:
        for k, job in enumerate(jobs, 1):
            mission = _mission_for(job, autopilot)
            port = free_udp_port()
            home = (mission.home_lat, mission.home_lon, float(mission.home_amsl_m))
            cfg = SimConfig(
                home=home, autopilot=autopilot, speedup=job.speedup, udp_target=("127.0.0.1", port), sysid=k
            )
            job.url = f"udpin://127.0.0.1:{port}"
            if job.monitor_timeout_s is None:
                job.monitor_timeout_s = (
                    _monitor_timeout_s(job, mission, autopilot) + max(takeoff_at_s) / job.speedup
                )
            job.echo(f"sitl: simulated {autopilot} vehicle {k} (sysid {k}), {job.url}")
            sims.append(SimVehicle(cfg).start())
        delays = [t / job.speedup for t, job in zip(takeoff_at_s, jobs, strict=True)]
        return asyncio.run(run_fleet(jobs, delays))
    finally:
        for sim in sims:
            sim.stop()
