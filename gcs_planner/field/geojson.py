"""The field file: a GeoJSON FeatureCollection of start, finish, checkpoints, obstacles, boundary.

`load_field` reads and validates in one pass and collects every problem it finds, so a user fixes
a broken file in one round instead of one error at a time. Geometry stays in lon/lat here, but it
is judged where it is flown: polygon validity, repair and duplicate positions in the start's ENU
frame (`areas`); the other checks that need metres live in `scene`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import MultiPolygon, Polygon

from gcs_planner.errors import FieldError, brief
from gcs_planner.field.areas import RawArea, check_area, split_holes
from gcs_planner.field.frame import Frame

ROLES_POINT = ("start", "finish", "checkpoint")
DUPLICATE_M = 0.01  # checkpoints nearer than this are one place
ROLES_AREA = ("obstacle", "boundary")


@dataclass(frozen=True)
class MissionParams:
    """Mission defaults: the file's `mission` member, each overridable by a CLI option of that name."""

    altitude_m: float = 30.0
    speed_m_s: float = 5.0
    cell_m: float | None = None  # None: 1 m, coarsened so the grid stays within the cell budget
    safety_margin_m: float = 2.0
    coverage_radius_m: float = 15.0
    search_radius_m: float = 20.0

    def overridden(self, **values: float | None) -> MissionParams:
        """A copy with the given non-None values replaced, validated like the file's values."""
        given = {k: v for k, v in values.items() if v is not None}
        problems = _check_params(given, where="option")
        if problems:
            raise FieldError(problems)
        return replace(self, **given)


_PARAM_LIMITS: dict[str, tuple[float, float, bool]] = {
    # name: (low, high, low inclusive)
    "altitude_m": (0.0, 500.0, False),
    "speed_m_s": (0.0, 30.0, False),
    "cell_m": (0.05, 50.0, True),
    "safety_margin_m": (0.0, 100.0, True),
    "coverage_radius_m": (0.0, 1000.0, False),
    "search_radius_m": (0.0, 1000.0, True),
}


ALTITUDE_CEILING_M = _PARAM_LIMITS["altitude_m"][1]  # mission files given to upload obey it too


@dataclass(frozen=True)
class Checkpoint:
    """A spot to photograph. `feature` is the index of the feature it came from (for messages)."""

    name: str
    lat: float
    lon: float
    feature: int
    coverage_radius_m: float | None = None


@dataclass(frozen=True)
class Area:
    """An obstacle or the boundary, as a valid shapely (Multi)Polygon in lon/lat."""

    name: str
    geometry: Polygon | MultiPolygon
    feature: int


@dataclass(frozen=True)
class Field:
    """A validated field: lon/lat geometry plus the mission parameters."""

    start: Checkpoint
    finish: Checkpoint | None
    checkpoints: tuple[Checkpoint, ...]
    obstacles: tuple[Area, ...]
    boundary: Area | None
    mission: MissionParams = field(default_factory=MissionParams)
    start_amsl_m: float = 0.0  # the start's third coordinate, if given: home altitude above sea level
    warnings: tuple[str, ...] = ()


def describe(index: int, props: dict[str, Any] | None) -> str:
    """How messages name a feature: `feature 3 ("Big tree")`."""
    name = (props or {}).get("name")
    if not name:
        return f"feature {index}"
    shown = repr(str(name))
    return f"feature {index} ({shown if len(shown) <= 60 else shown[:56] + '...' + shown[0]})"


