"""map.html in a real browser: headless Debian Chromium opens the pages from file://.

Network off (an empty network namespace, as root): no JavaScript error, the page says it is
offline and draws the metre grid and the scale bar, the DOM holds as many route, obstacle, fence
and checkpoint elements as the command's other files say, hover and click show a checkpoint's
figures, a click on the Pareto chart draws that candidate's route, a flight marks its misses, and
the screenshot is not blank. Then, with every request intercepted (no real network either): fake
tiles make it online and switchable, failing or silent tile servers make it offline, and served
over http it offers OpenStreetMap and sends the Referer OSM's servers require.
"""

from __future__ import annotations

import json
import re
import threading
from collections.abc import Iterator
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest
from browserkit import collect_offline, launch, netns_unavailable, open_page, png, unavailable
from mapkit import EVIL, MISSED, SCENARIO2, page_data, tiny_page

from gcs_planner.report.map_html import render_map_html

pytestmark = pytest.mark.skipif(unavailable() is not None, reason=str(unavailable()))

TILE_HOSTS = re.compile(r"^https://([a-z0-9-]+\.)*(openstreetmap\.org|arcgisonline\.com)/")


def field_parts() -> dict[str, int]:
    feats = json.loads(SCENARIO2.read_text())["features"]
    obstacles = [f["geometry"] for f in feats if f["properties"]["role"] == "obstacle"]
    parts = sum(len(g["coordinates"]) if g["type"] == "MultiPolygon" else 1 for g in obstacles)
    names = [f["properties"]["name"] for f in feats if f["properties"]["role"] == "checkpoint"]
    return {"obstacle": parts, "margin": parts, "boundary": 1, **{f"cp:{n}": i for i, n in enumerate(names)}}


def route_expectations(route_geojson: Path) -> tuple[dict[str, int], dict[str, Any]]:
    """Counts from route.geojson, and the first relocated visit to hover."""
    visits = [f["properties"] for f in json.loads(route_geojson.read_text())["features"][1:]]
    moved = [v for v in visits if v["relocated"]]
    counts = {"checkpoint": len(visits), "label": len(visits), "route": 1}
    counts |= {k: len(moved) for k in ("relocated", "search_circle", "reloc_arrow", "original")}
    return counts, min(moved, key=lambda v: v["order"])


@pytest.fixture(scope="module")
def offline(
    s2_plan: Path,
    s2_pareto: Path,
    s2_flight: dict[str, Any],
    s2_fleet: dict[str, Any],
    tmp_path_factory: pytest.TempPathFactory,
) -> dict[str, Any]:
    reason = netns_unavailable()
    if reason:
        pytest.skip(f"network-off run needs an empty network namespace: {reason}")
    work = tmp_path_factory.mktemp("browser")
    (work / "evil.html").write_text(tiny_page(EVIL))
    parts = field_parts()
    plan_counts, hover = route_expectations(s2_plan / "route.geojson")
    doc = json.loads((s2_pareto / "pareto.json").read_text())
    chosen = next(f for f in doc["front"] if f["index"] == doc["chosen"])
    other = min(
        (f for f in doc["front"] if f["route_latlon"] != chosen["route_latlon"]),
        key=lambda f: f["coverage_loss_pct"],
    )
    dominated = next(i for i, c in enumerate(doc["candidates"]) if c["dominated"])
    specs = [
        {
            "path": str(s2_plan / "map.html"),
            "shot": str(work / "plan.png"),
            "hover": [parts[f"cp:{hover['name']}"]],
        },
        {
            "path": str(s2_pareto / "map.html"),
            "shot": str(work / "pareto.png"),
            "candidate": other["index"],
            "dominated": dominated,
        },
        {"path": str(s2_flight["dir"] / "map.html"), "shot": str(work / "flight.png")},
        {"path": str(work / "evil.html"), "shot": str(work / "evil.png")},
        {"path": str(s2_fleet["path"]), "shot": str(work / "fleet.png")},
    ]
    pages = ("plan", "pareto", "flight", "evil", "fleet")
    facts = dict(zip(pages, collect_offline(specs, work), strict=True))
    return {
        "facts": facts,
        "parts": parts,
        "plan_counts": plan_counts,
        "hover": hover,
        "doc": doc,
        "chosen": chosen,
        "other": other,
        "dominated": dominated,
        "work": work,
    }


@pytest.mark.parametrize("page", ["plan", "pareto", "flight", "evil", "fleet"])
def test_offline_page_says_so_and_draws_without_errors(offline: dict[str, Any], page: str) -> None:
    f = offline["facts"][page]
    c = f["counts"]
    assert f["errors"] == []
    assert [r for r in f["requests"] if not r.startswith(("file:", "data:"))] == []
    assert c["online"] is False and c["mode"] == "offline" and f["mode_visible"]
    assert c["mode_text"].startswith("offline: no basemap (the browser reports no network)")
    assert c["grid"] == 1 and c["tiles"] == 0
    assert f["scale_visible"] and re.fullmatch(r"\d+ k?m", f["scale_text"])
    shot = f["screenshot"]
    assert shot["std"] > 15 and shot["colours"] > 50 and shot["top_colour_share"] < 0.9, shot


