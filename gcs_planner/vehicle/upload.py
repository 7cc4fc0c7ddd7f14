"""The upload (and flight) sequence: mission in the vehicle's dialect -> record -> wait ready ->
home check -> upload + verify -> [arm, start, watch, report].

`run_sitl_upload` runs the same sequence against the bundled simulated vehicle started at the
mission's home. MAVSDK is imported lazily, so planning commands start fast.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.errors import MissionFileError, VehicleError

if TYPE_CHECKING:
    from gcs_planner.vehicle.record import MapPage


@dataclass
class UploadJob:
    """Everything `upload` needs, already validated; tests build it directly."""

    source: Path
    url: str
    out_dir: Path
    start: bool = False
    on_abort: str = "rtl"
    home_tolerance_m: float = 5.0
    connect_timeout_s: float = 30.0
    ready_timeout_s: float = 120.0
    arm_timeout_s: float = 90.0
    live: bool = True
    forced: str | None = None
    mission_options: Any = None  # MissionOptions for a field
    route: Any = None  # GeoRoute of a freshly planned field
    plan_summary: dict[str, Any] | None = None  # its summary.json figures, for upload.json
    loaded: Any = None  # Mission from a .plan
    speedup: float = 1.0
    monitor_timeout_s: float | None = None
    echo: Callable[[str], None] = field(default=print)
    preflighted: bool = False  # the file's checks ran (and warned) before connecting
    map_page: MapPage | None = None  # map.html before the flight and again with the track
    sorties: tuple[Any, ...] = ()  # GeoRoutes of the sorties, in flying order (empty: one mission)
    sortie: int | None = None  # --sortie K: only that one (1-based)
    # between sorties: asked with the prompt, True to go on; None flies on by itself (--yes)
    confirm: Callable[[str], bool] | None = None
    resumes: dict[str, Any] | None = None  # the interrupted flight this one resumes (record link)
    # a battery's usable flight time (--endurance-s less --reserve-pct): the sorties were split with
    # the dialect's default parameters; each is checked again with the vehicle's own before upload
    budget_s: float | None = None


@dataclass
class UploadResult:
    exit_code: int
    verification: dict[str, Any] | None = None
    report: dict[str, Any] | None = None
    out_dir: Path | None = None
    track: list[Any] | None = None  # the flown TrackPoints (a fleet draws them all on one map)


def flights(job: UploadJob) -> list[tuple[int, Any]]:
    """(sortie number, GeoRoute or None for a mission file) of each mission this job flies."""
    if not job.sorties:
        return [(0, job.route)]
    numbered = list(enumerate(job.sorties, 1))
    if job.sortie is not None:
        return [numbered[job.sortie - 1]]
    return numbered if job.start else numbered[:1]


def _mission_for(job: UploadJob, dialect: str, route: Any = None) -> Any:
    """The mission in the vehicle's dialect: built from the plan, or the loaded file checked;
    what the autopilot will do differently is said here, and what it would store differently from
    the file (a hold cut to whole seconds) is refused before anything is sent."""
    from gcs_planner.mission import build_mission, load_mission_file
    from gcs_planner.mission.build import mission_notes

    route = route if route is not None else job.route
    if route is not None:
        mission = build_mission(route, job.mission_options, dialect)  # type: ignore[arg-type]
        for note in mission_notes(mission, job.mission_options):
            job.echo(f"warning: {note}")
        return mission
    if job.source.suffix.lower() == ".waypoints":
        mission = load_mission_file(job.source, dialect)  # type: ignore[arg-type]
    else:
        mission = job.loaded if job.loaded is not None else load_mission_file(job.source)
        if mission.dialect != dialect:
            raise VehicleError(
                f"{job.source.name} is a {mission.dialect} plan but the vehicle is {dialect}; "
                "re-export it for this autopilot"
            )
    return _checked_file(job, mission)


def preflight(job: UploadJob) -> None:
    """A mission file's checks before any connection (exit 2, nothing sent): everything `upload`
    refuses a file for, in the dialect it names (.plan) or ArduPilot's (.waypoints name none;
    the checks do not depend on it)."""
    from gcs_planner.mission import load_mission_file

    if job.route is not None:
        return
    if job.loaded is None and job.source.suffix.lower() == ".plan":
        job.loaded = load_mission_file(job.source)
    mission = job.loaded if job.loaded is not None else load_mission_file(job.source, "ardupilot")
    _checked_file(job, mission)
    job.preflighted = True


def _checked_file(job: UploadJob, mission: Any) -> Any:
    """A loaded mission file: a planned home, holds the autopilot keeps as they are (ArduCopter:
    whole seconds), every leg clear of its own fence."""
    from gcs_planner.vehicle.fence_check import fence_problems
    from gcs_planner.vehicle.stored import lossy

    dialect = mission.dialect
    if mission.home_lat == 0 and mission.home_lon == 0:
        raise MissionFileError(
            f"{job.source.name} has no planned home (home row / plannedHomePosition is 0, 0)"
        )
    changed = [f"item {it.seq}: {why}" for it in mission.items for why in lossy(it, dialect)]
    if changed:
        more = f" (+{len(changed) - 1} more)" if len(changed) > 1 else ""
        raise MissionFileError(
            f"{job.source.name}: {changed[0]}{more} by {dialect}, so the vehicle would fly something "
            "else than the file says; nothing was uploaded"
        )
    problems = fence_problems(mission)
    if problems:
        more = f" (+{len(problems) - 1} more)" if len(problems) > 1 else ""
        raise MissionFileError(
            f"{job.source.name}: {problems[0]}{more}; nothing was uploaded: move the waypoint in "
            "QGroundControl or plan the field again"
        )
    if not mission.fence and not job.preflighted:
        job.echo(
            f"warning: {job.source.name} carries no geofence, so its path cannot be checked against "
            "obstacles before the upload"
        )
    return mission


def _reference(job: UploadJob, mission: Any, limits: Any, route: Any = None) -> Any:
    from gcs_planner.vehicle.flight_report import ref_from_mission, ref_from_route

    route = route if route is not None else job.route
    if route is not None:
        return ref_from_route(route, mission, limits)
    return ref_from_mission(mission, limits)


async def run_upload(job: UploadJob) -> UploadResult:
    """The upload (and flight) sequence against `job.url`; sorties one after the other on one
    connection, each after the operator's go and the vehicle ready again. Raises GcsError for the
    CLI's error line."""
    from gcs_planner.vehicle.battery import BatteryWatch
    from gcs_planner.vehicle.connect import connect

    echo = job.echo
    todo = flights(job)
    async with connect(job.url, job.connect_timeout_s, job.forced, warn=echo) as v:  # type: ignore[arg-type]
        echo(f"connected to {v.autopilot} (heartbeat: {v.autopilot_reported}) at {job.url}")
        battery = BatteryWatch(v)
        battery.start()
        result = UploadResult(0, None, None, job.out_dir)
        for n, (k, route) in enumerate(todo):
            if n and not _go_on(job, k):
                echo(f"stopped before sortie {k} of {len(job.sorties)} (nothing more uploaded)")
                return result
            out = job.out_dir / f"sortie-{k}" if k else job.out_dir
            if k:
                echo(f"sortie {k} of {len(job.sorties)}: record {out}")
            result = await _fly_one(v, job, route, out, k, battery)
            if result.exit_code:
                return result
        if job.sorties and not job.start and job.sortie is None:
            echo(
                f"uploaded sortie 1 of {len(job.sorties)}; --sortie K uploads another, --start flies "
                "them one after the other"
            )
        return result


