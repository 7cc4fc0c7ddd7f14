"""`--end auto`: a closed tour returns to launch; an open path lands at its finish."""

from __future__ import annotations

from missionkit import HOME, sample_route

from gcs_planner.mission import MissionOptions, build_mission
from gcs_planner.mission.items import CMD_NAV_LAND, CMD_NAV_LOITER_UNLIM, CMD_NAV_RETURN_TO_LAUNCH, deg_to_e7


def test_auto_end_follows_the_route() -> None:
    closed = build_mission(sample_route(finish_is_start=True), MissionOptions(), "px4")
    assert closed.items[-1].command == CMD_NAV_RETURN_TO_LAUNCH
    route = sample_route(finish_is_start=False)
    open_ = build_mission(route, MissionOptions(), "ardupilot")
    last = open_.items[-1]
    assert last.command == CMD_NAV_LAND
    assert (last.x_int, last.y_int) == (deg_to_e7(route.path[-1][0]), deg_to_e7(route.path[-1][1]))
    forced = build_mission(route, MissionOptions(end="rtl"), "px4")
    assert forced.items[-1].command == CMD_NAV_RETURN_TO_LAUNCH


def test_end_loiter_loiters_at_the_finish() -> None:
    """`--end loiter`: the last item is LOITER_UNLIM at the finish (not at home), at the mission
    altitude, and no waypoint of its own is flown there first."""
    route = sample_route(finish_is_start=False)
    finish = route.path[-1]
    assert finish != (route.home_lat, route.home_lon)
    for dialect in ("px4", "ardupilot"):
        m = build_mission(route, MissionOptions(end="loiter"), dialect)  # type: ignore[arg-type]
        last = m.items[-1]
        assert last.command == CMD_NAV_LOITER_UNLIM and last.frame == 3
        assert (last.x_int, last.y_int) == (deg_to_e7(finish[0]), deg_to_e7(finish[1]))
        assert last.z == route.altitude_m
        before = m.items[-2]
        assert (before.x_int, before.y_int) != (last.x_int, last.y_int)  # the loiter itself flies there
    closed = build_mission(sample_route(), MissionOptions(end="loiter"), "px4")
    assert closed.items[-1].command == CMD_NAV_LOITER_UNLIM
    assert (closed.items[-1].x_int, closed.items[-1].y_int) == (deg_to_e7(HOME[0]), deg_to_e7(HOME[1]))


def test_end_land_lands_at_the_finish_and_rtl_flies_home() -> None:
    route = sample_route(finish_is_start=False)
    finish = route.path[-1]
    land = build_mission(route, MissionOptions(end="land"), "px4").items[-1]
    assert land.command == CMD_NAV_LAND and land.z == 0.0
    assert (land.x_int, land.y_int) == (deg_to_e7(finish[0]), deg_to_e7(finish[1]))
    rtl = build_mission(route, MissionOptions(end="rtl"), "ardupilot").items
    assert rtl[-1].command == CMD_NAV_RETURN_TO_LAUNCH and rtl[-1].frame == 2
    # an open path's finish is flown before the RTL; a closed one's (home) is not
    assert (rtl[-2].x_int, rtl[-2].y_int) == (deg_to_e7(finish[0]), deg_to_e7(finish[1]))
    closed = build_mission(sample_route(), MissionOptions(end="rtl"), "px4").items
    assert (closed[-2].x_int, closed[-2].y_int) != (deg_to_e7(HOME[0]), deg_to_e7(HOME[1]))


def test_end_loiter_through_export_at_the_field_finish(tmp_path) -> None:
    """From a field with a finish: the exported plan's loiter sits on the field's finish point."""
    import json

    from fieldkit import field_text
    from typer.testing import CliRunner

    from gcs_planner.cli.main import app
    from gcs_planner.mission import read_plan

    path = tmp_path / "f.geojson"
    path.write_text(field_text([(40, 0), (40, 40)], finish=(0, 60)))
    doc = json.loads(path.read_text())
    (fin,) = [f for f in doc["features"] if f["properties"]["role"] == "finish"]
    lon, lat = fin["geometry"]["coordinates"]
    for dialect in ("px4", "ardupilot"):
        out = tmp_path / f"{dialect}.plan"
        res = CliRunner().invoke(
            app,
            [
                "export",
                str(path),
                "-o",
                str(out),
                "--end",
                "loiter",
                "--autopilot",
                dialect,
                "--time-limit-s",
                "1",
            ],
        )
        assert res.exit_code == 0, res.output
        last = read_plan(out.read_text()).items[-1]
        assert last.command == CMD_NAV_LOITER_UNLIM
        assert (last.x_int, last.y_int) == (deg_to_e7(lat), deg_to_e7(lon))
