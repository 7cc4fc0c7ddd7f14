"""Reading what an interrupted flight left to do: a plain record, a sorties record (sortie-<k>/,
some never flown), a resumed record counting what its predecessor reached, and bad records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from wallfield import FIELD

from gcs_planner.errors import OptionError
from gcs_planner.vehicle.resume import read_record

ALL = tuple(f"C{i}" for i in range(1, 10))


def record(directory: Path, field: Path, reached: list[str] | None, missed: list[str] = (), **upload) -> Path:
    directory.mkdir(parents=True)
    (directory / "upload.json").write_text(json.dumps({"field": str(field), **upload}))
    if reached is not None:
        cps = [{"name": n, "reached": True} for n in reached] + [
            {"name": n, "reached": False} for n in missed
        ]
        (directory / "flight.json").write_text(json.dumps({"checkpoints": cps}))
    return directory


@pytest.fixture
def field(tmp_path: Path) -> Path:
    path = tmp_path / "wall.geojson"
    path.write_text(FIELD)
    return path


def test_a_plain_record(tmp_path: Path, field: Path) -> None:
    rec = record(tmp_path / "r", field, ["C2", "C1"], ["C3"])
    got = read_record(rec)
    assert got.checkpoints == ALL and got.reached == ("C1", "C2") and got.field == field
    assert got.link()["reached_before"] == ["C1", "C2"]


def test_sorties_count_every_sortie_flown_and_not_the_ones_never_flown(tmp_path: Path, field: Path) -> None:
    rec = tmp_path / "r"
    record(rec / "sortie-1", field, ["C1", "C2", "C3"])
    record(rec / "sortie-2", field, ["C4"], ["C5"])  # interrupted
    record(rec / "sortie-10", field, None)  # uploaded, never flown
    got = read_record(rec)
    assert got.reached == ("C1", "C2", "C3", "C4")
    assert [p.parent.name for p in got.flights] == ["sortie-1", "sortie-2"]


def test_a_resumed_record_counts_its_predecessor(tmp_path: Path, field: Path) -> None:
    rec = record(tmp_path / "r2", field, ["C7"], resumes={"reached_before": ["C1", "C2"]})
    assert read_record(rec).reached == ("C1", "C2", "C7")


def test_bad_records_are_one_line(tmp_path: Path, field: Path) -> None:
    with pytest.raises(OptionError, match="not a flight record"):
        read_record(tmp_path)
    rec = record(tmp_path / "gone", tmp_path / "moved.geojson", ["C1"])
    with pytest.raises(OptionError, match="is not found from here; pass --field"):
        read_record(rec)
    assert read_record(rec, field).reached == ("C1",)
    other = record(tmp_path / "other", field, ["Z9"])
    with pytest.raises(OptionError, match="'Z9' are not in"):
        read_record(other)
