"""What the fidelity tests share: the tool's own exports, the vehicle pairs, text normalising."""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mavclient import FENCE, MISSION, RALLY, Client, Item
from ports import LineReader
from pymavlink.dialects.v20 import ardupilotmega as mav
from realsitlkit import SIH_STARVED

from sitl import real

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "missions" / "fig5_nine.geojson"
HOME = (2.8167, 101.5012, 12.0)  # fig5_nine's start (lat, lon, AMSL)
#: Real SITL speed-ups: both run their timers in sim time. ArduCopter at 20 slows its streams
#: when this client falls behind on TCP (2 Hz requested, 1 Hz seen), at 10 it keeps them. PX4
#: at 4, as `gcs-plan upload --sitl px4` starts it: on this shared 2-core machine SIH at 8 fell
#: behind (achieved 4.6-4.7 of 5 in the probe runs) and its lockstep stretched the sim clock.
REAL_SPEEDUP = {"px4": 4.0, "ardupilot": 10.0}
#: The bundled vehicle runs at the same speed-up, so the two clocks stay roughly in step.
SIM_SPEEDUP = REAL_SPEEDUP


@functools.cache
def planned() -> Any:
    """fig5_nine planned once, as `gcs-plan export` plans it."""
    from gcs_planner.cli.args import plan_options
    from gcs_planner.cli.options import PLANNING, defaults
    from gcs_planner.plan.pipeline import plan_field

    return plan_field(FIG5, plan_options(defaults(PLANNING))).route


def _items(tool_items: Any) -> list[Item]:
    return [
        Item(
            it.seq,
            it.frame,
            it.command,
            it.current,
            it.autocontinue,
            it.param1,
            it.param2,
            it.param3,
            it.param4,
            it.x_int,
            it.y_int,
            it.z,
            it.mission_type,
        )
        for it in tool_items
    ]


#: The tool's export variations: (mission type, MissionOptions fields).
VARIANTS: dict[str, tuple[int, dict[str, Any]]] = {
    "default": (MISSION, {}),
    "photo": (MISSION, {"camera": "photo"}),
    "gimbal-90": (MISSION, {"gimbal_pitch_deg": -90.0}),
    "end-land": (MISSION, {"end": "land", "hold_s": 0.0}),
    "end-loiter": (MISSION, {"end": "loiter"}),
    "fence": (FENCE, {}),
    "rally": (RALLY, {}),
}


def export(kind: str, variant: str) -> list[Item]:
    """The tool's own items for fig5_nine (gcs_planner.mission.build), ready for the wire."""
    from gcs_planner.mission import MissionOptions
    from gcs_planner.mission.build import build_mission, mission_items_fence, mission_items_rally
    from gcs_planner.mission.items import RallyPoint

    mtype, opts = VARIANTS[variant]
    route = planned()
    mission = build_mission(route, MissionOptions(**opts), kind)  # type: ignore[arg-type]
    if mtype == FENCE:
        return _items(mission_items_fence(mission))
    if mtype == RALLY:
        points = [RallyPoint(v.lat, v.lon, 20.0) for v in route.visits[:2]]
        return _items(mission_items_rally(dataclasses.replace(mission, rally=tuple(points))))
    return _items(mission.items)


def short_mission(kind: str, end: str) -> list[Item]:
    """Takeoff to 5 m, a waypoint 15 m north, then RTL or LAND there: a flight of about a
    minute of sim time on both autopilots."""
    lat, lon, alt = HOME
    north = round((lat + math.degrees(15.0 / 6378137.0)) * 1e7)
    here = (round(lat * 1e7), round(lon * 1e7))
    items = []
    if kind == "ardupilot":
        items.append(Item(0, 0, 16, 0, 1, 0, 0, 0, 0, *here, alt))
    nan = math.nan
    items.append(Item(len(items), 3, 22, 0, 1, 0, 0, 0, nan, *here, 5.0))
    yaw = 0.0 if kind == "ardupilot" else nan
    items.append(Item(len(items), 3, 16, 0, 1, 0.0, 2.0, 0.0, yaw, north, here[1], 5.0))
    if end == "rtl":
        items.append(Item(len(items), 2, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0.0))
    else:
        items.append(Item(len(items), 3, 21, 0, 1, 0, 0, 0, 0, north, here[1], 0.0))
    return [dataclasses.replace(it, current=int(it.seq == 0)) for it in items]


@dataclass
class Side:
    """One vehicle with the shared client: `real` (a SITL build) or `sim` (the bundled one)."""

    name: str
    kind: str
    client: Client
    stop: Callable[[], None]
    log: Callable[[], str] = lambda: ""
    log_path: Path | None = None

    def log_mark(self) -> int:
        return self.log_path.stat().st_size if self.log_path is not None else 0

    def logged_texts(self, mark: int) -> list[str]:
        """The texts PX4 sent since `mark` as its console logged them ("INFO  [commander] Armed
        by external command<TAB>"): every one, where the UDP client may miss some under load."""
        if self.log_path is None:
            return []
        with self.log_path.open("rb") as f:
            f.seek(mark)
            lines = f.read().decode(errors="replace").splitlines()
        return [m.group(1) for line in lines if (m := _LOGGED_TEXT.match(line))]


@contextmanager
def real_side(kind: str) -> Iterator[Side]:
    s = real.start(kind, HOME, speedup=REAL_SPEEDUP[kind])  # type: ignore[arg-type]
    try:
        url = s.url.replace("udpin://", "udpin:").replace("tcpout://", "tcp:")
        c = Client(url, sysid=s.sysid, alive=lambda: s.process.poll() is None)
        try:
            yield Side("real", kind, c, s.stop, log=lambda: s.log_tail(40), log_path=s.log_path)
        finally:
            c.close()
    finally:
        s.stop()