def test_offline_plan_page_counts_and_hover(offline: dict[str, Any], s2_plan: Path) -> None:
    c = offline["facts"]["plan"]["counts"]
    geofence = json.loads((s2_plan / "mission.plan").read_text())["geoFence"]
    fence = geofence["polygons"] + geofence["circles"]
    want = offline["plan_counts"] | {k: offline["parts"][k] for k in ("obstacle", "margin", "boundary")}
    want |= {"fence": len(fence), "fence_inclusion": sum(p["inclusion"] for p in fence), "track": 0}
    assert {k: c[k] for k in want} == want
    visits = sorted(
        json.loads((s2_plan / "route.geojson").read_text())["features"][1:],
        key=lambda f: f["properties"]["order"],
    )
    assert c["labels"] == [f"{v['properties']['order'] + 1}·{v['properties']['name']}" for v in visits]
    h = offline["hover"]
    radius = json.loads((s2_plan / "summary.json").read_text())["search_radius_m"]
    shown = [
        h["name"],
        f"{h['order'] + 1} of {len(visits)}",
        f"{h['offset_m']:.1f} m",
        f"{h['coverage_loss_pct']:.1f} %",
        f"{radius:.1f} m",
    ]
    for text in offline["facts"]["plan"]["hover"].values():
        assert all(s in text for s in shown), (shown, text)
    for text in offline["facts"]["plan"]["popup"].values():
        assert all(s in text for s in shown), (shown, text)


def test_offline_pareto_click_draws_that_candidate(offline: dict[str, Any]) -> None:
    p = offline["facts"]["pareto"]["pareto"]
    chosen, other = offline["chosen"], offline["other"]
    before, after = p["before"], p["after"]
    assert (
        before["candidate"] == str(offline["doc"]["chosen"]) and before["plan"] == f"cand-{chosen['index']}"
    )
    assert before["checkpoint"] == len(chosen["visiting_order"]) and before["fence"] == 0
    assert before["relocated"] == len(chosen["relocations"])
    assert before["search_circle"] == (len(chosen["relocations"]) if chosen["R"] > 0 else 0)
    assert after["candidate"] == str(other["index"]) and after["plan"] == f"cand-{other['index']}"
    assert after["route_d"] != before["route_d"]
    assert after["checkpoint"] == len(other["visiting_order"])
    assert after["relocated"] == len(other["relocations"])
    assert after["search_circle"] == (len(other["relocations"]) if other["R"] > 0 else 0)  # no circle at R 0
    assert [label.split("·", 1)[1] for label in after["labels"]] == other["visiting_order"]
    assert p["selected"] == [f"gcs-cand-{other['index']}"]
    assert f"{other['path_length_m']:.1f} m" in p["cand_info"]
    assert p["after_dominated"]["candidate"] == after["candidate"]  # a dominated point draws nothing
    assert p["after_dominated"]["route_d"] == after["route_d"]


def test_offline_flight_page_marks_reached_and_missed(
    offline: dict[str, Any], s2_flight: dict[str, Any]
) -> None:
    c = offline["facts"]["flight"]["counts"]
    report = s2_flight["report"]
    assert c["track"] == 1 and c["route"] == 1
    assert c["reached"] == report["checkpoints_reached"] == 50 - len(MISSED)
    assert c["missed"] == len(MISSED) and c["unverified"] == 0


def test_offline_fleet_page_draws_every_route_and_track_and_judges_each_vehicle(
    offline: dict[str, Any], s2_fleet: dict[str, Any]
) -> None:
    """Three routes in three colours, a track for each of the two that flew, vehicle 1's misses
    marked, vehicle 3's checkpoints unverified (it never took off)."""
    c = offline["facts"]["fleet"]["counts"]
    flown = [f for f in s2_fleet["flights"] if f is not None]
    reports = [r for _, r in flown]
    assert c["route"] == 3 and c["track"] == 2
    assert sorted(c["groups"]) == ["vehicle 1", "vehicle 2", "vehicle 3"]
    judged_missed = [ch["name"] for ch in reports[0]["checkpoints"] if ch["status"] == "missed"]
    assert judged_missed and set(judged_missed) <= set(s2_fleet["missed"])  # the swerve did miss
    assert reports[1]["checkpoints_missed"] == 0
    assert sorted(c["missed_names"]) == sorted(judged_missed)
    assert c["reached"] == sum(r["checkpoints_reached"] for r in reports)
    assert c["unverified"] == len(s2_fleet["routes"][2].visits) > 0
    assert c["checkpoint"] == 50
    colour = dict(map(tuple, c["route_strokes"]))
    assert len(set(colour.values())) == 3  # one colour per vehicle
    assert sorted(g for g, _ in c["track_strokes"]) == ["vehicle 1", "vehicle 2"]
    assert all(stroke == colour[g] for g, stroke in c["track_strokes"])  # a track in its route's colour


