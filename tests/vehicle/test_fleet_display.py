"""The fleet's one display: a row per vehicle on a terminal (rich), `[vehicle k]` lines
otherwise, every event named by its vehicle, started by the first flight and stopped by the last."""

from __future__ import annotations

import io
import math

from rich.console import Console

from gcs_planner.vehicle.display import FleetDisplay, FlightStatus


def statuses() -> list[FlightStatus]:
    a = FlightStatus(total_items=12, current_item=5, checkpoints_total=6, checkpoints_done=3, flown_m=412.0)
    a.phase, a.mode, a.armed, a.rel_alt_m, a.battery_pct = "flying", "AUTO.MISSION", True, 20.04, 81.0
    b = FlightStatus(total_items=9, phase="waiting")
    b.connected = False
    return [a, b]


def test_the_table_has_one_row_per_vehicle_with_its_own_figures() -> None:
    d = FleetDisplay(statuses(), live=False)
    d.texts.append("[vehicle 2] vehicle: INFO: Armed by external command")
    console = Console(file=io.StringIO(), width=200, record=True)
    console.print(d._render())
    text = console.export_text()
    rows = [ln for ln in text.splitlines() if ln.strip().startswith("│ 1") or ln.strip().startswith("│ 2")]
    assert len(rows) == 2, text
    one, two = rows
    assert "flying" in one and "5/12" in one and "3/6" in one and "412" in one and "20.0" in one
    assert "81 %" in one and "AUTO.MISSION armed" in one and "ok" in one
    assert "waiting" in two and "0/9" in two and "LOST" in two
    assert "[vehicle 2] vehicle: INFO: Armed by external command" in text


def test_lines_name_their_vehicle_and_the_display_closes_once_after_the_last_flight() -> None:
    out = io.StringIO()
    d = FleetDisplay(statuses(), live=False, every_s=math.inf, out=out)
    one, two = d.view(1), d.view(2)
    one.start()
    two.start()
    one.event("armed")
    two.event("mission started")
    one.stop()
    assert out.getvalue().splitlines() == ["[vehicle 1] armed", "[vehicle 2] mission started"]
    two.stop()  # the last flight: one picture of every vehicle
    d.close()  # again at the end of the fleet: nothing more
    lines = out.getvalue().splitlines()[2:]
    assert len(lines) == 2 and lines[0].startswith("[vehicle 1] [flying] item 5/12")
    assert lines[1].startswith("[vehicle 2] [waiting] item 0/9") and "LINK LOST" in lines[1]


def test_a_vehicle_text_that_looks_like_markup_is_shown_as_it_is() -> None:
    from gcs_planner.vehicle.display import LiveDisplay

    s = FlightStatus()
    s.texts.append("vehicle: [bold]Preflight Fail[/bold]: [red] battery")
    live = LiveDisplay(s)
    console = Console(file=io.StringIO(), width=200, record=True)
    console.print(live._render())
    assert "vehicle: [bold]Preflight Fail[/bold]: [red] battery" in console.export_text()
