"""The data map.html draws: plain, JSON-ready values in WGS84 degrees ([lat, lon], Leaflet's order).

The page is a pure function of one `MapData`, so `plan`, `pareto` and `upload` differ only in
what they put in. Checkpoints are one shared table and a plan refers to them by index (names need
not be unique), storing only its visiting order and its relocations: a Pareto page with 66 front
plans stays small. A route is a list of segments, each in a colour group (a sortie or a vehicle),
so sorties and fleets add segments, not a new layer.
"""

from __future__ import annotations

from typing import Literal, NotRequired, TypedDict

from gcs_planner.report.map_assets import Basemap

LatLon = list[float]  # [lat, lon]
Ring = list[LatLon]  # open or closed, as Leaflet takes it


class Area(TypedDict):
    name: str
    polygons: list[list[Ring]]  # one entry per part: outer ring, then holes


class Place(TypedDict):
    name: str
    lat: float
    lon: float


class CheckpointMark(TypedDict):
    name: str
    lat: float  # where the field puts it
    lon: float
    under_obstacle: bool  # inside an obstacle or its margin: the Coverage Planner moves it


class FenceZone(TypedDict):
    inclusion: bool
    ring: Ring


class RouteSegment(TypedDict):
    group: str  # the colour key and legend label: "sortie 2", "vehicle B"
    latlon: list[LatLon]
    sortie: NotRequired[int]
    vehicle: NotRequired[str]


class Relocation(TypedDict):
    cp: int  # index into MapData.checkpoints
    lat: float  # the point flown to instead
    lon: float
    offset_m: float
    coverage_loss_pct: float
    widened: bool  # no free point within R: the search went wider


class PlanView(TypedDict):
    id: str
    label: str
    route: list[RouteSegment]
    order: list[int]  # checkpoint indices in visiting order
    relocations: list[Relocation]
    search_radius_m: float | None  # the Coverage Planner's R (None: not a planned field)
    path_length_m: float
    coverage_loss_pct: float  # mean over the checkpoints


class FlightVisit(TypedDict):
    status: Literal["reached", "missed", "unverified"]
    closest_m: float | None
    acceptance_radius_m: float


class TrackLine(TypedDict):
    group: str  # the route group flown (a fleet's vehicle, a sortie); "" for a lone flight
    latlon: list[LatLon]


class Flight(TypedDict):
    tracks: list[TrackLine]
    visits: list[FlightVisit]  # in the visiting order of the plan flown (MapData.shown_plan)
    summary: str


class ParetoPoint(TypedDict):
    index: int
    radius_m: float
    d_weight: float
    path_length_m: float
    coverage_loss_pct: float
    dominated: bool
    plan: str | None  # id of its PlanView (front members carry one)


class Pareto(TypedDict):
    candidates: list[ParetoPoint]
    chosen: int
    pick: str


class MapData(TypedDict):
    title: str
    kind: Literal["plan", "pareto", "flight"]
    origin: LatLon  # the start: the metre grid's 0 m E / 0 m N
    start: Place
    finish: Place | None
    boundary: Area | None
    obstacles: list[Area]
    margins: list[Area]  # each obstacle part grown by the safety margin
    safety_margin_m: float | None
    fence: list[FenceZone]
    fence_note: str  # where the fence comes from ("as uploaded", "none written", ...)
    checkpoints: list[CheckpointMark]
    plans: list[PlanView]
    shown_plan: str
    flight: Flight | None
    pareto: Pareto | None
    basemaps: list[Basemap]
    tile_timeout_ms: int  # no tile within this long: offline (the page says so)
