"""What an interrupted flight left to do, read from its record directory.

A record (`upload -o DIR`) holds upload.json (the field flown, the plan's checkpoints) and, once
the vehicle flew, flight.json with every checkpoint's `reached` flag (the track within the radius
the vehicle uses). A sorties record holds one such record per sortie in `sortie-<k>/`; a resumed
flight's record names the record it resumed (`"resumes"`), whose reached checkpoints count too, so
a flight interrupted twice resumes from the first record's field with everything reached so far.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gcs_planner.errors import OptionError
from gcs_planner.field.geojson import load_field


@dataclass(frozen=True)
class FlownSoFar:
    record: Path
    field: Path
    checkpoints: tuple[str, ...]  # every checkpoint of the field, in field order
    reached: tuple[str, ...]  # reached in any flight of the record (and the records it resumed)
    flights: tuple[Path, ...]  # the flight.json files read

    def link(self) -> dict[str, Any]:
        """upload.json's `"resumes"` of the new record."""
        return {
            "record": str(self.record.resolve()),
            "reached_before": list(self.reached),
            "flights": [str(p.resolve()) for p in self.flights],
        }


def _json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise OptionError(f"{path}: cannot read the flight record: {exc}") from None
    if not isinstance(data, dict):
        raise OptionError(f"{path}: not a flight record")
    return data


def read_record(record: Path, field: Path | None = None) -> FlownSoFar:
    """The field and the checkpoints reached so far; OptionError (one line) for a directory that
    is not a record or a field that cannot be found."""
    record = Path(record)
    uploads = [record / "upload.json"] if (record / "upload.json").is_file() else []
    uploads += sorted(record.glob("sortie-*/upload.json"), key=lambda p: int(p.parent.name.split("-")[1]))
    if not uploads:
        raise OptionError(f"{record}: no upload.json here or in sortie-<k>/: not a flight record")
    first = _json(uploads[0])
    reached: list[str] = []
    flights: list[Path] = []
    for up in uploads:
        prior = _json(up).get("resumes") or {}
        reached += [str(n) for n in prior.get("reached_before", [])]
        flight = up.parent / "flight.json"
        if flight.is_file():
            flights.append(flight)
            reached += [str(c["name"]) for c in _json(flight).get("checkpoints", []) if c.get("reached")]
    source = field or _field_of(first, record)
    fld = load_field(source)
    names = tuple(c.name for c in fld.checkpoints)
    unknown = sorted(set(reached) - set(names))
    if unknown:
        raise OptionError(f"{record}: checkpoints {', '.join(map(repr, unknown))} are not in {source}")
    seen = set(reached)
    return FlownSoFar(record, Path(source), names, tuple(n for n in names if n in seen), tuple(flights))


def _field_of(upload: dict[str, Any], record: Path) -> Path:
    name = upload.get("field")
    if not isinstance(name, str) or not name.lower().endswith((".geojson", ".json")):
        raise OptionError(f"{record}: the record names no field to plan again; pass --field FIELD")
    path = Path(name)
    if not path.is_file():
        raise OptionError(f"{record}: the field it flew, {name}, is not found from here; pass --field FIELD")
    return path


async def vehicle_home(
    url: str, connect_timeout_s: float, ready_timeout_s: float, forced: str | None, echo: Any
) -> tuple[float, float, float]:
    """Where the vehicle stands now (its home: lat, lon, AMSL m), to plan the rest from there."""
    from gcs_planner.vehicle.connect import connect, setup_rates, wait_ready

    async with connect(url, connect_timeout_s, forced, warn=echo) as v:  # type: ignore[arg-type]
        await setup_rates(v)
        ready = await wait_ready(v, ready_timeout_s, echo)
        return ready.home_lat, ready.home_lon, ready.home_amsl_m
