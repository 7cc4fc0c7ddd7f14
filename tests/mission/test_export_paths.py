"""Where exports go and what comes back, from the mutation run of export.py: the format picked by
the extension in any case, each file read by a reader of its own format (json, pymavlink, the XML
parser), sortie files named X-1 ... X-n or as given, one .geojson for all sorties, and the loader's
messages written out whole."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from missionkit import sample_route
from pymavlink import mavwp

from gcs_planner.errors import MissionFileError, OptionError, OutputError
from gcs_planner.mission import MissionOptions
from gcs_planner.mission.export import export_mission, export_sorties, load_mission_file, sortie_paths

OPTS = MissionOptions(hold_s=3.0)
FORMATS = ".plan, .waypoints, .geojson, .kml"
ONE, TWO = sample_route(), sample_route(finish_is_start=False)  # two sorties told apart by the finish


def waypoint_rows(path: Path) -> list:
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [loader.wp(i) for i in range(loader.count())]


def finish_of_plan(path: Path) -> list[float]:
    items = json.loads(path.read_text())["mission"]["items"]
    return [i["params"][4:6] for i in items if i["frame"] == 3][-1]


@pytest.mark.parametrize("suffix", [".PLAN", ".Waypoints", ".GeoJSON", ".KML"])
def test_the_extension_picks_the_format_in_any_case(tmp_path: Path, suffix: str) -> None:
    out = export_mission(ONE, tmp_path / f"m{suffix}", OPTS, "ardupilot")
    assert out == tmp_path / f"m{suffix}" and [p.name for p in tmp_path.iterdir()] == [out.name]
    text = out.read_text()
    if suffix == ".PLAN":
        doc = json.loads(text)
        assert doc["fileType"] == "Plan" and doc["mission"]["firmwareType"] == 3  # ArduPilot
        holds = [i["params"][0] for i in doc["mission"]["items"] if i["command"] == 16]
        assert [h for h in holds if h] == [3, 3, 3]
    elif suffix == ".Waypoints":
        rows = waypoint_rows(out)
        assert text.startswith("QGC WPL 110\n") and rows[0].command == 16
        assert [r.param1 for r in rows if r.command == 16 and r.param1] == [3, 3, 3]  # the corners: 0
    elif suffix == ".GeoJSON":
        doc = json.loads(text)
        assert doc["type"] == "FeatureCollection" and doc["features"][0]["properties"]["role"] == "route"
    else:
        assert ET.fromstring(text).tag == "{http://www.opengis.net/kml/2.2}kml"


def test_the_autopilot_is_passed_on(tmp_path: Path) -> None:
    doc = json.loads(export_mission(ONE, tmp_path / "m.plan", OPTS, "px4").read_text())
    assert doc["mission"]["firmwareType"] == 12


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("m", f"cannot export to 'a file without extension' (m); supported: {FORMATS}"),
        ("m.TXT", f"cannot export to '.txt' (m.TXT); supported: {FORMATS}"),
    ],
)
def test_an_unknown_extension_is_named(tmp_path: Path, name: str, message: str) -> None:
    with pytest.raises(OptionError) as err:
        export_mission(ONE, tmp_path / name, OPTS, "px4")
    assert str(err.value) == message and list(tmp_path.iterdir()) == []


def test_a_missing_directory_is_named(tmp_path: Path) -> None:
    with pytest.raises(OptionError) as err:
        export_mission(ONE, tmp_path / "nope" / "m.plan", OPTS, "px4")
    assert str(err.value) == f"output directory {str(tmp_path / 'nope')!r} does not exist"


def test_a_directory_in_the_way_is_not_replaced(tmp_path: Path) -> None:
    (tmp_path / "m.plan").mkdir()
    with pytest.raises(OutputError, match="not a regular file; nothing was written"):
        export_mission(ONE, tmp_path / "m.plan", OPTS, "px4")
    assert (tmp_path / "m.plan").is_dir()


def test_sortie_paths() -> None:
    d = Path("out")
    assert sortie_paths(d / "X.plan", 3) == [d / "X-1.plan", d / "X-2.plan", d / "X-3.plan"]
    assert sortie_paths(d / "X.waypoints", 1) == [d / "X-1.waypoints"]
    assert sortie_paths(d / "X.plan", 0) == []
    assert sortie_paths(d / "X.GeoJSON", 3) == [d / "X.GeoJSON"]
    assert sortie_paths(d / "X.abc", 2) == [d / "X-1.abc", d / "X-2.abc"]  # only a .geojson holds them all


def test_one_file_per_sortie_each_its_own_route(tmp_path: Path) -> None:
    got = export_sorties([ONE, TWO], tmp_path / "s.plan", OPTS, "px4")
    assert got == [tmp_path / "s-1.plan", tmp_path / "s-2.plan"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s-1.plan", "s-2.plan"]
    assert finish_of_plan(got[0]) != finish_of_plan(got[1])
    assert finish_of_plan(got[1]) == [2.8995, 101.699]  # TWO's finish
    assert json.loads(got[0].read_text())["mission"]["firmwareType"] == 12


def test_sortie_files_may_be_named(tmp_path: Path) -> None:
    got = export_sorties([ONE, TWO], tmp_path / "f.waypoints", OPTS, "ardupilot", names=["f-v1.waypoints", "f-v2.waypoints"])  # fmt: skip # noqa: E501
    assert got == [tmp_path / "f-v1.waypoints", tmp_path / "f-v2.waypoints"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f-v1.waypoints", "f-v2.waypoints"]
    one, two = waypoint_rows(got[0]), waypoint_rows(got[1])
    assert [r.param1 for r in one if r.command == 16 and r.param1] == [3, 3, 3]
    assert (round(two[-1].x, 4), round(two[-1].y, 4)) == (2.8995, 101.699)  # lands at TWO's finish
    assert (round(one[-1].x, 4), round(one[-1].y, 4)) != (2.8995, 101.699)


def test_a_sortie_without_a_name_is_not_left_out(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        export_sorties([ONE, TWO], tmp_path / "f.plan", OPTS, "px4", names=["f-v1.plan"])
    assert list(tmp_path.iterdir()) == []


def test_all_sorties_go_in_one_geojson_whatever_the_names(tmp_path: Path) -> None:
    tags = [{"vehicle": 1, "sortie": 1}, {"vehicle": 2, "sortie": 1}]
    got = export_sorties([ONE, TWO], tmp_path / "f.geojson", OPTS, "px4", names=["a", "b"], tags=tags)
    assert got == [tmp_path / "f.geojson"] and [p.name for p in tmp_path.iterdir()] == ["f.geojson"]
    routes = [f for f in json.loads(got[0].read_text())["features"] if f["properties"]["role"] == "route"]
    assert [r["properties"]["vehicle"] for r in routes] == [1, 2]
    assert routes[1]["geometry"]["coordinates"][-1] == [101.699, 2.8995]


@pytest.mark.parametrize(
    ("name", "message"),
    [("s", "cannot export to 'a file without extension' (s)"), ("s.Txt", "cannot export to '.txt' (s.Txt)")],
)
def test_sorties_to_an_unknown_extension(tmp_path: Path, name: str, message: str) -> None:
    with pytest.raises(OptionError) as err:
        export_sorties([ONE], tmp_path / name, OPTS, "px4")
    assert str(err.value) == message and list(tmp_path.iterdir()) == []


HOME = "0\t1\t0\t16\t0\t0\t0\t0\t2.9\t101.7\t40\t1"
TAKEOFF = "1\t0\t3\t22\t0\t0\t0\t0\t2.9\t101.7\t20\t1"


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def test_a_waypoints_file_is_for_ardupilot_unless_told(tmp_path: Path) -> None:
    path = write(tmp_path, "m.WAYPOINTS", f"QGC WPL 110\n{HOME}\n{TAKEOFF}\n")
    m = load_mission_file(path)
    assert m.dialect == "ardupilot" and [it.command for it in m.items] == [16, 22]
    m = load_mission_file(path, "px4")
    assert m.dialect == "px4" and [it.command for it in m.items] == [22]


def test_a_plan_says_its_autopilot(tmp_path: Path) -> None:
    out = export_mission(ONE, tmp_path / "m.Plan", OPTS, "px4")
    assert load_mission_file(out).dialect == "px4" and load_mission_file(out, "px4").dialect == "px4"
    with pytest.raises(MissionFileError) as err:
        load_mission_file(out, "ardupilot")
    assert str(err.value) == "m.Plan is a px4 plan, not for ardupilot"
    ardu = export_mission(ONE, tmp_path / "a.plan", OPTS, "ardupilot")
    assert load_mission_file(ardu, "ardupilot").dialect == "ardupilot"
    with pytest.raises(MissionFileError) as err:
        load_mission_file(ardu, "px4")
    assert str(err.value) == "a.plan is a ardupilot plan, not for px4"


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        ("m.plan", "[]", "m.plan: not a .plan file: the top level must be a JSON object"),
        ("m.waypoints", "QGC WPL 100\n", "m.waypoints: not a .waypoints file: first line is 'QGC WPL 100', "
         "expected 'QGC WPL 110'"),
        ("m.waypoints", f"QGC WPL 110\n{HOME}\n",
         "m.waypoints: it has no mission items; nothing was uploaded"),
    ],
)  # fmt: skip
def test_a_bad_file_is_named(tmp_path: Path, name: str, data: str, message: str) -> None:
    with pytest.raises(MissionFileError) as err:
        load_mission_file(write(tmp_path, name, data))
    assert str(err.value) == message


def test_what_cannot_be_read_is_named(tmp_path: Path) -> None:
    with pytest.raises(OptionError) as opt:
        load_mission_file(tmp_path / "m.kml")
    assert str(opt.value) == "cannot load a mission from 'm.kml'; supported: .plan, .waypoints"
    missing = tmp_path / "gone.plan"
    with pytest.raises(MissionFileError) as err:
        load_mission_file(missing)
    assert str(err.value) == f"cannot read {missing}: [Errno 2] No such file or directory: '{missing}'"
    binary = write(tmp_path, "b.plan", b"\xff{}")
    with pytest.raises(MissionFileError) as err:
        load_mission_file(binary)
    assert str(err.value) == (
        f"cannot read {binary}: 'utf-8' codec can't decode byte 0xff in position 0: invalid start byte"
    )
