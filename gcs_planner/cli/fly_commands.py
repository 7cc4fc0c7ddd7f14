"""`gcs-plan upload` and `gcs-plan sitl`: the flight commands (the sequence is vehicle/upload.py)."""

from __future__ import annotations

import asyncio
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from gcs_planner.cli import checks
from gcs_planner.cli.app import SITL_TARGETS, app, reports_errors
from gcs_planner.cli.args import check_options, echo_warnings, mission_from_args, plan_from_args
from gcs_planner.cli.options import FIELD_VALUES, FLEET, MISSION_BUILD, PLANNING, SORTIES, _opt, with_options
from gcs_planner.errors import OptionError

SourceArg = Annotated[
    Path, typer.Argument(help="Field GeoJSON (planned now) or a .plan / .waypoints to fly as it is.")
]
ConnectOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--connect",
        help="MAVSDK URL, e.g. udpin://0.0.0.0:14540, tcpout://127.0.0.1:5760; with --vehicles K, "
        "once per vehicle, in vehicle order.",
    ),
]
SitlOpt = Annotated[
    str | None,
    typer.Option(
        "--sitl",
        help="Fly on a simulated vehicle (implies --start): alone, the bundled one; px4 or ardupilot, "
        "a real SITL build found through PX4_SITL_DIR or ARDUPILOT_SITL_BIN (+ ARDUPILOT_PARM).",
    ),
]
OutOpt = Annotated[
    Path | None,
    typer.Option("-o", "--output", help="Record directory (mission.plan, upload.json, flight.*)."),
]
StartOpt = Annotated[
    bool, typer.Option("--start", help="Arm, start the mission and watch it to the landing.")
]
AbortOpt = Annotated[str, typer.Option("--on-abort", help="On Ctrl-C during the flight: rtl, hold or land.")]
HomeTolOpt = Annotated[
    float,
    typer.Option(
        "--home-tolerance-m", help="Refuse if the vehicle's home is farther than this from the start, m."
    ),
]
ConnTimeoutOpt = Annotated[
    float, typer.Option("--connect-timeout-s", help="Wait this long for a heartbeat, s.")
]
ReadyTimeoutOpt = Annotated[
    float, typer.Option("--ready-timeout-s", help="Wait this long for GPS fix / home, s.")
]
ArmTimeoutOpt = Annotated[
    float, typer.Option("--arm-timeout-s", help="Keep retrying arming (pre-arm checks) this long, s.")
]
NoLiveOpt = Annotated[bool, typer.Option("--no-live", help="Plain line output instead of the live panel.")]
SpeedupOpt = Annotated[
    float | None,
    typer.Option(
        "--speedup",
        help="--sitl: simulation speed-up (default: bundled 20, px4 4, ardupilot 10); with --connect to a "
        "simulator you started, its speed-up (ETAs and a fleet's takeoff slots are scaled by it).",
    ),
]
SortieOpt = Annotated[
    int | None,
    typer.Option("--sortie", help="With --endurance-s: upload (and with --start fly) only sortie K."),
]
YesOpt = Annotated[
    bool,
    typer.Option("--yes", help="Between sorties, go on without asking (the vehicle still must be ready)."),
]
ForceAutopilotOpt = Annotated[
    str | None,
    typer.Option(
        "--autopilot",
        help="Dialect if the heartbeat names neither (and the --sitl personality): px4 or ardupilot.",
    ),
]


def summarize(planned: Any, waypoints: int) -> dict[str, Any]:
    """The summary.json figures worth keeping in upload.json."""
    from gcs_planner.report.summary_json import plan_summary

    s = plan_summary(
        planned.plan,
        planned.safety,
        waypoints=waypoints,
        extra=planned.choice,
        uncoverable=planned.uncoverable,
    )
    keep = (
        "path_length_m",
        "checkpoints",
        "relocated",
        "uncoverable",
        "coverage_loss_pct",
        "min_clearance_m",
        "safety_margin_m",
        "seed",
        "search_radius_m",
        "d_weight",
    )
    return {k: s[k] for k in keep if k in s}


