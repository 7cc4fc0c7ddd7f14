"""How long the battery in the vehicle still flies, from what the vehicle reports.

Two sources, where the vehicle gives them: BATTERY_STATUS `time_remaining` (PX4 estimates it from
the current drawn), and the consumption seen so far on this connection: the drop of
`battery_remaining` over the airborne seconds of the flights already flown (the sorties before
this one). Neither known: nothing is said. The warning comes before arming; it never stops a
flight, the operator decides.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class BatteryReading:
    remaining_pct: float = math.nan  # BATTERY_STATUS battery_remaining (NaN: not reported)
    time_remaining_s: float = math.nan  # BATTERY_STATUS time_remaining (NaN: not reported)
    pct_per_s: float = math.nan  # consumption seen in flight on this connection


def allowed_s(reading: BatteryReading) -> tuple[float, str]:
    """Seconds of flight the battery has left and how that is known (inf, "": unknown)."""
    if math.isfinite(reading.time_remaining_s) and reading.time_remaining_s > 0:
        return reading.time_remaining_s, "the vehicle's own estimate"
    if math.isfinite(reading.remaining_pct) and math.isfinite(reading.pct_per_s) and reading.pct_per_s > 0:
        return reading.remaining_pct / reading.pct_per_s, (
            f"{reading.remaining_pct:.0f} % left at the {reading.pct_per_s * 60:.1f} %/min flown so far"
        )
    return math.inf, ""


def endurance_warning(planned_s: float, reading: BatteryReading) -> str | None:
    """The warning line when the mission takes longer than the battery allows (else None)."""
    left, how = allowed_s(reading)
    if not math.isfinite(planned_s) or planned_s <= left:
        return None
    return (
        f"the mission takes about {planned_s:.0f} s but the battery allows about {left:.0f} s ({how}): "
        "the battery failsafe may end it early; split it with --endurance-s"
    )


class BatteryWatch:
    """The newest BATTERY_STATUS and the consumption over the flights of this connection."""

    def __init__(self, v: Any) -> None:
        self.v = v
        self.latest = BatteryReading()
        self._at_start = math.nan
        self._used_pct = 0.0
        self._flown_s = 0.0

    def start(self) -> None:
        self.v.spawn(self._follow())

    async def _follow(self) -> None:
        async for msg in self.v.direct.subscribe_message("BATTERY_STATUS"):
            if msg.system_id != self.v.sysid:
                continue
            f = json.loads(msg.fields_json)
            pct = float(f.get("battery_remaining", -1))
            left = float(f.get("time_remaining", 0) or 0)
            self.latest = BatteryReading(
                remaining_pct=pct if pct >= 0 else math.nan,
                time_remaining_s=left if left > 0 else math.nan,
            )

    def reading(self) -> BatteryReading:
        rate = self._used_pct / self._flown_s if self._flown_s > 0 and self._used_pct > 0 else math.nan
        return BatteryReading(self.latest.remaining_pct, self.latest.time_remaining_s, rate)

    def flight_started(self) -> None:
        self._at_start = self.latest.remaining_pct

    def flight_ended(self, airborne_s: float) -> None:
        """Count the flight's consumption (a battery changed meanwhile shows up as a rise: ignored)."""
        used = self._at_start - self.latest.remaining_pct
        if math.isfinite(used) and used > 0 and airborne_s > 0:
            self._used_pct += used
            self._flown_s += airborne_s
