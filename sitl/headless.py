"""Fly a mission on the simulated vehicle without a link, as fast as Python steps it.

For tests and for checking the flight model against the real autopilots' flown times: the
vehicle is the same (`vehicle.build`), only the MAVLink link is replaced by a list. The arming
path is each autopilot's own (PX4: MISSION mode, then arm; ArduCopter: GUIDED, arm,
MISSION_START), started as soon as the vehicle is ready.

    t = headless.fly(items, "ardupilot", home=(2.8167, 101.5012, 12.0))
    t.total_s, t.airborne_s, t.phases
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .autopilot import Command
from .mission_protocol import MissionItem
from .personality import MISSION, Mode
from .vehicle import SimConfig, build

DT = 0.05


@dataclass
class FlightTimes:
    """Sim seconds. takeoff: arm -> first item after the takeoff current; waypoints: -> the end
    item (RTL / LAND / LOITER_UNLIM) current; end: -> landed; ground: landed -> disarmed."""

    total_s: float
    airborne_s: float
    phases: dict[str, float]
    texts: list[tuple[float, str]] = field(default_factory=list)
    track: list[tuple[float, float, float, float, float]] = field(default_factory=list)  # t, e, n, u, v


class Headless:
    def __init__(self, config: SimConfig) -> None:
        self.sent: list[Any] = []
        self.texts: list[tuple[float, str]] = []
        self.p, self.params, self.missions, self.ap, self.telemetry = build(
            config, self._send, lambda _s: None
        )

    def _send(self, msg: Any) -> None:
        if msg.get_type() == "STATUSTEXT":
            self.texts.append((self.ap.t, msg.text))

    def step(self, dt: float = DT) -> None:
        self.ap.step(dt)
        self.ap.dirty.clear()

    def run_until(self, pred: Any, max_s: float) -> bool:
        end = self.ap.t + max_s
        while self.ap.t < end:
            if pred():
                return True
            self.step()
        return bool(pred())

    def command(self, cmd: int, *params: float) -> int:
        p = (*params, *([0.0] * (7 - len(params))))
        return self.ap.command(Command(cmd, p))  # type: ignore[arg-type]


def items_from_plan(plan: dict[str, Any], autopilot: str) -> list[MissionItem]:
    """A QGC .plan's SimpleItems as stored items (ArduPilot: with a home slot at seq 0)."""
    out: list[MissionItem] = []
    raw = plan["mission"]["items"]
    if autopilot == "ardupilot":
        lat, lon, alt = plan["mission"]["plannedHomePosition"]
        out.append(MissionItem(0, 0, 16, 0, 1, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), alt))
    for it in raw:
        p = [math.nan if v is None else float(v) for v in it["params"]]
        geo = it["frame"] in (0, 3, 5, 6, 10, 11) and it["command"] not in (203, 202, 1000)
        x, y = (round(p[4] * 1e7), round(p[5] * 1e7)) if geo else (int(p[4]), int(p[5]))
        out.append(
            MissionItem(len(out), it["frame"], it["command"], 0, 1, p[0], p[1], p[2], p[3], x, y, p[6])
        )
    return out


def fly(
    items: list[MissionItem],
    autopilot: str,
    home: tuple[float, float, float],
    params: dict[str, float] | None = None,
    max_s: float = 4000.0,
    keep_track: bool = False,
) -> FlightTimes:
    """Upload `items`, fly them with the autopilot's own arming path, return the times."""
    h = Headless(SimConfig(home=home, autopilot=autopilot))
    for name, value in (params or {}).items():
        h.params.set(name, value)
    ap = h.ap
    mode = Mode.GUIDED if autopilot == "ardupilot" else None
    h.run_until(lambda: ap.arm_refusal(mode) is None, 120.0)
    result = h.missions.upload_now(MISSION, items)
    if result != mavlink.MAV_MISSION_ACCEPTED:
        raise ValueError(f"upload refused: {result}")
    if autopilot == "ardupilot":
        h.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 4)
        t_arm = ap.t
        assert h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED, h.texts[-3:]
        h.command(mavlink.MAV_CMD_MISSION_START)
    else:
        h.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 4, 4)
        t_arm = ap.t
        assert h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED, h.texts[-3:]
    first = 2 if autopilot == "ardupilot" else 1
    end_seq = next(
        (it.seq for it in items if it.command in (20, 21, 17)), len(items) - 1
    )  # the end item (RTL / LAND / LOITER_UNLIM)
    marks: dict[str, float] = {}
    lift = land = None
    track = []
    end = ap.t + max_s
    while ap.t < end and (ap.armed or ap.t - t_arm < 1.0):
        h.step()
        seq = ap.run.seq
        if "first" not in marks and seq > first - 1 and not ap.climbing and ap.took_off:
            marks["first"] = ap.t
        if "end" not in marks and seq >= end_seq:
            marks["end"] = ap.t
        ls = ap.landed_state()
        if lift is None and ls != mavlink.MAV_LANDED_STATE_ON_GROUND:
            lift = ap.t
        if lift is not None and land is None and ls == mavlink.MAV_LANDED_STATE_ON_GROUND and ap.took_off:
            land = ap.t
        if keep_track:
            s = ap.model.state
            track.append((ap.t - t_arm, s.e, s.n, s.u, s.ground_speed))
    t_disarm = ap.t
    land = land if land is not None else t_disarm
    lift = lift if lift is not None else t_disarm
    m1, m2 = marks.get("first", t_disarm), marks.get("end", t_disarm)
    phases = {
        "takeoff": m1 - t_arm,
        "waypoints": m2 - m1,
        "end": land - m2,
        "ground": t_disarm - land,
    }
    return FlightTimes(t_disarm - t_arm, land - lift, phases, h.texts, track)