def _record_prefix(sitl: str | None) -> str:
    return {None: "upload", "bundled": "sitl"}.get(sitl, f"sitl-{sitl}")


FLYING = (
    _opt("connect", ConnectOpt, None),
    _opt("sitl", SitlOpt, None),
    _opt("output", OutOpt, None),
    _opt("start", StartOpt, False),
    _opt("on_abort", AbortOpt, "rtl"),
    _opt("home_tolerance_m", HomeTolOpt, 5.0),
    _opt("connect_timeout_s", ConnTimeoutOpt, 30.0),
    _opt("ready_timeout_s", ReadyTimeoutOpt, 120.0),
    _opt("arm_timeout_s", ArmTimeoutOpt, 90.0),
    _opt("no_live", NoLiveOpt, False),
    _opt("speedup", SpeedupOpt, None),
    _opt("autopilot", ForceAutopilotOpt, None),
    _opt("sortie", SortieOpt, None),
    _opt("yes", YesOpt, False),
)


@app.command()
@reports_errors
@with_options(FLYING, PLANNING, MISSION_BUILD, SORTIES, FLEET, FIELD_VALUES)
def upload(source: SourceArg, **opts: Any) -> None:
    """Upload a planned field (or a .plan/.waypoints) to a vehicle, verify it, and optionally fly it."""
    fly_source(source, opts)


@app.command()
@reports_errors
@with_options(FLYING, PLANNING, MISSION_BUILD, SORTIES, FIELD_VALUES)
def resume(
    record: Annotated[Path, typer.Argument(help="Record directory of the interrupted flight (upload -o).")],
    field: Annotated[
        Path | None, typer.Option("--field", help="The field flown (default: the one the record names).")
    ] = None,
    **opts: Any,
) -> None:
    """Plan and fly a new mission over the checkpoints an interrupted flight did not reach."""
    from gcs_planner.vehicle.resume import read_record

    done = read_record(record, field)
    left = [n for n in done.checkpoints if n not in set(done.reached)]
    typer.echo(
        f"{record}: {len(done.reached)} of {len(done.checkpoints)} checkpoints reached in "
        f"{len(done.flights)} flight(s); {len(left)} left"
    )
    if not left:
        typer.echo("nothing to resume: every checkpoint was reached")
        return
    if opts["output"] is None:
        opts["output"] = record.parent / f"{record.name}-resume"
    if len(opts["connect"] or []) > 1:
        raise OptionError("--connect: resume flies one vehicle; give one URL")
    home = _vehicle_home(done.field, opts) if opts["connect"] else None
    fly_source(done.field, opts, only=left, resumes=done.link(), home=home)


RESUME_HOME_SAME_M = 0.5  # a vehicle home this close to the start is the start


def _vehicle_home(field: Path, opts: dict[str, Any]) -> tuple[float, float, float] | None:
    """Where the vehicle stands now, when that is not the field's start: the rest is planned
    from there (the vehicle may have come down elsewhere for its battery change)."""
    import asyncio

    from gcs_planner.field.geojson import load_field
    from gcs_planner.vehicle.home_check import distance_m
    from gcs_planner.vehicle.resume import vehicle_home

    home = asyncio.run(
        vehicle_home(
            opts["connect"][0],
            opts["connect_timeout_s"],
            opts["ready_timeout_s"],
            opts["autopilot"],
            typer.echo,
        )
    )
    start = load_field(field).start
    off = distance_m(start.lat, start.lon, home[0], home[1])
    if off <= RESUME_HOME_SAME_M:
        return None
    typer.echo(f"the vehicle's home is {off:.1f} m from the field's start: planning from the vehicle's home")
    return home