def load_field(path: Path | str, fix: bool = False) -> Field:
    """Read and validate a field file; raise FieldError listing every problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FieldError([f"{path}: no such file"]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FieldError([f"{path}: cannot read: {exc}"]) from None
    return parse_field(text, fix=fix, source=str(path))


def parse_field(text: str, fix: bool = False, source: str = "field") -> Field:
    """Parse GeoJSON text into a Field (lon/lat checks only: see `scene` for metric checks)."""
    doc = _json(text, source)
    if not isinstance(doc, dict) or "type" not in doc:
        raise FieldError([f'{source}: not GeoJSON: expected an object with a "type" member'])
    if doc["type"] != "FeatureCollection":
        raise FieldError([f"{source}: not a FeatureCollection (type is {brief(doc['type'])})"])
    features = doc.get("features")
    if not isinstance(features, list):
        raise FieldError([f'{source}: FeatureCollection has no "features" list'])

    problems: list[str] = []
    warnings: list[str] = []
    mission = _parse_mission(doc.get("mission"), problems)
    starts: list[Checkpoint] = []
    finishes: list[Checkpoint] = []
    checkpoints: list[Checkpoint] = []
    obstacles: list[tuple[RawArea, str, int]] = []
    boundaries: list[tuple[RawArea, str, int]] = []
    start_alt: list[float] = []

    for index, feat in enumerate(features):
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            problems.append(f"feature {index}: not a GeoJSON Feature")
            continue
        props = feat.get("properties") or {}
        if not isinstance(props, dict):
            problems.append(f"feature {index}: properties must be an object")
            continue
        who = describe(index, props)
        role = props.get("role")
        geom = feat.get("geometry")
        if role is None:
            problems.append(
                f"{who}: no properties.role (expected one of {', '.join(ROLES_POINT + ROLES_AREA)})"
            )
            continue
        if role not in ROLES_POINT + ROLES_AREA:
            problems.append(
                f"{who}: unknown role {brief(role)} (expected one of {', '.join(ROLES_POINT + ROLES_AREA)})"
            )
            continue
        if not isinstance(geom, dict) or "type" not in geom or "coordinates" not in geom:
            problems.append(f"{who}: missing or malformed geometry")
            continue
        gtype = geom["type"]
        if role in ROLES_POINT:
            allowed = ("Point", "MultiPoint") if role == "checkpoint" else ("Point",)
            if gtype not in allowed:
                problems.append(
                    f"{who}: role {role!r} needs a {' or '.join(allowed)} geometry, not {brief(gtype)}"
                )
                continue
            coords = [geom["coordinates"]] if gtype == "Point" else geom["coordinates"]
            if not isinstance(coords, list) or not coords:
                problems.append(f"{who}: empty {gtype}")
                continue
            for k, pos in enumerate(coords):
                where = who if gtype == "Point" else f"{who} point {k}"
                ll = _position(pos, where, problems)
                if ll is None:
                    continue
                lon, lat, alt = ll
                base = props.get("name") or (role if role != "checkpoint" else f"P{len(checkpoints) + 1}")
                name = base if gtype == "Point" else f"{base}.{k + 1}"
                radius = _radius(props, who, problems) if role == "checkpoint" else None
                cp = Checkpoint(name=str(name), lat=lat, lon=lon, feature=index, coverage_radius_m=radius)
                {"start": starts, "finish": finishes, "checkpoint": checkpoints}[role].append(cp)
                if role == "start" and alt is not None:
                    start_alt.append(alt)
        else:
            raw = _area(geom, who, props, problems, warnings)
            if raw is not None:
                name = str(props.get("name") or f"{role} {index}")
                (obstacles if role == "obstacle" else boundaries).append((raw, name, index))

    if not starts:
        problems.append(f'{source}: no start point (exactly one Point with role "start" is required)')
    elif len(starts) > 1:
        where = ", ".join(f"feature {s.feature}" for s in starts)
        problems.append(f"{source}: {len(starts)} start points ({where}); exactly one is allowed")
    if len(finishes) > 1:
        where = ", ".join(f"feature {s.feature}" for s in finishes)
        problems.append(f"{source}: {len(finishes)} finish points ({where}); at most one is allowed")
    if len(boundaries) > 1:
        where = ", ".join(f"feature {b[2]}" for b in boundaries)
        problems.append(f"{source}: {len(boundaries)} boundaries ({where}); at most one is allowed")
    if not checkpoints and not any("checkpoint" in p for p in problems):
        problems.append(f'{source}: no checkpoints (at least one Point with role "checkpoint" is required)')
    _check_names(checkpoints, problems)
    if problems:
        raise FieldError(problems)
    frame = Frame(starts[0].lat, starts[0].lon, 0.0)
    _check_duplicates(checkpoints, frame, problems)
    areas = [_local(a, frame, fix, problems, warnings) for a in obstacles]
    bounds = [check_area(b[0], frame, fix, problems, warnings) for b in boundaries]
    if problems:
        raise FieldError(problems)
    boundary, holes = None, []
    if bounds and bounds[0] is not None:
        _raw, b_name, b_feature = boundaries[0]
        outer, hole_areas = split_holes(bounds[0])
        boundary = Area(name=b_name, geometry=outer.lonlat, feature=b_feature)
        holes = [
            Area(name=f"{b_name} hole {k + 1}", geometry=h.lonlat, feature=b_feature)
            for k, h in enumerate(hole_areas)
        ]
    return Field(
        start=starts[0],
        finish=finishes[0] if finishes else None,
        checkpoints=tuple(checkpoints),
        obstacles=tuple(a for a in areas if a is not None) + tuple(holes),
        boundary=boundary,
        mission=mission,
        start_amsl_m=start_alt[0] if start_alt else 0.0,
        warnings=tuple(warnings),
    )


def _position(pos: Any, who: str, problems: list[str]) -> tuple[float, float, float | None] | None:
    """A GeoJSON position [lon, lat(, alt)] checked for range; None (and a problem) if bad."""
    if not isinstance(pos, list | tuple) or len(pos) < 2 or not all(_is_number(v) for v in pos):
        problems.append(f"{who}: coordinates must be [lon, lat] numbers, got {json.dumps(pos)[:60]}")
        return None
    lon, lat = float(pos[0]), float(pos[1])
    alt = float(pos[2]) if len(pos) > 2 else None
    if not all(math.isfinite(v) for v in (lon, lat) + ((alt,) if alt is not None else ())):
        problems.append(f"{who}: non-finite coordinate {json.dumps(pos)[:80]} (NaN, infinite or too large)")
        return None
    if abs(lat) > 90 or abs(lon) > 180:
        swapped = abs(lat) > 90 and abs(lon) <= 90
        hint = " (looks like [lat, lon]; GeoJSON order is [lon, lat])" if swapped else ""
        what = (
            f"latitude {lat} outside [-90, 90]" if abs(lat) > 90 else f"longitude {lon} outside [-180, 180]"
        )
        problems.append(f"{who}: {what}{hint}")
        return None
    return lon, lat, alt


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _radius(props: dict[str, Any], who: str, problems: list[str]) -> float | None:
    r = props.get("coverage_radius_m")
    if r is None:
        return None
    if not _is_number(r) or not math.isfinite(r) or r <= 0:
        problems.append(f"{who}: coverage_radius_m must be a positive number, got {brief(r)}")
        return None
    return float(r)


def _area(
    geom: dict[str, Any], who: str, props: dict[str, Any], problems: list[str], warnings: list[str]
) -> RawArea | None:
    """The rings of a (Multi)Polygon, positions checked; its geometry is checked in ENU (areas.py)."""
    gtype = geom["type"]
    if gtype not in ("Polygon", "MultiPolygon"):
        problems.append(
            f"{who}: role {props.get('role')!r} needs a Polygon or MultiPolygon, not {brief(gtype)}"
        )
        return None
    polys = [geom["coordinates"]] if gtype == "Polygon" else geom["coordinates"]
    if not isinstance(polys, list) or not polys:
        problems.append(f"{who}: empty {gtype}")
        return None
    parts: list[list[list[tuple[float, float]]]] = []
    for p_i, rings in enumerate(polys):
        where = who if gtype == "Polygon" else f"{who} polygon {p_i}"
        if not isinstance(rings, list) or not rings:
            problems.append(f"{where}: a polygon needs at least one ring")
            return None
        parsed: list[list[tuple[float, float]]] = []
        for r_i, ring in enumerate(rings):
            if not isinstance(ring, list):
                problems.append(f"{where}: ring {r_i} is not a list of positions")
                return None
            pts = []
            for pos in ring:
                ll = _position(pos, f"{where} ring {r_i}", problems)
                if ll is None:
                    return None
                pts.append((ll[0], ll[1]))
            if len(set(pts)) < 3:
                problems.append(f"{where}: ring {r_i} has fewer than 3 distinct points")
                return None
            if pts[0] != pts[-1]:
                warnings.append(f"{where}: ring {r_i} is not closed (RFC 7946 requires it); closed it")
                pts.append(pts[0])
            parsed.append(pts)
        parts.append(parsed)
    return RawArea(who=who, parts=parts)


def _local(
    item: tuple[RawArea, str, int], frame: Frame, fix: bool, problems: list[str], warnings: list[str]
) -> Area | None:
    raw, name, index = item
    local = check_area(raw, frame, fix, problems, warnings)
    return None if local is None else Area(name=name, geometry=local.lonlat, feature=index)


def _json(text: str, source: str) -> Any:
    """json.loads, with every way it can fail as a field error: a 400-digit integer is read as the
    float it overflows to (inf, then refused as non-finite) instead of a Python int that later
    conversions choke on; nesting beyond the parser's depth is "nested too deeply"."""
    try:
        return json.loads(text, parse_int=_int_or_float)
    except json.JSONDecodeError as exc:
        raise FieldError([f"{source}: not JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"]) from None
    except RecursionError:
        raise FieldError([f"{source}: not a field: the JSON is nested too deeply"]) from None
    except ValueError as exc:
        raise FieldError([f"{source}: not JSON: {exc}"]) from None


