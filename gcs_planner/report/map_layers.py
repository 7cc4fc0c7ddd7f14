"""The pipeline's values -> the data map.html draws (`MapData`), for `plan`, `pareto` and `upload`.

Geometry comes from the same objects the files beside the map are written from: the field (raw
obstacles and boundary, lat/lon as drawn), the Scene (the safety margin, grown in ENU metres and
projected back), the GeoRoute (path and visits), the Mission (the fence exactly as uploaded) and
the flight report (reached / missed as judged from the track).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from shapely.geometry import MultiPolygon, Polygon

from gcs_planner.coverage.pareto import Candidate
from gcs_planner.field.geojson import Field
from gcs_planner.field.scene import QUAD_SEGS, Scene
from gcs_planner.mission.fence import zone_ring
from gcs_planner.mission.items import Mission
from gcs_planner.plan.georoute import GeoRoute, to_georoute
from gcs_planner.plan.pipeline import Planned
from gcs_planner.plan.planner import Plan
from gcs_planner.report.map_assets import basemaps
from gcs_planner.report.map_data import (
    Area,
    CheckpointMark,
    FenceZone,
    Flight,
    FlightVisit,
    LatLon,
    MapData,
    Pareto,
    ParetoPoint,
    Place,
    PlanView,
    Relocation,
    Ring,
    TrackLine,
)
from gcs_planner.vehicle.flight_report import TrackPoint, ref_from_mission

TILE_TIMEOUT_MS = 8000
ROUTE_GROUP = "route"  # the one colour group until sorties and fleets split a route


def _rings(poly: Polygon, flip: bool) -> list[Ring]:
    """Exterior then holes as [lat, lon]; `flip` for shapely geometry held in (lon, lat)."""
    out = []
    for ring in (poly.exterior, *poly.interiors):
        xy = np.asarray(ring.coords)[:, :2]
        out.append([[float(a), float(b)] for a, b in (xy[:, ::-1] if flip else xy)])
    return out


def _parts(geom: Polygon | MultiPolygon) -> list[Polygon]:
    return list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]


def _enu_to_latlon(scene: Scene, poly: Polygon) -> list[Ring]:
    return [
        [[float(a), float(b)] for a, b in scene.frame.latlon(np.asarray(ring.coords))]
        for ring in (poly.exterior, *poly.interiors)
    ]


def _field_layers(scene: Scene, title: str) -> dict[str, Any]:
    """Boundary, obstacles, their margins, start / finish and the checkpoint table."""
    fld: Field = scene.field
    margin = scene.mission.safety_margin_m
    obstacles = [
        Area(name=a.name, polygons=[_rings(p, flip=True) for p in _parts(a.geometry)]) for a in fld.obstacles
    ]
    margins = (
        [
            Area(name=name, polygons=[_enu_to_latlon(scene, part.buffer(margin, quad_segs=QUAD_SEGS))])
            for part, name in zip(scene.obstacles, scene.obstacle_names, strict=True)
        ]
        if margin > 0
        else []
    )
    under = scene.unreachable
    boundary = fld.boundary
    return {
        "title": title,
        "origin": [fld.start.lat, fld.start.lon],
        "start": Place(name=fld.start.name, lat=fld.start.lat, lon=fld.start.lon),
        "finish": None
        if fld.finish is None
        else Place(name=fld.finish.name, lat=fld.finish.lat, lon=fld.finish.lon),
        "boundary": None
        if boundary is None
        else Area(name=boundary.name, polygons=[_rings(p, flip=True) for p in _parts(boundary.geometry)]),
        "obstacles": obstacles,
        "margins": margins,
        "safety_margin_m": margin,
        "checkpoints": [
            CheckpointMark(name=c.name, lat=c.lat, lon=c.lon, under_obstacle=bool(under[i]))
            for i, c in enumerate(fld.checkpoints)
        ],
    }


def plan_view(plan: Plan, route: GeoRoute, view_id: str, label: str) -> PlanView:
    """One plan: its route (one colour group), visiting order and relocations."""
    order = [int(i) for i in plan.order]
    relocations = []
    for visit, i in zip(route.visits, order, strict=True):
        if visit.relocated:
            relocations.append(
                Relocation(
                    cp=i,
                    lat=visit.lat,
                    lon=visit.lon,
                    offset_m=visit.offset_m,
                    coverage_loss_pct=visit.coverage_loss_pct,
                    widened=bool(plan.widened[i]),
                )
            )
    return PlanView(
        id=view_id,
        label=label,
        route=[{"group": ROUTE_GROUP, "latlon": [list(p) for p in route.path]}],
        order=order,
        relocations=relocations,
        search_radius_m=plan.search_radius_m,
        path_length_m=plan.length_m,
        coverage_loss_pct=plan.mean_coverage_loss_pct,
    )


def fence_zones(mission: Mission) -> list[FenceZone]:
    """The fence zones as the mission carries them (degE7-quantised; a circle as the 64-gon
    around it)."""
    return [FenceZone(inclusion=z.inclusion, ring=[list(v) for v in zone_ring(z)]) for z in mission.fence]


def flight_layer(track: Sequence[TrackPoint], report: dict[str, Any]) -> Flight:
    """The flown track and, per visit in the plan's order, reached / missed / unverified."""
    visits = [
        FlightVisit(
            status=c["status"], closest_m=c["closest_m"], acceptance_radius_m=c["acceptance_radius_m"]
        )
        for c in report["checkpoints"]
    ]
    state = (
        "completed"
        if report["completed"]
        else (f"aborted ({report['aborted']})" if report["aborted"] else "incomplete")
    )
    summary = f"{state}: {report['checkpoints_reached']}/{report['checkpoints_total']} checkpoints reached"
    if report["checkpoints_missed"]:
        summary += f", {report['checkpoints_missed']} missed"
    return Flight(
        tracks=[TrackLine(group="", latlon=[[p.lat, p.lon] for p in track])], visits=visits, summary=summary
    )