def fly_source(
    source: Path,
    opts: dict[str, Any],
    only: list[str] | None = None,
    resumes: Any = None,
    home: tuple[float, float, float] | None = None,
) -> None:
    """`upload` (and `resume`, over the checkpoints `only`): checks, plan, then the flight sequence."""
    connects, sitl, output, start = (
        list(opts.pop("connect") or []),
        opts.pop("sitl"),
        opts.pop("output"),
        opts.pop("start"),
    )
    on_abort, home_tolerance_m = opts.pop("on_abort"), opts.pop("home_tolerance_m")
    connect_timeout_s, ready_timeout_s = opts.pop("connect_timeout_s"), opts.pop("ready_timeout_s")
    arm_timeout_s, no_live, speedup = opts.pop("arm_timeout_s"), opts.pop("no_live"), opts.pop("speedup")
    autopilot, sortie, yes = opts.pop("autopilot"), opts.pop("sortie"), opts.pop("yes")
    from gcs_planner.mission.files import check_set
    from gcs_planner.vehicle.home_check import check_tolerance
    from gcs_planner.vehicle.upload import (
        UploadJob,
        preflight,
        run_real_sitl_upload,
        run_sitl_upload,
        run_upload,
    )

    if bool(connects) == (sitl is not None):
        raise OptionError("pass exactly one of --connect URL or --sitl [px4|ardupilot]")
    if sitl is not None and sitl not in SITL_TARGETS:
        raise OptionError(f"--sitl: {sitl!r} is not one of px4, ardupilot (or nothing: the bundled vehicle)")
    if sitl in ("px4", "ardupilot") and autopilot is not None and autopilot != sitl:
        raise OptionError(f"--autopilot {autopilot} contradicts --sitl {sitl}")
    if on_abort not in ("rtl", "hold", "land"):
        raise OptionError(f"--on-abort: {on_abort!r} is not one of rtl, hold, land")
    if autopilot is not None and autopilot not in ("px4", "ardupilot"):
        raise OptionError(f"--autopilot: {autopilot!r} is not one of px4, ardupilot")
    for name, value in (
        ("--connect-timeout-s", connect_timeout_s),
        ("--ready-timeout-s", ready_timeout_s),
        ("--arm-timeout-s", arm_timeout_s),
        ("--speedup", 1.0 if speedup is None else speedup),
    ):
        if not (math.isfinite(value) and value > 0):
            raise OptionError(f"{name}: must be positive, got {value}")
    check_tolerance(home_tolerance_m)
    dialect = autopilot or (sitl if sitl in ("px4", "ardupilot") else "px4")
    mission_options = mission_from_args(opts, dialect)
    check_options(opts)
    vehicles = opts.get("vehicles", 1)
    if connects and len(connects) != vehicles:
        raise OptionError(
            f"--connect: {len(connects)} URL(s) given for {vehicles} vehicle(s) (--vehicles); "
            "give one --connect per vehicle"
        )
    if len(set(connects)) < len(connects):
        raise OptionError("--connect: the same URL twice; each vehicle needs its own connection")
    if sortie is not None:
        checks.integer("--sortie", sortie, 1, 10_000)
        if opts["endurance_s"] is None:
            raise OptionError("--sortie: needs --endurance-s (the sorties are planned from it)")
        if vehicles > 1:
            raise OptionError(
                "--sortie: a fleet flies every vehicle's sorties; for one sortie of one vehicle upload "
                "its mission-v<k>-<s>.plan from `plan`"
            )
    if not source.is_file():
        raise OptionError(f"{source}: no such file")
    if output is not None:
        check_set(output, ("mission.plan", "upload.json", "flight.json", "flight.geojson"))
    suffix = source.suffix.lower()
    job = UploadJob(
        source=source,
        url=connects[0] if connects else "",
        out_dir=output or Path("out") / f"{_record_prefix(sitl)}-{source.stem}",
        start=start or sitl is not None,
        on_abort=on_abort,
        home_tolerance_m=home_tolerance_m,
        connect_timeout_s=connect_timeout_s,
        ready_timeout_s=ready_timeout_s,
        arm_timeout_s=arm_timeout_s,
        live=not no_live,
        forced=autopilot,
        speedup=(speedup or 20.0) if sitl == "bundled" else (speedup or 1.0),
        echo=typer.echo,
        confirm=None if yes else _confirm,
        resumes=resumes,
    )
    planned = None
    if suffix in (".geojson", ".json"):
        job.mission_options = mission_options
        typer.echo(f"planning {source} ...")
        planned = plan_from_args(source, opts, only=only, start=home)
        echo_warnings(planned.warnings)
        job.route = planned.route
        job.plan_summary = summarize(planned, len(planned.route.path))
        p = planned.plan
        typer.echo(
            f"planned {len(p.order)} checkpoints ({int(p.relocated.sum())} relocated), "
            f"path {p.length_m:.1f} m "
            f"in {planned.elapsed_s:.1f} s"
        )
        if vehicles > 1:
            _fly_fleet(job, planned, mission_options, dialect, opts, sitl, connects, speedup)
            return
        _plan_sorties(job, planned, mission_options, dialect, opts, sortie)
    elif suffix in (".plan", ".waypoints"):
        if opts["endurance_s"] is not None:
            raise OptionError("--endurance-s: plans the sorties of a field; a mission file flies as it is")
        preflight(job)  # every check of the file, before any connection: exit 2, nothing sent
    else:
        raise OptionError(f"{source.name}: upload takes a field .geojson, a .plan or a .waypoints")
    job.map_page = _map_page(source, None if job.sorties else planned)  # a sortie: its own path
    typer.echo(f"record directory: {job.out_dir}")
    if sitl in ("px4", "ardupilot"):
        result = run_real_sitl_upload(job, sitl, speedup)
    elif sitl == "bundled":
        personality = autopilot or (job.loaded.dialect if job.loaded is not None else None)
        personality = personality or ("ardupilot" if suffix == ".waypoints" else "px4")
        result = run_sitl_upload(job, personality)
    else:
        result = asyncio.run(run_upload(job))
    if result.exit_code:
        raise typer.Exit(result.exit_code)


