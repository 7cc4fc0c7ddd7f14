"""The mission model: MAVLink MISSION_ITEM_INT items plus fence, rally and home, as plain data.

Canonical values, so that every file format round-trips exactly and compares with MAVSDK:
- lat/lon travel as int32 degE7 in MISSION_ITEM_INT; `deg_to_e7` (round half away from zero, the
  C `std::round` MAVSDK uses) is the one conversion, and items keep `e7 / 1e7` degrees.
- params 1-4 and z are float32 on the wire, so items keep them float32-quantized.
- frame MAV_FRAME_MISSION (2) carries x/y unscaled (plain ints), as MAVSDK's importer does.
NaN is a legal param value ("use default"); items compare NaN equal to NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from gcs_planner.errors import OptionError

Dialect = Literal["px4", "ardupilot"]
LatLon = tuple[float, float]

# MAV_FRAME
FRAME_GLOBAL = 0  # AMSL altitude; what QGC and Mission Planner use for the ArduPilot home item
FRAME_MISSION = 2  # no position: DO_* commands, RTL
FRAME_GLOBAL_RELATIVE_ALT = 3  # altitude above home: what QGC writes for waypoints
FRAME_GLOBAL_INT = 5  # what MAVSDK's importer gives the ArduPilot home item (same meaning as 0)
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
_GLOBAL_FRAMES = frozenset({0, 3, 5, 6, 10, 11})

# MAV_CMD
CMD_NAV_WAYPOINT = 16
CMD_NAV_LOITER_UNLIM = 17
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_LAND = 21
CMD_NAV_TAKEOFF = 22
CMD_DO_CHANGE_SPEED = 178
CMD_DO_DIGICAM_CONTROL = 203
CMD_DO_MOUNT_CONTROL = 205
CMD_DO_GIMBAL_MANAGER_PITCHYAW = 1000
CMD_IMAGE_START_CAPTURE = 2000
CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
CMD_NAV_FENCE_CIRCLE_INCLUSION = 5003
CMD_NAV_FENCE_CIRCLE_EXCLUSION = 5004
CMD_NAV_RALLY_POINT = 5100

# MAV_MISSION_TYPE
MISSION_TYPE_MISSION = 0
MISSION_TYPE_FENCE = 1
MISSION_TYPE_RALLY = 2


def deg_to_e7(deg: float) -> int:
    """Degrees -> int32 degE7, rounding half away from zero like MAVSDK's `std::round`."""
    scaled = float(deg) * 1e7
    return int(math.copysign(math.floor(abs(scaled) + 0.5), scaled))


def e7_to_deg(e7: int) -> float:
    return e7 / 1e7


def quantize_deg(deg: float) -> float:
    """The degree value a MISSION_ITEM_INT can carry."""
    return e7_to_deg(deg_to_e7(deg))


def f32(value: float) -> float:
    """The float32 value MAVLink carries for a param (NaN stays NaN; beyond float32, inf)."""
    with np.errstate(over="ignore"):
        return float(np.float32(value))


def f32_text(value: float) -> str:
    """Shortest decimal text that reads back to the same float32 ("NaN" for NaN)."""
    if math.isnan(value):
        return "NaN"
    return np.format_float_positional(np.float32(value), trim="-")


def _key_float(value: float) -> float | str:
    return "nan" if math.isnan(value) else value


@dataclass(frozen=True, eq=False)
class MissionItem:
    """One MAVLink MISSION_ITEM_INT; x/y in degrees (global frames), compared as degE7 ints."""

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0  # latitude deg (or raw int for FRAME_MISSION)
    y: float = 0.0  # longitude deg
    z: float = 0.0  # altitude m
    mission_type: int = MISSION_TYPE_MISSION

    def __post_init__(self) -> None:
        for name in ("param1", "param2", "param3", "param4", "z"):
            object.__setattr__(self, name, f32(getattr(self, name)))
        if self.frame in _GLOBAL_FRAMES:
            object.__setattr__(self, "x", e7_to_deg(self.x_int))
            object.__setattr__(self, "y", e7_to_deg(self.y_int))
        else:
            object.__setattr__(self, "x", float(self.x_int))
            object.__setattr__(self, "y", float(self.y_int))

    @property
    def x_int(self) -> int:
        """x as sent in MISSION_ITEM_INT."""
        return deg_to_e7(self.x) if self.frame in _GLOBAL_FRAMES else _round_int(self.x)

    @property
    def y_int(self) -> int:
        return deg_to_e7(self.y) if self.frame in _GLOBAL_FRAMES else _round_int(self.y)

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.param1, self.param2, self.param3, self.param4)

    def key(self) -> tuple[object, ...]:
        """Everything MISSION_ITEM_INT carries, NaN-safe, for comparison and hashing."""
        return (
            self.seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            *(_key_float(p) for p in self.params),
            self.x_int,
            self.y_int,
            _key_float(self.z),
            self.mission_type,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MissionItem):
            return NotImplemented
        return self.key() == other.key()

    def __hash__(self) -> int:
        return hash(self.key())