def _go_on(job: UploadJob, k: int) -> bool:
    """The operator's go between sorties (the vehicle is down and disarmed)."""
    ask = f"sortie {k - 1} landed: change the battery, then go on with sortie {k} of {len(job.sorties)}?"
    if job.confirm is None:
        job.echo(f"{ask} (--yes: going on)")
        return True
    return job.confirm(ask)


@dataclass
class Prepared:
    """One mission uploaded and verified on its vehicle, ready to fly (or left there, no --start)."""

    rec: Any  # Recorder of its record directory
    mission: Any
    ref: Any  # FlightRef: what the flight is judged against
    verification: dict[str, Any]
    out_dir: Path


async def _fly_one(v: Any, job: UploadJob, route: Any, out_dir: Path, k: int, battery: Any) -> UploadResult:
    """One mission: record, wait ready, home check, upload + verify, [arm, fly, report]."""
    from gcs_planner.vehicle.display import FlightStatus, make_display

    prep = await prepare(v, job, route, out_dir, k)
    if not job.start:
        job.echo("not started (pass --start to fly)")
        return UploadResult(0, prep.verification, None, out_dir)
    status = FlightStatus(total_items=len(prep.mission.items))
    return await launch(v, job, prep, battery, make_display(status, job.live), status)


async def prepare(v: Any, job: UploadJob, route: Any, out_dir: Path, k: int = 0) -> Prepared:
    """Record, wait ready, home check, upload + verify: everything before arming."""
    from gcs_planner.vehicle.connect import read_limits, setup_rates, wait_ready
    from gcs_planner.vehicle.home_check import check_home
    from gcs_planner.vehicle.record import Recorder
    from gcs_planner.vehicle.transfer import UploadFailed, upload_and_verify

    echo = job.echo
    rec = Recorder(out_dir, map_page=job.map_page)
    page = ", map.html" if job.map_page is not None else ""
    mission = _mission_for(job, v.autopilot, route)
    summary = job.plan_summary
    if k:
        summary = {**(summary or {}), "sortie": k, "sorties": len(job.sorties)}
    rec.start(mission, url=job.url, autopilot=v.autopilot, source=str(job.source), plan_summary=summary)
    if job.resumes is not None:
        rec.update(resumes=job.resumes)
    echo(f"wrote {out_dir}/mission.plan, upload.json{page}")
    for line in await setup_rates(v):
        echo(f"warning: telemetry rate refused: {line}")
    ready = await wait_ready(v, job.ready_timeout_s, echo)
    limits = await read_limits(v)
    ref = _reference(job, mission, limits, route)
    rec.update(
        vehicle_limits={"source": limits.source, "params": dict(limits.params)},
        planned_time={
            "airborne_s": round(ref.planned.airborne_s, 1),
            "arm_to_disarm_s": round(ref.planned.total_s, 1),
            "phases_s": {k: round(x, 1) for k, x in ref.planned.phases.items()},
        },
    )
    over = _over_budget(job, ref.planned.total_s, limits.source, k)
    if over:
        rec.update(verification={"ok": False, "state": "not uploaded", "error": over})
        raise VehicleError(over)
    planned_home = (mission.home_lat, mission.home_lon, float(mission.home_amsl_m))
    try:
        hc = check_home(
            planned_home, (ready.home_lat, ready.home_lon, ready.home_amsl_m), job.home_tolerance_m
        )
    except VehicleError as exc:
        rec.update(verification={"ok": False, "state": "not uploaded", "error": str(exc)})
        raise
    rec.update(home_check=hc.as_dict())
    try:
        ver = await upload_and_verify(v, mission, echo)
    except UploadFailed as exc:
        rec.update(verification={"state": "failed", **exc.verification.as_dict()})
        raise
    rec.update(verification={"state": "verified", **ver.as_dict()})
    echo(
        f"verified: the vehicle holds exactly the {ver.mission_items} mission items and "
        f"{ver.fence_items} fence items sent (as {v.autopilot} stores them)"
    )
    echo(
        f"planned flight: {ref.planned.airborne_s:.0f} s airborne, {ref.planned.total_s:.0f} s arm to "
        f"disarm (vehicle seconds; {limits.source} parameters)"
    )
    return Prepared(rec, mission, ref, ver.as_dict(), out_dir)