def _int_or_float(digits: str) -> int | float:
    return int(digits) if len(digits) <= 18 else float(digits)


def _parse_mission(member: Any, problems: list[str]) -> MissionParams:
    if member is None:
        return MissionParams()
    if not isinstance(member, dict):
        problems.append("mission: must be an object of mission defaults")
        return MissionParams()
    known = {f.name for f in fields(MissionParams)}
    unknown = sorted(set(member) - known)
    for key in unknown:
        problems.append(
            f"mission.{brief(key)[1:-1]}: unknown mission option (known: {', '.join(sorted(known))})"
        )
    values = {k: v for k, v in member.items() if k in known}
    bad = _check_params(values, where="mission")
    problems.extend(bad)
    if bad:
        return MissionParams()
    given: dict[str, Any] = {k: (float(v) if v is not None else None) for k, v in values.items()}
    return replace(MissionParams(), **given)


def _check_params(values: dict[str, Any], where: str) -> list[str]:
    out = []
    for key, value in values.items():
        label = f"mission.{key}" if where == "mission" else f"--{key.replace('_', '-')}"
        if key == "cell_m" and value is None:
            continue
        if not _is_number(value) or not math.isfinite(value):
            out.append(f"{label}: must be a finite number, got {brief(value)}")
            continue
        low, high, inclusive = _PARAM_LIMITS[key]
        if value < low or (value == low and not inclusive) or value > high:
            bracket = "[" if inclusive else "("
            out.append(f"{label}: {value} is outside {bracket}{low:g}, {high:g}]")
    return out