def _round_int(value: float) -> int:
    return int(math.copysign(math.floor(abs(value) + 0.5), value)) if math.isfinite(value) else 0


@dataclass(frozen=True)
class FencePolygon:
    """An inclusion (stay inside) or exclusion (stay outside) polygon; open ring of (lat, lon)."""

    inclusion: bool
    vertices: tuple[LatLon, ...]

    def __post_init__(self) -> None:
        ring = tuple((quantize_deg(lat), quantize_deg(lon)) for lat, lon in self.vertices)
        if len(ring) > 1 and ring[0] == ring[-1]:
            ring = ring[:-1]  # fence vertex lists are open; the closing vertex is implied
        object.__setattr__(self, "vertices", ring)


@dataclass(frozen=True)
class FenceCircle:
    """An inclusion or exclusion circle: centre (lat, lon), radius in m (float32 on the wire)."""

    inclusion: bool
    lat: float
    lon: float
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "lat", quantize_deg(self.lat))
        object.__setattr__(self, "lon", quantize_deg(self.lon))
        object.__setattr__(self, "radius_m", f32(self.radius_m))


FenceZone = FencePolygon | FenceCircle


@dataclass(frozen=True)
class RallyPoint:
    lat: float
    lon: float
    alt_m: float  # relative to home

    def __post_init__(self) -> None:
        object.__setattr__(self, "lat", quantize_deg(self.lat))
        object.__setattr__(self, "lon", quantize_deg(self.lon))
        object.__setattr__(self, "alt_m", f32(self.alt_m))


@dataclass(frozen=True)
class Mission:
    """What goes to the vehicle: `items` exactly as uploaded (ArduPilot: home at seq 0)."""

    items: tuple[MissionItem, ...]
    dialect: Dialect
    home_lat: float
    home_lon: float
    home_amsl_m: float
    cruise_speed_m_s: float
    fence: tuple[FenceZone, ...] = field(default_factory=tuple)  # polygons first, then circles
    rally: tuple[RallyPoint, ...] = field(default_factory=tuple)
    # obstacles left out of a full fence store (by name): a note for the reports, not in the files
    fence_omitted: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "home_lat", quantize_deg(self.home_lat))
        object.__setattr__(self, "home_lon", quantize_deg(self.home_lon))
        object.__setattr__(self, "home_amsl_m", f32(self.home_amsl_m))
        object.__setattr__(self, "cruise_speed_m_s", f32(self.cruise_speed_m_s))

    @property
    def flight_items(self) -> tuple[MissionItem, ...]:
        """The items after the ArduPilot home slot: what a .plan file lists."""
        return self.items[1:] if self.dialect == "ardupilot" else self.items


DEFAULT_ACCEPTANCE_M = 2.0  # what PX4 missions carry when no radius is asked for (= NAV_ACC_RAD)
EndAction = Literal["auto", "rtl", "land", "loiter"]
CameraAction = Literal["none", "photo"]


@dataclass(frozen=True)
class MissionOptions:
    """How the route becomes mission items; validated here so the CLI reports bad values."""

    hold_s: float = 2.0  # stop at each checkpoint this long for the photo
    acceptance_radius_m: float | None = None  # None: the vehicle's own (PX4 gets 2 m written)
    end: EndAction = "auto"  # rtl when the route ends at home, else land at the finish
    camera: CameraAction = "none"
    gimbal_pitch_deg: float | None = None  # set once after takeoff (-90 = straight down)
    fence: bool = True  # --no-fence sets False
    altitude_mode: Literal["relative"] = "relative"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hold_s) and 0 <= self.hold_s <= 3600):
            raise OptionError(f"hold time must be between 0 and 3600 s, got {self.hold_s}")
        radius = self.acceptance_radius_m
        if radius is not None and not (math.isfinite(radius) and 0 < radius <= 100):
            raise OptionError(f"acceptance radius must be > 0 and <= 100 m, got {radius}")
        if self.end not in ("auto", "rtl", "land", "loiter"):
            raise OptionError(f"end action must be auto, rtl, land or loiter, got {self.end!r}")
        if self.camera not in ("none", "photo"):
            raise OptionError(f"camera must be none or photo, got {self.camera!r}")
        pitch = self.gimbal_pitch_deg
        if pitch is not None and not (math.isfinite(pitch) and -90 <= pitch <= 90):
            raise OptionError(f"gimbal pitch must be between -90 and 90 deg, got {pitch}")
        if self.altitude_mode != "relative":
            raise OptionError(f"altitude mode {self.altitude_mode!r} is not supported (only relative)")