def _over_budget(job: UploadJob, planned_s: float, source: str, k: int) -> str | None:
    """The refusal when this mission, timed with the vehicle's own parameters, outlasts a battery."""
    if job.budget_s is None or planned_s <= job.budget_s:
        return None
    what = f"sortie {k}" if k else "the mission"
    return (
        f"{what} takes {planned_s:.0f} s arm to disarm with the vehicle's own parameters ({source}), "
        f"more than the {job.budget_s:.0f} s a battery allows (--endurance-s less --reserve-pct): "
        "nothing was uploaded; plan with a smaller --endurance-s"
    )


async def launch(
    v: Any, job: UploadJob, prep: Prepared, battery: Any, display: Any, status: Any
) -> UploadResult:
    """Re-verify what the vehicle holds, arm, fly, watch to the landing, report."""
    from gcs_planner.vehicle.battery import endurance_warning
    from gcs_planner.vehicle.flight_report import build_report, missed_note, report_lines
    from gcs_planner.vehicle.fly import FlyOptions, fly_mission
    from gcs_planner.vehicle.transfer import clear_all, verify_held

    echo, rec, mission, ref, out_dir = job.echo, prep.rec, prep.mission, prep.ref, prep.out_dir
    page = ", map.html" if job.map_page is not None else ""
    changed = await verify_held(v, mission, echo)
    if changed:
        cleared = await clear_all(v)
        rec.update(verification={"state": "changed before arming", "mismatches": changed, "cleared": cleared})
        raise VehicleError(
            f"the vehicle's mission changed after the upload ({changed[0]}"
            + (f", +{len(changed) - 1} more" if len(changed) > 1 else "")
            + "): not arming; "
            + ("its mission was cleared" if cleared else "clearing it was NOT confirmed")
        )
    note = endurance_warning(ref.planned.total_s, battery.reading())
    if note:
        echo(f"warning: {note}")
        rec.update(battery_warning=note)
    opts = FlyOptions(
        on_abort=job.on_abort,
        arm_timeout_s=job.arm_timeout_s,
        monitor_timeout_s=job.monitor_timeout_s,
        speedup=job.speedup,
        home_tolerance_m=job.home_tolerance_m,
    )
    battery.flight_started()
    mark = len(v.tasks)
    try:
        log = await fly_mission(v, ref, opts, display, status)
    finally:  # this flight's watchers end with it: the next sortie starts its own
        ended = v.tasks[mark:]
        del v.tasks[mark:]
        for task in ended:
            task.cancel()
        await asyncio.gather(*ended, return_exceptions=True)
    battery.flight_ended(_airborne_s(log.track))
    report = build_report(ref, log.track, log.outcome)
    rec.flight(log.track, report)
    for line in report_lines(report):
        echo(line)
    echo(f"wrote {out_dir}/flight.json, flight.geojson{page}")
    code = (
        0 if report["completed"] else (130 if log.outcome.aborted and "Ctrl-C" in log.outcome.reason else 4)
    )
    if code == 4:
        echo(f"error: flight not completed: {report['reason'] or 'vehicle did not land and disarm'}")
    elif code == 0 and (missed := missed_note(report)):
        code = 4  # the mission ended, but a checkpoint's photo was not taken where it was planned
        echo(f"error: {missed}")
    return UploadResult(code, prep.verification, report, out_dir, log.track)


