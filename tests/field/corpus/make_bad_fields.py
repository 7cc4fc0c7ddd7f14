"""Regenerate the corpus of bad fields: `python tests/field/corpus/make_bad_fields.py`.

Each file breaks exactly one rule; EXPECTED maps it to the message `validate` must print.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent / "bad"
LON0, LAT0 = 101.5012, 2.8167
D = 0.0001  # ~11 m


def base() -> dict:
    def pt(role: str, dx: float, dy: float, name: str | None = None) -> dict:
        props = {"role": role} | ({"name": name} if name else {})
        return {
            "type": "Feature",
            "properties": props,
            "geometry": {"type": "Point", "coordinates": [LON0 + dx * D, LAT0 + dy * D]},
        }

    def square(role: str, x0: float, y0: float, s: float, name: str) -> dict:
        ring = [
            [LON0 + x * D, LAT0 + y * D]
            for x, y in [(x0, y0), (x0 + s, y0), (x0 + s, y0 + s), (x0, y0 + s), (x0, y0)]
        ]
        return {
            "type": "Feature",
            "properties": {"role": role, "name": name},
            "geometry": {"type": "Polygon", "coordinates": [ring]},
        }

    return {
        "type": "FeatureCollection",
        "features": [
            pt("start", 0, 0, "home"),
            pt("checkpoint", 5, 5, "A"),
            pt("checkpoint", 8, 2, "B"),
            square("obstacle", 3, 1, 1, "barn"),
            square("boundary", -3, -3, 15, "block"),
        ],
    }


def variants() -> dict[str, tuple[dict | str, str]]:
    out: dict[str, tuple[dict | str, str]] = {}

    def v(name: str, expected: str):
        doc = base()

        def deco(fn):
            res = fn(doc)
            out[name] = (res if res is not None else doc, expected)
            return fn

        return deco

    out["not_json"] = ("{ this is not json", "not JSON")
    out["not_geojson"] = ('{"hello": 1}', "not GeoJSON")
    out["not_collection"] = (
        '{"type": "Feature", "properties": {}, "geometry": null}',
        "not a FeatureCollection",
    )

    @v("no_start", "no start point")
    def _(d):
        d["features"].pop(0)

    @v("two_starts", "2 start points")
    def _(d):
        d["features"].append(copy.deepcopy(d["features"][0]))

    @v("unknown_role", "unknown role 'tree'")
    def _(d):
        d["features"][3]["properties"]["role"] = "tree"

    @v("nan_coordinate", "non-finite coordinate")
    def _(d):
        return json.dumps(d).replace(str(LON0 + 5 * D), "NaN", 1)

    @v("latitude_out_of_range", "latitude 95.0 outside [-90, 90]")
    def _(d):
        d["features"][1]["geometry"]["coordinates"] = [10.0, 95.0]

    @v("longitude_out_of_range", "longitude 200.0 outside [-180, 180]")
    def _(d):
        d["features"][1]["geometry"]["coordinates"] = [200.0, 2.8]

    @v("swapped_lat_lon", "looks like [lat, lon]")
    def _(d):
        d["features"][1]["geometry"]["coordinates"] = [LAT0, LON0]

    @v("self_intersecting_polygon", "invalid polygon: self-intersection at lon")
    def _(d):
        ring = d["features"][3]["geometry"]["coordinates"][0]
        ring[1], ring[2] = ring[2], ring[1]

    @v("start_inside_obstacle", "start is inside obstacle 'barn'")
    def _(d):
        d["features"][0]["geometry"]["coordinates"] = [LON0 + 3.5 * D, LAT0 + 1.5 * D]

    @v("finish_outside_boundary", "finish is outside the boundary")
    def _(d):
        d["features"].append(
            {
                "type": "Feature",
                "properties": {"role": "finish"},
                "geometry": {"type": "Point", "coordinates": [LON0 + 20 * D, LAT0]},
            }
        )

    @v("checkpoint_outside_boundary", "checkpoint is outside the boundary")
    def _(d):
        d["features"][2]["geometry"]["coordinates"] = [LON0 + 30 * D, LAT0]

    @v("duplicate_checkpoints", "duplicate checkpoint")
    def _(d):
        d["features"][2]["geometry"]["coordinates"] = d["features"][1]["geometry"]["coordinates"]

    @v("grid_too_large", "use --cell-m")
    def _(d):
        d["mission"] = {"cell_m": 0.05}

    @v("no_checkpoints", "no checkpoints")
    def _(d):
        del d["features"][1:3]

    @v("bad_mission_value", "mission.altitude_m: -5.0 is outside")
    def _(d):
        d["mission"] = {"altitude_m": -5.0}

    @v("unknown_mission_option", "mission.height_m: unknown mission option")
    def _(d):
        d["mission"] = {"height_m": 30}

    @v("polygon_role_on_point", "role 'obstacle' needs a Polygon or MultiPolygon")
    def _(d):
        d["features"][1]["properties"]["role"] = "obstacle"

    @v("two_boundaries", "2 boundaries")
    def _(d):
        d["features"].append(copy.deepcopy(d["features"][4]))

    @v("start_in_safety_margin", "within the 2 m safety margin of obstacle 'barn'")
    def _(d):
        d["features"][0]["geometry"]["coordinates"] = [LON0 + 2.9 * D, LAT0 + 1.5 * D]

    @v("too_far_from_start", "km from the start")
    def _(d):
        d["features"].pop(4)
        d["features"][2]["geometry"]["coordinates"] = [LON0 + 0.3, LAT0]

    @v("enclosed_checkpoint", "checkpoint is enclosed by obstacles or the boundary")
    def _(d):
        outer = [(6.5, 0.5), (9.5, 0.5), (9.5, 3.5), (6.5, 3.5), (6.5, 0.5)]
        hole = [(7.3, 1.3), (7.3, 2.7), (8.7, 2.7), (8.7, 1.3), (7.3, 1.3)]
        rings = [[[LON0 + x * D, LAT0 + y * D] for x, y in r] for r in (outer, hole)]
        d["features"].append(
            {
                "type": "Feature",
                "properties": {"role": "obstacle", "name": "walled yard"},
                "geometry": {"type": "Polygon", "coordinates": rings},
            }
        )

    @v("duplicate_checkpoint_names", "duplicate checkpoint name 'A' (also feature 1)")
    def _(d):
        d["features"][2]["properties"]["name"] = "A"

    @v("default_name_taken", "duplicate checkpoint name 'P2' (also feature 1)")
    def _(d):
        d["features"][1]["properties"]["name"] = "P2"
        del d["features"][2]["properties"]["name"]  # the second checkpoint: its default name is P2

    @v("zero_area_obstacle", "polygon has zero area: its vertices lie on one line")
    def _(d):
        ring = [[LON0 + x * D, LAT0 + x * D] for x in (3, 4, 5, 3)]
        d["features"][3]["geometry"]["coordinates"] = [ring]

    huge = base()
    huge["features"][1]["geometry"]["coordinates"][0] = 424242
    out["huge_coordinate"] = (json.dumps(huge).replace("424242", "1" * 400), "non-finite coordinate")
    huge = base() | {"mission": {"altitude_m": 424242}}
    out["huge_mission_value"] = (
        json.dumps(huge).replace("424242", "9" * 400),
        "mission.altitude_m: must be a finite number",
    )
    return out


EXPECTED = {name: expected for name, (_, expected) in variants().items()}

if __name__ == "__main__":
    HERE.mkdir(parents=True, exist_ok=True)
    for name, (doc, _) in variants().items():
        text = doc if isinstance(doc, str) else json.dumps(doc, indent=1)
        (HERE / f"{name}.geojson").write_text(text + "\n")
    (HERE.parent / "good_small.geojson").write_text(json.dumps(base(), indent=1) + "\n")
    print(f"wrote {len(EXPECTED)} bad fields")