def _check_names(checkpoints: list[Checkpoint], problems: list[str]) -> None:
    """Names identify checkpoints in every report (visits, relocations, flight report): one each."""
    seen: dict[str, Checkpoint] = {}
    for cp in checkpoints:
        first = seen.setdefault(cp.name, cp)
        if first is not cp:
            problems.append(
                f"feature {cp.feature} ({brief(cp.name)}): duplicate checkpoint name {brief(cp.name)} "
                f"(also feature {first.feature}); names identify checkpoints in every report: rename one"
            )


def _check_duplicates(checkpoints: list[Checkpoint], frame: Frame, problems: list[str]) -> None:
    """Two checkpoints at the same spot (within 1 cm, measured in ENU: the same place at a pole or
    on both sides of the antimeridian) are almost always a copy-paste slip."""
    if len(checkpoints) < 2:
        return
    xy = frame.xy(np.array([c.lat for c in checkpoints]), np.array([c.lon for c in checkpoints]))
    for i, j in _close_pairs(np.asarray(xy, dtype=np.float64), DUPLICATE_M):
        cp, first = checkpoints[j], checkpoints[i]
        problems.append(
            f"feature {cp.feature} ({brief(cp.name)}): duplicate checkpoint: same position as "
            f"feature {first.feature} ({brief(first.name)})"
        )


DENSE_PAIRS_MAX = 2000  # checkpoints compared all against all (numpy) up to this many; beyond, a k-d tree


def _close_pairs(xy: np.ndarray, r: float) -> list[tuple[int, int]]:
    """Sorted pairs i < j with |xy[i] - xy[j]| <= r (cKDTree.query_pairs); without scipy for the
    fields most commands see, whose import costs a quarter of a second of `plan`'s start."""
    if len(xy) > DENSE_PAIRS_MAX:
        from scipy.spatial import cKDTree

        return sorted(cKDTree(xy).query_pairs(r))
    out: list[tuple[int, int]] = []
    for i in range(len(xy) - 1):
        d = np.hypot(xy[i + 1 :, 0] - xy[i, 0], xy[i + 1 :, 1] - xy[i, 1])
        out.extend((i, i + 1 + int(k)) for k in np.flatnonzero(d <= r))
    return out
