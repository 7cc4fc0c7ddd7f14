"""The route GeoJSON writer feature by feature, from the mutation run of route_geojson.py: a route
made by hand (visits given out of order, every combination of relocated and original position, an
uncoverable checkpoint with a non-ASCII name) and the collection RFC 7946 asks for, written out
here in [lon, lat] order; sorties numbered from 1 or tagged, the uncoverable listed once."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from typing import Any

import pytest

from gcs_planner.mission.route_geojson import (
    route_geojson,
    sorties_geojson,
    write_route_geojson,
    write_sorties_geojson,
)
from gcs_planner.plan.georoute import GeoRoute, Uncoverable, Visit

HOME = (2.80, 101.50)
VISITS = (  # given out of visiting order; lat near 2.8, lon near 101.5 (a swap cannot pass)
    Visit(2, "C", 2.803, 101.503, relocated=True, original_lat=None, original_lon=101.5031),
    Visit(0, "A", 2.801, 101.501),
    Visit(4, "E", 2.805, 101.505, relocated=False, original_lat=2.8051, original_lon=101.5051),
    Visit(1, "B", 2.802, 101.502, True, 2.8021, 101.5022, offset_m=3.5, coverage_loss_pct=1.25),
    Visit(3, "D", 2.804, 101.504, relocated=True, original_lat=2.8041, original_lon=None),
)
PATH = (HOME, (2.801, 101.501), (2.802, 101.502), (2.803, 101.503), (2.804, 101.504), (2.805, 101.505))


def route(**changes: Any) -> GeoRoute:
    r = GeoRoute(
        home_lat=HOME[0],
        home_lon=HOME[1],
        home_amsl_m=40.0,
        path=PATH,
        visit_at=(-1, 0, 1, 2, 3, 4),
        visits=VISITS,
        altitude_m=25.0,
        speed_m_s=4.5,
        finish_is_start=False,
        uncoverable=(Uncoverable("Wäldchen", 2.809, 101.509),),
    )
    return replace(r, **changes)


def visit_feature(order: str, lat: float, lon: float, **props: Any) -> dict[str, Any]:
    base = {"role": "visit", "order": "ABCDE".index(order), "name": order, "relocated": False,
            "offset_m": 0.0, "coverage_loss_pct": 0.0}  # fmt: skip
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat]},
            "properties": {**base, **props}}  # fmt: skip


def expected(choice: dict[str, Any] | None = None, **route_props: Any) -> list[dict[str, Any]]:
    line = {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": [[lon, lat] for lat, lon in PATH]},
        "properties": {"role": "route", "altitude_m": 25.0, "speed_m_s": 4.5, "home": [101.50, 2.80],
                       "finish_is_start": False, **({"choice": choice} if choice else {}), **route_props},
    }  # fmt: skip
    return [
        line,
        visit_feature("A", 2.801, 101.501, **route_props),
        visit_feature("B", 2.802, 101.502, relocated=True, offset_m=3.5, coverage_loss_pct=1.25,
                      original=[101.5022, 2.8021], **route_props),
        visit_feature("C", 2.803, 101.503, relocated=True, **route_props),  # half an original: none
        visit_feature("D", 2.804, 101.504, relocated=True, **route_props),
        visit_feature("E", 2.805, 101.505, **route_props),  # not relocated: no original
    ]  # fmt: skip


UNCOVERABLE = {
    "type": "Feature",
    "geometry": {"type": "Point", "coordinates": [101.509, 2.809]},
    "properties": {"role": "uncoverable", "name": "Wäldchen", "coverage_loss_pct": 100.0},
}


@pytest.mark.parametrize("choice", [None, {}, {"w": 0.5, "k": 3}])
def test_the_collection_feature_by_feature(choice: dict[str, Any] | None) -> None:
    doc = route_geojson(route(), choice)
    assert doc == {"type": "FeatureCollection", "features": [*expected(choice), UNCOVERABLE]}


def test_the_text_is_utf8_json_indented_by_two() -> None:
    text = write_route_geojson(route(), {"w": 0.5})
    assert json.loads(text) == {"type": "FeatureCollection", "features": [*expected({"w": 0.5}), UNCOVERABLE]}
    assert text.startswith('{\n  "type": "FeatureCollection",\n  "features": [\n    {\n      "type"')
    assert '"name": "Wäldchen"' in text and text.endswith("}\n")


@pytest.mark.parametrize("bad", [{"altitude_m": math.nan}, {"path": (HOME, (math.inf, 101.5))}])
def test_a_number_json_cannot_hold_is_refused_not_written(bad: dict[str, Any]) -> None:
    with pytest.raises(ValueError, match="JSON compliant"):
        write_route_geojson(route(**bad))
    with pytest.raises(ValueError, match="JSON compliant"):
        write_sorties_geojson([route(**bad)])


def test_sorties_are_numbered_from_1_and_the_uncoverable_come_once() -> None:
    second = route(uncoverable=(Uncoverable("elsewhere", 2.7, 101.4),))
    doc = sorties_geojson([route(), second], {"w": 1})
    one, two = expected({"w": 1}, sortie=1), expected({"w": 1}, sortie=2)
    assert doc == {"type": "FeatureCollection", "features": [*one, *two, UNCOVERABLE]}


def test_tags_replace_the_sortie_number() -> None:
    tags = [{"vehicle": 1, "sortie": 1}, {"vehicle": 2, "sortie": 1}, {"vehicle": 2, "sortie": 2}]
    text = write_sorties_geojson([route(), route(), route()], tags=tags)
    want = [*expected(vehicle=1, sortie=1), *expected(vehicle=2, sortie=1), *expected(vehicle=2, sortie=2)]
    assert json.loads(text) == {"type": "FeatureCollection", "features": [*want, UNCOVERABLE]}
    assert text.startswith('{\n  "type": "FeatureCollection",\n  "features": [\n    {\n      "type"')
    assert '"name": "Wäldchen"' in text and text.endswith("}\n")


def test_no_sorties_no_features() -> None:
    assert sorties_geojson([]) == {"type": "FeatureCollection", "features": []}


def test_one_sortie_without_uncoverable() -> None:
    doc = sorties_geojson([route(uncoverable=())])
    assert doc["features"] == expected(sortie=1)
