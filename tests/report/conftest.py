"""Map pages made the way a user makes them (the CLI on the bundled scenario 2) plus a flight page
from a synthetic track judged by the real flight report, shared by the unit and browser tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from mapkit import MISSED, ROOT, SCENARIO2, synthetic_track
from signalguard import sigint_given_back  # noqa: F401


def gcs(*args: str) -> None:
    run = subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args], cwd=ROOT, capture_output=True, text=True, timeout=900
    )
    assert run.returncode == 0, run.stderr[-3000:]


@pytest.fixture(scope="session")
def s2_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("s2-plan")
    gcs("plan", str(SCENARIO2), "-o", str(out))
    return out


@pytest.fixture(scope="session")
def s2_pareto(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("s2-pareto")
    gcs("pareto", str(SCENARIO2), "-o", str(out), "--r-steps", "4", "--weights", "0,0.5,16", "--workers", "1")
    return out


@pytest.fixture(scope="session")
def s2_planned() -> Any:
    from gcs_planner.plan.pipeline import plan_field
    from gcs_planner.plan.planner import PlanOptions

    return plan_field(SCENARIO2, PlanOptions())


@pytest.fixture(scope="session")
def s2_flight(s2_planned: Any, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A flight page: mission as built for PX4, track with two misses, report by build_report."""
    from gcs_planner.cli.fly_commands import _map_page
    from gcs_planner.mission import build_mission
    from gcs_planner.mission.items import MissionOptions
    from gcs_planner.plan.flight_time import VehicleLimits
    from gcs_planner.vehicle.flight_report import FlightOutcome, build_report, ref_from_route
    from gcs_planner.vehicle.record import Recorder

    mopts = MissionOptions()
    mission = build_mission(s2_planned.route, mopts, "px4")
    ref = ref_from_route(s2_planned.route, mission, VehicleLimits("px4"))
    track = synthetic_track(s2_planned.route, MISSED)
    report = build_report(ref, track, FlightOutcome(completed=True, landed=True, disarmed=True))
    out = tmp_path_factory.mktemp("s2-flight")
    rec = Recorder(out, map_page=_map_page(SCENARIO2, s2_planned))
    rec.start(mission, url="test://", autopilot="px4", source=str(SCENARIO2), plan_summary=None)
    before = (out / "map.html").read_text()
    rec.flight(track, report)
    return {"dir": out, "report": report, "track": track, "mission": mission, "before": before}


@pytest.fixture(scope="session")
def s2_fleet(s2_planned: Any, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A fleet of three on scenario 2 after its flight: vehicle 1 flew swerving at its second and
    fifth checkpoints (the report judges which it missed), vehicle 2 flew it all, vehicle 3 never
    took off."""
    from gcs_planner.cli.args import fleet_from_args
    from gcs_planner.mission.items import MissionOptions
    from gcs_planner.plan.flight_time import VehicleLimits
    from gcs_planner.report.map_html import render_map_html
    from gcs_planner.report.map_layers import fleet_flight_map
    from gcs_planner.vehicle.flight_report import FlightOutcome, build_report, ref_from_route

    mopts = MissionOptions()
    opts = {"vehicles": 3, "endurance_s": None, "reserve_pct": 20.0, "path_planner": "visibility"}
    fm = fleet_from_args(s2_planned, mopts, "px4", opts)
    routes = [rs[0] for rs in fm.routes]
    labels = [f"vehicle {k}" for k in (1, 2, 3)]
    missed = tuple(v.name for v in sorted(routes[0].visits, key=lambda v: v.order)[1:5:3])
    flights: list[Any] = []
    for k, (route, ms) in enumerate(zip(routes, fm.missions, strict=True), 1):
        if k == 3:
            flights.append(None)
            continue
        track = synthetic_track(route, missed if k == 1 else ())
        ref = ref_from_route(route, ms[0], VehicleLimits("px4"))
        done = FlightOutcome(completed=True, landed=True, disarmed=True)
        flights.append((track, build_report(ref, track, done)))
    page = fleet_flight_map(s2_planned, routes, labels, fm.missions[0][0], "scenario2: fleet of 3", flights)
    out = tmp_path_factory.mktemp("s2-fleet") / "map.html"
    out.write_text(render_map_html(page))
    return {"path": out, "page": page, "routes": routes, "flights": flights, "missed": missed}