def _fly_fleet(
    job: Any,
    planned: Any,
    mopts: Any,
    dialect: str,
    opts: dict[str, Any],
    sitl: str | None,
    connects: list[str],
    speedup: float | None,
) -> None:
    """upload --vehicles K: each vehicle its route at its layer, all uploaded and verified on their
    own connections, then flown at once from their sequenced takeoff times, on one display."""
    import dataclasses
    import json

    from gcs_planner.cli.args import fleet_from_args
    from gcs_planner.cli.plan_commands import _echo_fleet
    from gcs_planner.mission.files import write_set
    from gcs_planner.mission.sorties import usable_s
    from gcs_planner.vehicle import fleet_upload

    fm = fleet_from_args(planned, mopts, dialect, opts)
    _echo_fleet(fm)
    budget = None if opts["endurance_s"] is None else usable_s(opts["endurance_s"], opts["reserve_pct"])
    jobs = []
    for k, routes in enumerate(fm.routes, 1):

        def echo(line: str, k: int = k) -> None:
            typer.echo(f"[vehicle {k}] {line}")

        summary = {**(job.plan_summary or {}), "vehicle": k, "vehicles": len(fm.routes)}
        summary.update(
            altitude_m=fm.deconfliction.altitudes_m[k - 1], takeoff_at_s=fm.deconfliction.takeoff_at_s[k - 1]
        )
        jobs.append(
            dataclasses.replace(
                job, route=routes[0], out_dir=job.out_dir / f"vehicle-{k}", echo=echo, live=False,
                plan_summary=summary, map_page=_map_page(job.source, None),
                url=connects[k - 1] if connects else "", sorties=tuple(routes) if len(routes) > 1 else (),
                sortie=None,
                budget_s=budget,
            )
        )  # fmt: skip
    typer.echo(f"record directory: {job.out_dir} (vehicle-<k>/, fleet.json)")
    takeoffs = list(fm.deconfliction.takeoff_at_s)
    if sitl == "bundled":
        results = fleet_upload.run_sitl_fleet(jobs, job.forced or "px4", takeoffs, job.live)
    elif sitl is not None:
        results = fleet_upload.run_real_sitl_fleet(jobs, sitl, takeoffs, job.live, speedup)
    else:
        results = asyncio.run(fleet_upload.run_fleet(jobs, takeoffs, job.live))
    done, fleet = fleet_upload.fleet_summary(jobs, results, dialect, fm.deconfliction)
    write_set(
        job.out_dir,
        {"fleet.json": json.dumps(fleet, indent=2) + "\n", "map.html": _fleet_map(job, planned, fm, results)},
    )
    for d in done:
        typer.echo(
            f"vehicle {d.vehicle}: {d.state}"
            + (f" ({d.flights} sorties)" if d.flights > 1 else "")
            + f", {len(d.reached)} of {len(d.reached) + len(d.missed)} checkpoints reached"
            + f" (exit {d.exit_code})"
        )
    typer.echo(f"wrote {job.out_dir}/fleet.json, map.html")
    code = max(d.exit_code for d in done)
    if code:
        raise typer.Exit(code)