def _airborne_s(track: list[Any]) -> float:
    """Vehicle seconds between the first and last sample above the ground (0 if never up)."""
    from gcs_planner.vehicle.flight_report import AIRBORNE_M

    up = [p.t_s for p in track if p.rel_alt_m > AIRBORNE_M]
    return up[-1] - up[0] if len(up) > 1 else 0.0


def _monitor_timeout_s(job: UploadJob, mission: Any, dialect: str) -> float:
    """Wall seconds to watch a simulated flight before giving up: three times the model's time."""
    from gcs_planner.mission import build_mission
    from gcs_planner.plan.flight_time import VehicleLimits

    limits = VehicleLimits(dialect)  # type: ignore[arg-type]
    longest = 0.0
    for _, route in flights(job):  # each sortie is watched as long as the longest needs
        m = mission if route is None else build_mission(route, job.mission_options, dialect)  # type: ignore[arg-type]
        ref = _reference(job, m, limits, route)
        longest = max(longest, ref.planned.total_s if ref.planned is not None else 600.0)
    planned = longest
    return 60.0 + 3.0 * (min(planned, 1e5) + 120.0) / job.speedup


def start_bundled(job: UploadJob, mission: Any, autopilot: str, **overrides: Any) -> Any:
    """The bundled vehicle at the mission's home on a port the OS gave it (bound before anyone
    is told of it, so no other program can take it in between); the job connects out to it."""
    from sitl import SimConfig, SimVehicle

    home = (mission.home_lat, mission.home_lon, float(mission.home_amsl_m))
    cfg = SimConfig(
        home=home,
        autopilot=autopilot,
        speedup=job.speedup,
        udp_target=None,
        udp_bind=("127.0.0.1", 0),
        **overrides,
    )
    vehicle = SimVehicle(cfg).start()
    job.url = f"udpout://127.0.0.1:{vehicle.port}"
    return vehicle