def _page(kind: str, layers: dict[str, Any], plans: list[PlanView], **rest: Any) -> MapData:
    data: dict[str, Any] = {
        "kind": kind,
        **layers,
        "fence": [],
        "fence_note": "none",
        "plans": plans,
        "shown_plan": plans[0]["id"] if plans else "",
        "flight": None,
        "pareto": None,
        "basemaps": list(basemaps()),
        "tile_timeout_ms": TILE_TIMEOUT_MS,
    }
    data.update(rest)
    return data  # type: ignore[return-value]


def _plan_label(plan: Plan) -> str:
    return (
        f"R {plan.search_radius_m:g} m, w {plan.d_weight:g}: "
        f"{plan.length_m:.1f} m, {plan.mean_coverage_loss_pct:.2f} % loss"
    )


def plan_map(planned: Planned, mission: Mission, title: str) -> MapData:
    """`gcs-plan plan`: the field, the plan flown, and the fence written to mission.plan."""
    view = plan_view(planned.plan, planned.route, "plan", _plan_label(planned.plan))
    return _page(
        "plan",
        _field_layers(planned.plan.scene, title),
        [view],
        fence=fence_zones(mission),
        fence_note="as written to mission.plan" if mission.fence else "none (--no-fence)",
    )


def pareto_map(scene: Scene, cands: Sequence[Candidate[Any]], chosen: int, pick: str, title: str) -> MapData:
    """`gcs-plan pareto`: every candidate on the chart; each front member's plan ready to draw."""
    views: list[PlanView] = []
    points: list[ParetoPoint] = []
    for i, c in enumerate(cands):
        view_id = None
        if not c.dominated and c.plan is not None:
            view_id = f"cand-{i}"
            views.append(
                plan_view(c.plan, to_georoute(c.plan), view_id, f"candidate {i}: {_plan_label(c.plan)}")
            )
        points.append(
            ParetoPoint(
                index=i,
                radius_m=c.radius_m,
                d_weight=c.d_weight,
                path_length_m=c.path_length_m,
                coverage_loss_pct=c.coverage_loss_pct,
                dominated=bool(c.dominated),
                plan=view_id,
            )
        )
    shown = points[chosen]["plan"] or (views[0]["id"] if views else "")  # the pick is on the front
    return _page(
        "pareto",
        _field_layers(scene, title),
        views,
        shown_plan=shown,
        pareto=Pareto(candidates=points, chosen=chosen, pick=pick),
        fence_note="none: pareto writes no mission (plan the pick to get one)",
    )


