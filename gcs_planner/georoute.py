"""The planned flight in lat/lon: what the planners hand to mission building and export.

Everything here is WGS84 degrees; altitudes are metres relative to home unless named `_amsl_m`.
It is plain data so that mission, export and upload code never sees the ENU frame or the grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

LatLon = tuple[float, float]


@dataclass(frozen=True)
class Visit:
    """One checkpoint as flown: where the photo is taken and how much coverage that costs."""

    order: int  # 0-based position in the visiting order
    name: str
    lat: float  # the point actually visited (P_adj when relocated, else the checkpoint itself)
    lon: float
    relocated: bool = False
    original_lat: float | None = None  # the checkpoint P_i when relocated
    original_lon: float | None = None
    offset_m: float = 0.0
    coverage_loss_pct: float = 0.0


@dataclass(frozen=True)
class GeoRoute:
    """The whole flight path start -> finish with the checkpoint visits marked on it.

    `path` holds every vertex of the flight path in order, start first and finish last.
    `visit_at[i]` is the index into `visits` of the checkpoint reached at `path[i]`, or -1 for a
    fly-through corner (and for start and finish).
    """

    home_lat: float
    home_lon: float
    home_amsl_m: float
    path: tuple[LatLon, ...]
    visit_at: tuple[int, ...]
    visits: tuple[Visit, ...]
    altitude_m: float = 30.0
    speed_m_s: float = 5.0
    boundary: tuple[LatLon, ...] | None = None  # inclusion fence ring (open: first != last)
    obstacles: tuple[tuple[LatLon, ...], ...] = field(default_factory=tuple)  # raw obstacle rings
    obstacle_names: tuple[str, ...] = field(default_factory=tuple)
    finish_is_start: bool = True