def run_sitl_upload(
    job: UploadJob, autopilot: str, sim_overrides: dict[str, Any] | None = None
) -> UploadResult:
    """Start the bundled simulated vehicle at the planned home, run the job against it, stop it."""
    mission = _mission_for(job, autopilot)
    if job.monitor_timeout_s is None:
        job.monitor_timeout_s = _monitor_timeout_s(job, mission, autopilot)
    vehicle = start_bundled(job, mission, autopilot, **(sim_overrides or {}))
    job.echo(
        f"sitl: simulated {autopilot} vehicle at {mission.home_lat:.7f}, {mission.home_lon:.7f}, "
        f"{mission.home_amsl_m:g} m AMSL, speedup {job.speedup:g}, {job.url}"
    )
    try:
        return asyncio.run(run_upload(job))
    finally:
        vehicle.stop()
        job.out_dir.mkdir(parents=True, exist_ok=True)
        events = "\n".join(vehicle.autopilot.events) + "\n"
        from gcs_planner.mission.export import write_atomic

        write_atomic(job.out_dir / "sitl-events.log", events)


def run_real_sitl_upload(job: UploadJob, kind: str, speedup: float | None = None) -> UploadResult:
    """Start a real PX4 or ArduCopter SITL at the mission's home (sitl.real: PX4_SITL_DIR,
    ARDUPILOT_SITL_BIN), fly the job on it, stop it by PID whatever happens; its log goes to the
    record directory."""
    sitl = start_real(job, kind, speedup)
    try:
        return asyncio.run(run_upload(job))
    finally:
        stop_real(job, sitl)


def start_real(job: UploadJob, kind: str, speedup: float | None, what: str = "") -> Any:
    """A real SITL of `kind` at the job's mission home, the job pointed at it. `what` names the
    vehicle in an error ("vehicle 2: ")."""
    from sitl import real

    mission = _mission_for(job, kind)
    home = (mission.home_lat, mission.home_lon, float(mission.home_amsl_m))
    try:
        sitl = real.start(kind, home, speedup)  # type: ignore[arg-type]
    except real.RealSitlError as exc:
        raise VehicleError(f"--sitl {kind}: {what}{exc}") from None
    job.url, job.speedup = sitl.url, sitl.speedup
    if job.monitor_timeout_s is None:
        job.monitor_timeout_s = _monitor_timeout_s(job, mission, kind)
    job.echo(
        f"sitl: real {kind} SITL instance {sitl.instance} (sysid {sitl.sysid}) at {home[0]:.7f}, "
        f"{home[1]:.7f}, {home[2]:g} m AMSL, speedup {sitl.speedup:g}, {sitl.url}"
    )
    return sitl


def stop_real(job: UploadJob, sitl: Any) -> None:
    """Stop it by PID and keep the end of its log in the record."""
    from gcs_planner.mission.export import write_atomic

    log = sitl.log_tail(400)
    sitl.stop()
    job.out_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(job.out_dir / "sitl.log", log + "\n")
