"""Write a route to disk in the format its extension names, atomically; load missions back.

Atomic (`files.write_atomic`): the text goes to a temporary file in the target directory, flushed
to disk, then renamed over the target, so an error never leaves a half-written mission for
`upload` to fly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from gcs_planner.errors import MissionFileError, OptionError
from gcs_planner.mission.build import build_mission
from gcs_planner.mission.file_checks import check_mission
from gcs_planner.mission.files import check_target, write_atomic, write_set
from gcs_planner.mission.items import Dialect, Mission, MissionOptions
from gcs_planner.mission.kml import write_route_kml
from gcs_planner.mission.qgc_plan import read_plan, write_plan
from gcs_planner.mission.route_geojson import write_route_geojson, write_sorties_geojson
from gcs_planner.mission.waypoints import read_waypoints, write_waypoints
from gcs_planner.plan.georoute import GeoRoute

_Writer = Callable[[GeoRoute, MissionOptions, Dialect], str]
_WRITERS: dict[str, _Writer] = {
    ".plan": lambda r, o, a: write_plan(build_mission(r, o, a)),
    ".waypoints": lambda r, o, a: write_waypoints(build_mission(r, o, a)),
    ".geojson": lambda r, o, a: write_route_geojson(r),
    ".kml": lambda r, o, a: write_route_kml(r),
}
EXPORT_FORMATS = tuple(_WRITERS)
MISSION_FORMATS = (".plan", ".waypoints")


def export_mission(route: GeoRoute, path: Path, options: MissionOptions, autopilot: Dialect) -> Path:
    """Write `route` to `path` (.plan, .waypoints, .geojson or .kml) and return the path."""
    path = Path(path)
    suffix = path.suffix.lower()
    writer = _WRITERS.get(suffix)
    if writer is None:
        raise OptionError(
            f"cannot export to {suffix or 'a file without extension'!r} ({path.name}); "
            f"supported: {', '.join(EXPORT_FORMATS)}"
        )
    if not path.parent.is_dir():
        raise OptionError(f"output directory {str(path.parent)!r} does not exist")
    check_target(path)
    text = writer(route, options, autopilot)  # build fully before touching the disk
    write_atomic(path, text)
    return path


def sortie_paths(path: Path, count: int) -> list[Path]:
    """X.plan -> X-1.plan ... X-<count>.plan (a .geojson holds every sortie in one file)."""
    path = Path(path)
    if path.suffix.lower() == ".geojson":
        return [path]
    return [path.with_name(f"{path.stem}-{k}{path.suffix}") for k in range(1, count + 1)]


def export_sorties(
    routes: Sequence[GeoRoute],
    path: Path,
    options: MissionOptions,
    autopilot: Dialect,
    names: Sequence[str] = (),
    tags: Sequence[dict[str, int]] = (),
) -> list[Path]:
    """One file per sortie beside `path` (`sortie_paths`, or `names`: a fleet's X-v<k>.plan),
    written as one set: all or none."""
    path = Path(path)
    suffix = path.suffix.lower()
    writer = _WRITERS.get(suffix)
    if writer is None:
        raise OptionError(f"cannot export to {suffix or 'a file without extension'!r} ({path.name})")
    targets = sortie_paths(path, len(routes))
    if names and suffix != ".geojson":
        targets = [path.with_name(n) for n in names]
    if suffix == ".geojson":
        texts = [write_sorties_geojson(routes, tags=tags)]
    else:
        texts = [writer(r, options, autopilot) for r in routes]
    write_set(path.parent, {p.name: t for p, t in zip(targets, texts, strict=True)})
    return targets


def load_mission_file(path: Path, autopilot: Dialect | None = None) -> Mission:
    """Read a .plan (dialect from its firmwareType) or .waypoints (for `autopilot`, default ArduPilot),
    checked as a mission that may be sent (`file_checks`): MissionFileError names what is wrong."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MISSION_FORMATS:
        supported = ", ".join(MISSION_FORMATS)
        raise OptionError(f"cannot load a mission from {path.name!r}; supported: {supported}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionFileError(f"cannot read {path}: {exc}") from None
    try:
        if suffix == ".waypoints":
            mission = read_waypoints(text, autopilot or "ardupilot")
        else:
            mission = read_plan(text)
    except MissionFileError as exc:
        raise MissionFileError(f"{path.name}: {exc}") from None
    if autopilot is not None and mission.dialect != autopilot:
        raise MissionFileError(f"{path.name} is a {mission.dialect} plan, not for {autopilot}")
    return check_mission(mission, path.name)