@contextmanager
def sim_side(kind: str, *extra: str) -> Iterator[Side]:
    """The bundled vehicle as its own process (`python -m sitl`, so it shares no interpreter lock
    with the clients), on a port the OS picked: UDP (silent until we speak) for PX4, a TCP
    server for ArduPilot as the real SITL is. Stopped by PID."""
    lat, lon, alt = HOME
    args = [
        sys.executable,
        "-m",
        "sitl",
        "--home",
        f"{lat},{lon},{alt}",
        "--autopilot",
        kind,
        "--speedup",
        f"{SIM_SPEEDUP[kind]:g}",
        "-v",
        *extra,
    ]
    args += ["--tcp-server", "0"] if kind == "ardupilot" else ["--udp-target", "none"]
    log = tempfile.NamedTemporaryFile("w+", prefix=f"sitl-{kind}-", suffix=".log", delete=False)  # noqa: SIM115
    proc = subprocess.Popen(
        args, cwd=ROOT, stdout=subprocess.PIPE, stderr=log, text=True, start_new_session=True
    )

    def stop() -> None:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)

    try:
        line = LineReader(proc.stdout).line(60.0) if proc.stdout else ""  # never blocks for ever
        m = re.search(r"MAVSDK: (\w+)://([\d.]+):(\d+)", line)
        assert m is not None, f"no ready line from python -m sitl: {line!r}"
        scheme, host, port = m.groups()
        url = f"tcp:{host}:{port}" if scheme == "tcpout" else f"udpout:{host}:{port}"
        c = Client(url, sysid=1, alive=lambda: proc.poll() is None)
        try:
            yield Side("sim", kind, c, stop, log=lambda: Path(log.name).read_text(errors="replace")[-4000:])
        finally:
            c.close()
    finally:
        stop()
        log.close()
        Path(log.name).unlink(missing_ok=True)


#: PX4's unasked high-rate streams (~3000 messages per wall second at speed-up 8) make a Python
#: client lose COMMAND_ACKs on a busy machine; after the unasked-telemetry test both vehicles get
#: the same requests to stop them (as the probe runs did), and GLOBAL_POSITION_INT at 10 Hz.
HEAVY = (30, 105, 31, 32, 331, 36, 83, 85, 132, 141, 230, 241)


def quiet(side: Side) -> None:
    if getattr(side, "_quiet", False) or side.kind != "px4":
        return
    for mid in HEAVY:
        side.client.set_interval(mid, -1)
    side.client.set_interval(33, 10.0)
    side._quiet = True  # type: ignore[attr-defined]


_LOGGED_TEXT = re.compile(r"^(?:INFO|WARN|ERROR)\s+\[\w+\] (?:\x1b\[[\d;]*m)?(.*\t)(?:\x1b\[0m)?$")

# -- STATUSTEXT normalising ----------------------------------------------------------------------

#: Texts that come from boot, sensors or logging at moments unrelated to what is being compared,
#: and PX4 SIH's own starved sensors (SIH_STARVED: the host, not the autopilot answering the flight;
#: a starvation in flight shows in the modes and times compared beside).
NOISE = re.compile(
    r"^(EKF3 |AHRS|GPS 1|Barometer|Calibrating|ArduPilot Ready|RCInput|RC7:|Field Elevation|"
    rf"\[logger\]|PreArm: |Geofence|RTL: unsupported|{SIH_STARVED.pattern})"
)
_NUMBERS = [
    (re.compile(r"SIM Hit ground at [-\d.]+ m/s"), "SIM Hit ground at <v> m/s"),
    (re.compile(r"RTL: start return at \d+ m \(\d+ m above"), "RTL: start return at <amsl> m (<rel> m above"),
]


def normal_texts(texts: list[str]) -> list[str]:
    """Texts without noise, trailing tabs kept (PX4 sends them), measured numbers masked."""
    out = []
    for t in texts:
        if NOISE.match(t.rstrip("\t")):
            continue
        for pat, rep in _NUMBERS:
            t = pat.sub(rep, t)
        out.append(t)
    return out


def on_both(pair: tuple[Side, Side], fn: Callable[[Side], Any]) -> tuple[Any, Any]:
    """fn(real) and fn(sim) at the same time (each in its own thread), so the two vehicles are
    asked at about the same moment of their own clocks; exceptions propagate."""
    with ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(fn, side) for side in pair]
        return futures[0].result(), futures[1].result()


#: What a vehicle answers when this raw client's transfer broke down rather than to what it was
#: sent. ArduCopter re-requests an item after 1 s of its own time (0.1 s of ours at speed-up 10);
#: an item this client, late, sends twice then arrives out of sequence and gets MISSION_ACK
#: INVALID_SEQUENCE, which ends the client's upload though not ArduCopter's: it cancels 8 s of its
#: time later ("Mission upload timeout"). Seen in full runs on the shared host, never alone.
TRANSFER_BROKEN = (mav.MAV_MISSION_INVALID_SEQUENCE, mav.MAV_MISSION_OPERATION_CANCELLED)


def on_both_transfer(
    pair: tuple[Side, Side], fn: Callable[[Side], Any], results: Callable[[Any], tuple[int | None, ...]]
) -> tuple[Any, Any]:
    """on_both, asked once more when either side says the transfer itself broke down. A vehicle
    that gives that answer by design gives it again, so the comparison still sees it."""
    out = on_both(pair, fn)
    if any(r in TRANSFER_BROKEN for side in out for r in results(side)):
        out = on_both(pair, fn)
    return out


def until(pred: Callable[[], bool], wall_s: float, step_s: float = 0.05) -> bool:
    deadline = time.monotonic() + wall_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(step_s)
    return pred()
