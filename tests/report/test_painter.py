"""The picture helper: the bytes it hands back are the picture this process would draw, and any
failure of the helper falls back to drawing here, never to a missing or different picture."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from gcs_planner.report import plots
from gcs_planner.report.painter import Painter


def test_the_plan_command_writes_the_picture_this_process_draws(s2_plan: Path, s2_planned: Any) -> None:
    """s2_plan ran `gcs-plan plan` in a fresh process, where the helper draws route.png."""
    assert (s2_plan / "route.png").read_bytes() == plots.route_png(s2_planned.plan)


def test_the_helper_draws_the_same_bytes(s2_planned: Any) -> None:
    with Painter(helper=True) as painter:
        painter.ask("route_png", s2_planned.plan, title="helper")
        got = painter.picture()
    assert painter.drawn_by_helper
    assert got == plots.route_png(s2_planned.plan, title="helper")


def test_a_dead_helper_falls_back_to_drawing_here(s2_planned: Any) -> None:
    painter = Painter(helper=True)
    proc = painter._proc
    assert proc is not None
    proc.kill()
    proc.wait()
    got = painter.draw("route_png", s2_planned.plan)
    assert not painter.drawn_by_helper
    assert got == plots.route_png(s2_planned.plan)


def test_a_drawing_that_raises_raises_here() -> None:
    with Painter(helper=True) as painter, pytest.raises(AttributeError):
        painter.draw("route_png", None)
    assert not painter.drawn_by_helper


def test_a_helper_never_asked_is_stopped() -> None:
    painter = Painter(helper=True)
    proc = painter._proc
    assert proc is not None
    painter.close()
    assert proc.poll() is not None


def test_one_picture_per_painter(s2_planned: Any) -> None:
    with Painter(helper=False) as painter:
        painter.draw("route_png", s2_planned.plan)
        with pytest.raises(RuntimeError, match="one picture"):
            painter.ask("route_png", s2_planned.plan)


@pytest.mark.parametrize(("preload", "helper"), [("", True), ("import matplotlib; ", False)])
def test_a_helper_only_where_matplotlib_is_not_yet_imported(preload: str, helper: bool) -> None:
    """The helper hides matplotlib's import; where it is already paid a helper only costs."""
    code = (
        f"{preload}from gcs_planner.report.painter import Painter; "
        "p = Painter(); print(p._proc is not None); p.close()"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == str(helper)


@pytest.mark.parametrize("kind", ["sorties", "fleet"])
def test_the_helper_draws_sorties_and_fleets(s2_planned: Any, kind: str) -> None:
    """Sortie and vehicle plans pickle to the helper too (a failure would only fall back)."""
    from gcs_planner.mission import MissionOptions

    if kind == "sorties":
        from gcs_planner.mission.sorties import plan_sortie_missions

        split = plan_sortie_missions(s2_planned, MissionOptions(), "px4", 400.0).split
        assert split is not None and len(split.plans) > 1
        plans = list(split.plans)
    else:
        from gcs_planner.mission.fleet import plan_fleet_missions

        fm = plan_fleet_missions(s2_planned, MissionOptions(), "px4", 2)
        plans = [p for ps in fm.plan.plans for p in ps]
    with Painter(helper=True) as painter:
        got = painter.draw("route_png", s2_planned.plan, sorties=plans)
    assert painter.drawn_by_helper
    assert got == plots.route_png(s2_planned.plan, sorties=plans)


def test_a_request_that_does_not_pickle_is_drawn_here(s2_planned: Any) -> None:
    with Painter(helper=True) as painter:
        got = painter.draw(
            "route_png", s2_planned.plan, title=f"{len(s2_planned.plan.order)}", labels=(lambda: 0,)
        )
    assert not painter.drawn_by_helper and painter._proc is None
    assert got == plots.route_png(s2_planned.plan, title="50", labels=(lambda: 0,))