def upload_map(
    mission: Mission,
    planned: Planned | None,
    title: str,
    track: Sequence[TrackPoint] | None = None,
    report: dict[str, Any] | None = None,
) -> MapData:
    """`gcs-plan upload`'s record: the fence as uploaded, the plan, and after a flight the track.

    A field planned now brings its obstacles, margins and relocations; a .plan / .waypoints flown
    as it is has only what the mission holds: its path, its stop waypoints and its fence.
    """
    if planned is not None:
        layers = _field_layers(planned.plan.scene, title)
        views = [plan_view(planned.plan, planned.route, "plan", _plan_label(planned.plan))]
    else:
        layers, views = _mission_layers(mission, title)
    flight = flight_layer(track or [], report) if report is not None else None
    if flight is not None and len(flight["visits"]) != len(views[0]["order"]):
        raise ValueError(
            f"flight report has {len(flight['visits'])} checkpoints, the plan {len(views[0]['order'])}"
        )
    return _page(
        "flight" if flight is not None else "plan",
        layers,
        views,
        fence=fence_zones(mission),
        fence_note="as uploaded" if mission.fence else "none uploaded",
        flight=flight,
    )


def _mission_layers(mission: Mission, title: str) -> tuple[dict[str, Any], list[PlanView]]:
    """A mission file without its field: stop waypoints are the checkpoints, no obstacles but the fence."""
    ref = ref_from_mission(mission)
    home = Place(name="home", lat=mission.home_lat, lon=mission.home_lon)
    layers = {
        "title": title,
        "origin": [home["lat"], home["lon"]],
        "start": home,
        "finish": None,
        "boundary": None,
        "obstacles": [],
        "margins": [],
        "safety_margin_m": None,
        "checkpoints": [
            CheckpointMark(name=c.name, lat=c.lat, lon=c.lon, under_obstacle=False) for c in ref.checkpoints
        ],
    }
    path: list[LatLon] = [list(p) for p in ref.path]
    view = PlanView(
        id="plan",
        label=f"mission file: {len(mission.items)} items",
        route=[{"group": ROUTE_GROUP, "latlon": path}],
        order=list(range(len(ref.checkpoints))),
        relocations=[],
        search_radius_m=None,
        path_length_m=ref.planned_length_m,
        coverage_loss_pct=0.0,
    )
    return layers, [view]


def sorties_map(
    planned: Planned,
    routes: Sequence[GeoRoute],
    mission: Mission,
    title: str,
    key: str = "sortie",
    groups: Sequence[str] = (),
) -> MapData:
    """`gcs-plan plan` with sorties (or vehicles: `key`): one view, each sortie a route segment of
    its own colour group; the fence is the first sortie's."""
    view = plan_view(planned.plan, planned.route, "plan", _plan_label(planned.plan))
    index = {name: i for i, name in enumerate(planned.plan.scene.names)}
    view["route"] = [
        {"group": groups[k - 1] if groups else f"{key} {k}", "latlon": [list(p) for p in r.path]}
        for k, r in enumerate(routes, 1)
    ]
    view["order"] = [index[v.name] for r in routes for v in sorted(r.visits, key=lambda v: v.order)]
    return _page(
        "plan",
        _field_layers(planned.plan.scene, title),
        [view],
        fence=fence_zones(mission),
        fence_note=f"as written to the first {key}'s mission" if mission.fence else "none (--no-fence)",
    )


def fleet_flight_map(
    planned: Planned,
    routes: Sequence[GeoRoute],
    labels: Sequence[str],
    mission: Mission,
    title: str,
    flights: Sequence[tuple[Sequence[TrackPoint], dict[str, Any]] | None],
) -> MapData:
    """A fleet's flight on one page: every vehicle's (and sortie's) route in its colour, its flown
    track in the same colour, each checkpoint marked as its vehicle's report judged it (a route
    that never flew leaves its checkpoints unverified)."""
    page = sorties_map(planned, routes, mission, title, key="vehicle", groups=labels)
    judged: dict[str, FlightVisit] = {}
    tracks: list[TrackLine] = []
    for label, flown in zip(labels, flights, strict=True):
        if flown is None:
            continue
        track, report = flown
        tracks.append(TrackLine(group=label, latlon=[[p.lat, p.lon] for p in track]))
        for c in report["checkpoints"]:
            judged[c["name"]] = FlightVisit(
                status=c["status"], closest_m=c["closest_m"], acceptance_radius_m=c["acceptance_radius_m"]
            )
    names = planned.plan.scene.names
    none = FlightVisit(status="unverified", closest_m=None, acceptance_radius_m=0.0)
    visits = [judged.get(names[i], none) for i in page["plans"][0]["order"]]
    reached = sum(v["status"] == "reached" for v in visits)
    missed = sum(v["status"] == "missed" for v in visits)
    summary = f"{len(tracks)} flights: {reached}/{len(visits)} checkpoints reached"
    if missed:
        summary += f", {missed} missed"
    page["kind"] = "flight"
    page["flight"] = Flight(tracks=tracks, visits=visits, summary=summary)
    return page
