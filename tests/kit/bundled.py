"""The bundled fields (missions/*.geojson), each planned once per test session."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FIELDS = tuple(sorted(p.stem for p in MISSIONS.glob("*.geojson")))


@functools.cache
def planned(name: str) -> Any:
    """`plan_field` of missions/<name>.geojson with the default options (as `gcs-plan plan`)."""
    from gcs_planner.plan.pipeline import plan_field
    from gcs_planner.plan.planner import PlanOptions

    return plan_field(MISSIONS / f"{name}.geojson", PlanOptions())