def _fleet_map(job: Any, planned: Any, fm: Any, results: list[list[Any]]) -> str:
    """map.html of the record: the whole fleet's plan and flights on one page."""
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import fleet_flight_map

    routes, flights = [], []
    for rs, done in zip(fm.routes, results, strict=True):
        for s, route in enumerate(rs, 1):
            routes.append(route)
            r = done[s - 1] if s <= len(done) else None
            flights.append(None if r is None or r.report is None else (r.track or [], r.report))
    title = f"{job.source.stem}: fleet of {len(fm.routes)}"
    page = fleet_flight_map(planned, routes, fm.route_labels(), fm.missions[0][0], title, flights)
    return render_map_html(page)


def _confirm(question: str) -> bool:
    return typer.confirm(question, default=True)


def _plan_sorties(
    job: Any, planned: Any, mopts: Any, dialect: str, opts: dict[str, Any], sortie: int | None
) -> None:
    """--endurance-s: the sorties the job flies (the split priced with `dialect`'s defaults)."""
    from gcs_planner.cli.args import sorties_from_args
    from gcs_planner.cli.plan_commands import _echo_sorties

    sm = sorties_from_args(planned, mopts, dialect, opts)
    if sm is None:
        return
    _echo_sorties(sm)
    count = len(sm.routes)
    if sortie is not None and sortie > count:
        raise OptionError(f"--sortie: {sortie} is outside [1, {count}] (the plan has {count} sortie(s))")
    job.budget_s = sm.budget_s
    if sm.split is not None:
        job.sorties, job.sortie, job.route = sm.routes, sortie, sm.routes[(sortie or 1) - 1]
    else:
        job.route = sm.routes[0]


def _map_page(source: Path, planned: Any) -> Any:
    """map.html for the record: the plan (or the mission file's own path) and, later, the flight."""
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import upload_map

    def page(mission: Any, track: Any, report: Any) -> str:
        title = f"{source.stem}: {'flight' if report is not None else 'upload'}"
        return render_map_html(upload_map(mission, planned, title, track, report))

    return page


@app.command(
    context_settings={"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []},
    add_help_option=False,
)
def sitl(ctx: typer.Context) -> None:
    """Run the simulated vehicle in the foreground (same options as `python -m sitl`; --help for them)."""
    from sitl.__main__ import build_parser, main

    args = list(ctx.args)
    ns, _ = build_parser().parse_known_args(args)
    if ns.bind_host not in ("127.0.0.1", "localhost", "::1") or ns.udp_bind[0] not in (
        "127.0.0.1",
        "localhost",
    ):
        typer.echo(
            "error: gcs-plan sitl binds to loopback only (--bind-host / --udp-bind 127.0.0.1)", err=True
        )
        raise typer.Exit(2)
    raise typer.Exit(main(args))
