"""Bad input through every command: one `error:` line naming the feature or the option, a
non-zero exit, no traceback, nothing written. Field errors keep the "feature N ('name'): " prefix
that says which feature of the file is wrong (N counts from 0 in `features`)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcs_planner.cli.main import app

LON0, LAT0, D = 101.5012, 2.8167, 0.0001


def pt(role: str, dx: float, dy: float, name: str) -> dict:
    return {"type": "Feature", "properties": {"role": role, "name": name},
            "geometry": {"type": "Point", "coordinates": [LON0 + dx * D, LAT0 + dy * D]}}  # fmt: skip


def square(x0: float, y0: float, s: float, name: str) -> dict:
    ring = [
        [LON0 + x * D, LAT0 + y * D]
        for x, y in [(x0, y0), (x0 + s, y0), (x0 + s, y0 + s), (x0, y0 + s), (x0, y0)]
    ]
    return {"type": "Feature", "properties": {"role": "obstacle", "name": name},
            "geometry": {"type": "Polygon", "coordinates": [ring]}}  # fmt: skip


GOOD = {"type": "FeatureCollection", "features": [
    pt("start", 0, 0, "home"), pt("checkpoint", 5, 5, "A"), pt("checkpoint", 8, 2, "B"),
    square(3, 1, 1, "barn"),
]}  # fmt: skip


def broken(kind: str) -> tuple[dict, str]:
    """(field, the whole expected error line)."""
    doc = copy.deepcopy(GOOD)
    f = doc["features"]
    if kind == "swapped":
        f[1]["geometry"]["coordinates"] = [LAT0, LON0]
        return doc, (
            f"error: feature 1 ('A'): latitude {LON0} outside [-90, 90] "
            "(looks like [lat, lon]; GeoJSON order is [lon, lat])"
        )
    if kind == "role":
        f[2]["properties"]["role"] = "tree"
        return doc, (
            "error: feature 2 ('B'): unknown role 'tree' (expected one of start, finish, checkpoint, "
            "obstacle, boundary)"
        )
    if kind == "bowtie":
        ring = f[3]["geometry"]["coordinates"][0]
        ring[1], ring[2] = ring[2], ring[1]
        return doc, "error: feature 3 ('barn'): "
    if kind == "nan":
        f[2]["geometry"]["coordinates"] = [LON0, float("nan")]
        return doc, "error: feature 2 ('B'): "
    if kind == "in_obstacle_start":
        f[0]["geometry"]["coordinates"] = [LON0 + 3.5 * D, LAT0 + 1.5 * D]
        return doc, "error: feature 0 ('home'): start is inside obstacle 'barn' (feature 3)"
    raise AssertionError(kind)


KINDS = ["swapped", "role", "bowtie", "nan", "in_obstacle_start"]
COMMANDS = ["validate", "show", "plan", "export", "pareto", "upload"]


def argv(command: str, field: Path, out: Path) -> list[str]:
    if command == "validate":
        return [command, str(field)]
    if command == "show":
        return [command, str(field), "-o", str(out / "field.png")]
    if command == "export":
        return [command, str(field), "-o", str(out / "m.plan")]
    if command == "upload":
        return [command, str(field), "--connect", "udpin://127.0.0.1:9", "-o", str(out / "rec")]
    return [command, str(field), "-o", str(out / "dir")]


def one_error(args: list[str], code: int = 2) -> str:
    res = CliRunner().invoke(app, args)
    assert res.exit_code == code, (res.exit_code, res.output)
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert "Traceback" not in res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("kind", KINDS)
def test_a_bad_field_is_one_line_naming_the_feature(tmp_path: Path, command: str, kind: str) -> None:
    doc, expected = broken(kind)
    field = tmp_path / "field.geojson"
    field.write_text(json.dumps(doc))  # NaN as JSON's NaN token
    out = tmp_path / "out"
    out.mkdir()
    line = one_error(argv(command, field, out))
    assert line.startswith(expected) if expected.endswith(": ") else line == expected, line
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("command", COMMANDS)
def test_a_file_that_is_not_a_field(tmp_path: Path, command: str) -> None:
    out = tmp_path / "out"
    out.mkdir()
    for text, words in [
        ("{", ": not JSON: "),
        ('{"type": "Feature"}', "FeatureCollection"),
        ("[1, 2]", ""),
    ]:
        field = tmp_path / "field.geojson"
        field.write_text(text)
        line = one_error(argv(command, field, out))
        assert words in line, line
    assert list(out.iterdir()) == []


@pytest.mark.parametrize(
    "command, option, value, words",
    [
        ("plan", "--altitude-m", "-5", "--altitude-m"),
        ("export", "--speed-m-s", "nan", "--speed-m-s"),
        ("upload", "--safety-margin-m", "-1", "--safety-margin-m"),
        ("validate", "--cell-m", "0", "--cell-m"),
        ("show", "--coverage-radius-m", "inf", "--coverage-radius-m"),
        ("pareto", "--search-radius-m", "-3", "--search-radius-m"),
        ("plan", "--pick", "bogus", "--pick"),
        ("pareto", "--workers", "0", "--workers"),
        ("pareto", "--weights", "1,x", "--weights"),
        ("plan", "--end", "hover", "--end"),
        ("export", "--hold-s", "-1", "--hold-s"),
        ("upload", "--on-abort", "brake", "--on-abort"),
        ("upload", "--home-tolerance-m", "-1", "--home-tolerance-m"),
        ("plan", "--population", "100001", "--population"),
    ],
)
def test_a_bad_option_is_one_line_naming_it(
    tmp_path: Path, command: str, option: str, value: str, words: str
):
    field = tmp_path / "field.geojson"
    field.write_text(json.dumps(GOOD))
    out = tmp_path / "out"
    out.mkdir()
    line = one_error([*argv(command, field, out), option, value])
    assert words in line, line
    assert list(out.iterdir()) == []


def test_export_to_an_unknown_format(tmp_path: Path) -> None:
    field = tmp_path / "field.geojson"
    field.write_text(json.dumps(GOOD))
    line = one_error(["export", str(field), "-o", str(tmp_path / "m.txt")])
    assert line == "error: -o: cannot export to '.txt'; supported: .plan, .waypoints, .geojson, .kml"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["field.geojson"]


def test_a_missing_field_file(tmp_path: Path) -> None:
    for command in COMMANDS:
        line = one_error(argv(command, tmp_path / "nowhere.geojson", tmp_path))
        assert "nowhere.geojson" in line, (command, line)


def test_a_long_name_is_cut_in_the_prefix(tmp_path: Path) -> None:
    doc, _ = broken("swapped")
    doc["features"][1]["properties"]["name"] = "A" * 100
    field = tmp_path / "field.geojson"
    field.write_text(json.dumps(doc))
    line = one_error(["validate", str(field)])
    assert line.startswith("error: feature 1 ('" + "A" * 55 + "...'): latitude "), line


@pytest.mark.parametrize("radius, words", [(-5, "-5"), (0, "0"), ("abc", "'abc'"), (float("inf"), "inf")])
def test_a_bad_coverage_radius_names_its_feature(tmp_path: Path, radius, words: str) -> None:
    doc = copy.deepcopy(GOOD)
    doc["features"][2]["properties"]["coverage_radius_m"] = radius
    field = tmp_path / "field.geojson"
    field.write_text(json.dumps(doc))
    line = one_error(["validate", str(field)])
    assert line.startswith("error: feature 2 ('B'): coverage_radius_m"), line
    assert words in line, line


def test_any_positive_coverage_radius_is_one() -> None:
    from gcs_planner.field.geojson import parse_field

    for radius in (0.5, 1, 1e-3):  # positive: below a metre too
        doc = copy.deepcopy(GOOD)
        doc["features"][2]["properties"]["coverage_radius_m"] = radius
        assert parse_field(json.dumps(doc)).checkpoints[1].coverage_radius_m == radius


@pytest.mark.parametrize("coords", [5, "x", [1.0], [], {"lon": 1}, [LON0, "2.8"]])
def test_a_position_that_is_not_one(tmp_path: Path, coords) -> None:
    doc = copy.deepcopy(GOOD)
    doc["features"][2]["geometry"]["coordinates"] = coords
    field = tmp_path / "field.geojson"
    field.write_text(json.dumps(doc))
    assert one_error(["validate", str(field)]).startswith("error: feature 2 ('B'): ")


def test_the_swap_hint_only_where_a_swap_fits(tmp_path: Path) -> None:
    # (45, 90.5): a latitude just past the pole, read swapped [45 E, 90.5 N -> lat 45, lon 90.5] fits
    for lon, lat, hint in [(LAT0, LON0, True), (90.5, 101.0, False), (90.0, 101.0, True), (45.0, 90.5, True)]:
        doc = copy.deepcopy(GOOD)
        doc["features"][2]["geometry"]["coordinates"] = [lon, lat]
        field = tmp_path / "field.geojson"
        field.write_text(json.dumps(doc))
        line = one_error(["validate", str(field)])
        assert line.startswith(f"error: feature 2 ('B'): latitude {lat!r} outside [-90, 90]"), line
        assert ("looks like [lat, lon]" in line) == hint, line


def test_the_cuts_of_names_and_coordinates_and_which_degree_is_out(tmp_path: Path) -> None:
    field = tmp_path / "field.geojson"
    doc, _ = broken("swapped")
    doc["features"][1]["properties"]["name"] = "N" * 59  # its repr is 61 characters: cut
    field.write_text(json.dumps(doc))
    assert one_error(["validate", str(field)]).startswith("error: feature 1 ('" + "N" * 55 + "...'): ")
    doc["features"][1]["properties"]["name"] = "N" * 58  # 60: shown whole
    field.write_text(json.dumps(doc))
    assert one_error(["validate", str(field)]).startswith("error: feature 1 ('" + "N" * 58 + "'): ")
    doc = copy.deepcopy(GOOD)
    coords = ["x" * 100]
    doc["features"][2]["geometry"]["coordinates"] = coords
    field.write_text(json.dumps(doc))
    line = one_error(["validate", str(field)])
    assert line.endswith("got " + json.dumps(coords)[:60]), line
    doc["features"][2]["geometry"]["coordinates"] = [LON0, 90.5]
    field.write_text(json.dumps(doc))
    assert "latitude 90.5 outside [-90, 90]" in one_error(["validate", str(field)])
    for lat in (89.5, 90.0, -90.0):  # a latitude in range near the pole: the longitude is the one out
        doc["features"][2]["geometry"]["coordinates"] = [181.0, lat]
        field.write_text(json.dumps(doc))
        assert (
            one_error(["validate", str(field)])
            == "error: feature 2 ('B'): longitude 181.0 outside [-180, 180]"
        )
    coords = [LON0, float("nan"), 1.0] + [0.123456789] * 8  # more values than RFC 7946 needs: allowed
    text = json.dumps(coords)  # '[101.5012, NaN, 1.0, 0.123456789, ...': 124 characters, cut at 80
    assert len(text) > 81
    doc["features"][2]["geometry"]["coordinates"] = coords
    field.write_text(json.dumps(doc))
    assert one_error(["validate", str(field)]) == (
        f"error: feature 2 ('B'): non-finite coordinate {text[:80]} (NaN, infinite or too large)"
    )


def test_the_ends_of_the_degree_ranges_are_positions() -> None:
    """RFC 7946: latitude in [-90, 90], longitude in [-180, 180], both ends included."""
    from gcs_planner.field.geojson import parse_field

    for lon, lat in [(180.0, 90.0), (-180.0, -90.0), (180.0, LAT0), (LON0, -90.0)]:
        doc = copy.deepcopy(GOOD)
        doc["features"][2]["geometry"]["coordinates"] = [lon, lat]
        b = parse_field(json.dumps(doc)).checkpoints[1]
        assert (b.name, b.lon, b.lat) == ("B", lon, lat)


def test_a_duplicate_among_more_than_two_checkpoints(tmp_path: Path) -> None:
    field = tmp_path / "field.geojson"
    for spot, first in [((5, 5), "feature 1 ('A')"), ((8, 2), "feature 2 ('B')")]:
        doc = copy.deepcopy(GOOD)
        doc["features"].append(pt("checkpoint", *spot, "C"))
        field.write_text(json.dumps(doc))
        line = one_error(["validate", str(field)])
        assert line == f"error: feature 4 ('C'): duplicate checkpoint: same position as {first}", line


def test_the_start_altitude_is_read(tmp_path: Path) -> None:
    from gcs_planner.field.geojson import parse_field

    doc = copy.deepcopy(GOOD)
    doc["features"][0]["geometry"]["coordinates"] = [LON0, LAT0, 12.5]
    assert parse_field(json.dumps(doc)).start_amsl_m == 12.5