def test_offline_names_are_text_not_markup(offline: dict[str, Any]) -> None:
    c = offline["facts"]["evil"]["counts"]
    assert c["labels"] == [f"1·{EVIL}"] and c["groups"] == [EVIL]
    assert c["injected_img"] == 0


# ---------------------------------------------------------------- with interception: online modes


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = launch(pw)
        yield b
        b.close()


def tiles(ctx: Any, how: str, seen: list[dict[str, Any]]) -> None:
    """Every request leaving the page: tiles answered `how`, loopback passed, anything else refused."""
    street, sat = png((200, 230, 200)), png((90, 110, 80))
    hung: list[Any] = []

    def handle(route: Any) -> None:
        req = route.request
        if req.url.startswith(("file:", "data:", "http://127.0.0.1")):
            route.continue_()
        elif TILE_HOSTS.match(req.url):
            seen.append({"url": req.url, "referer": req.headers.get("referer")})
            if how == "serve":
                route.fulfill(
                    status=200, content_type="image/png", body=sat if "Imagery" in req.url else street
                )
            elif how == "fail":
                route.abort("namenotresolved")
            else:
                hung.append(route)  # never answered
        else:
            route.abort("blockedbyclient")

    ctx.route("**/*", handle)


def test_fake_tiles_make_it_online_and_switchable(browser: Any, s2_plan: Path) -> None:
    seen: list[dict[str, Any]] = []
    ctx, page, log = open_page(
        browser, (s2_plan / "map.html").resolve().as_uri(), partial(tiles, how="serve", seen=seen)
    )
    try:
        c = {"mode": page.get_attribute("body", "data-basemap-mode"), "text": page.inner_text("#gcs-mode")}
        assert c == {"mode": "online", "text": "online: Streets (Esri World Street Map) basemap"}
        page.wait_for_function("document.querySelectorAll('img.leaflet-tile-loaded').length > 0")
        assert page.eval_on_selector_all("canvas.gcs-grid", "e => e.length") == 0
        layers = page.eval_on_selector_all(
            ".leaflet-control-layers-base label", "e => e.map(l => l.textContent.trim())"
        )
        assert layers == [
            "Streets (Esri World Street Map)",
            "Satellite (Esri World Imagery)",
            "Plain background, metre grid",
        ]
        assert not any("openstreetmap" in s["url"] for s in seen)  # from file:// OSM would refuse us
        page.click(".leaflet-control-layers-base label:has-text('Satellite') input")
        satellite = "online: Satellite (Esri World Imagery) basemap"
        page.wait_for_function(f"document.getElementById('gcs-mode').textContent === {satellite!r}")
        assert any("World_Imagery" in s["url"] for s in seen)
        page.click(".leaflet-control-layers-base label:has-text('Plain') input")
        assert page.eval_on_selector_all("canvas.gcs-grid", "e => e.length") == 1
        assert log["errors"] == []
    finally:
        ctx.close()


@pytest.mark.parametrize("how", ["fail", "hang"])
def test_unreachable_tiles_fall_back_to_the_grid(
    browser: Any, s2_plan: Path, tmp_path: Path, how: str
) -> None:
    data = page_data((s2_plan / "map.html").read_text())
    data["tile_timeout_ms"] = 1500
    page_file = tmp_path / "map.html"
    page_file.write_text(render_map_html(data))  # type: ignore[arg-type]
    seen: list[dict[str, Any]] = []
    ctx, page, log = open_page(browser, page_file.resolve().as_uri(), partial(tiles, how=how, seen=seen))
    try:
        c = page.evaluate(
            "() => ({online: navigator.onLine, mode: document.body.dataset.basemapMode,"
            " text: document.getElementById('gcs-mode').textContent})"
        )
        reason = "4 tiles failed" if how == "fail" else "no tile in 1.5 s"
        assert c["online"] is True and c["mode"] == "offline", c
        assert c["text"].startswith(f"offline: no basemap ({reason})"), c
        assert page.eval_on_selector_all("canvas.gcs-grid", "e => e.length") == 1
        assert page.eval_on_selector_all("img.leaflet-tile", "e => e.length") == 0
        assert seen and log["errors"] == []
    finally:
        ctx.close()


def test_served_over_http_it_offers_openstreetmap_with_a_referer(browser: Any, s2_plan: Path) -> None:
    server = ThreadingHTTPServer(("127.0.0.1", 0), partial(QuietHandler, directory=str(s2_plan)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    seen: list[dict[str, Any]] = []
    try:
        url = f"http://127.0.0.1:{server.server_port}/map.html"
        ctx, page, log = open_page(browser, url, partial(tiles, how="serve", seen=seen))
        try:
            assert page.inner_text("#gcs-mode") == "online: OpenStreetMap basemap"
            osm = [s for s in seen if "tile.openstreetmap.org" in s["url"]]
            assert osm and all((s["referer"] or "").startswith("http://127.0.0.1") for s in osm), osm[:2]
            assert log["errors"] == []
        finally:
            ctx.close()
    finally:
        server.shutdown()
        server.server_close()


class QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass
