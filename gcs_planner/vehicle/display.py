"""What the operator sees during a flight: a rich Live panel on a terminal, plain lines otherwise.

The watchers in fly.py only write into `FlightStatus`; the display reads it, so a slow terminal
never delays telemetry handling.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Protocol

PX4_MAIN = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 5: "ACRO", 6: "OFFBOARD", 7: "STABILIZED"}
PX4_AUTO = {1: "READY", 2: "TAKEOFF", 3: "HOLD", 4: "MISSION", 5: "RTL", 6: "LAND"}
ARDUCOPTER = {
    0: "STABILIZE",
    1: "ACRO",
    2: "ALT_HOLD",
    3: "AUTO",
    4: "GUIDED",
    5: "LOITER",
    6: "RTL",
    7: "CIRCLE",
    9: "LAND",
    16: "POSHOLD",
    17: "BRAKE",
    21: "SMART_RTL",
}


def mode_name(dialect: str, custom_mode: int) -> str:
    """The autopilot's own mode name from HEARTBEAT.custom_mode."""
    if dialect == "ardupilot":
        return ARDUCOPTER.get(custom_mode, f"MODE {custom_mode}")
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    if main == 4:
        return PX4_AUTO.get(sub, f"AUTO {sub}")
    return PX4_MAIN.get(main, f"MODE {main}")


@dataclass
class FlightStatus:
    """Live flight state, written by the telemetry watchers."""

    total_items: int = 0
    current_item: int = 0
    checkpoints_total: int = 0
    checkpoints_done: int = 0
    flown_m: float = 0.0
    remaining_m: float = math.nan
    eta_s: float = math.nan  # vehicle seconds
    speedup: float = 1.0
    lat: float = math.nan  # where it is (a fleet's later takeoffs wait for the others to be clear)
    lon: float = math.nan
    rel_alt_m: float = math.nan
    ground_speed_m_s: float = math.nan
    battery_pct: float = math.nan
    battery_v: float = math.nan
    mode: str = "?"
    armed: bool = False
    landed_state: str = "?"
    connected: bool = True
    lost_since: float | None = None
    lost_total_s: float = 0.0
    phase: str = "starting"
    texts: deque[str] = field(default_factory=lambda: deque(maxlen=6))

    def eta_text(self) -> str:
        if not math.isfinite(self.eta_s):
            return "-"
        if self.speedup != 1:
            return f"{self.eta_s:.0f} s ({self.eta_s / self.speedup:.0f} s wall at {self.speedup:g}x)"
        return f"{self.eta_s:.0f} s"

    def line(self) -> str:
        link = "LINK LOST" if not self.connected else "link ok"
        bat = f"{self.battery_pct:.0f}%" if math.isfinite(self.battery_pct) else "-"
        return (
            f"[{self.phase}] item {self.current_item}/{self.total_items} | checkpoints "
            f"{self.checkpoints_done}/{self.checkpoints_total} | flown {self.flown_m:.0f} m, left "
            f"{_num(self.remaining_m, '.0f')} m, ETA {self.eta_text()} | "
            f"alt {_num(self.rel_alt_m, '.1f')} m | "
            f"gs {_num(self.ground_speed_m_s, '.1f')} m/s | bat {bat} | {self.mode}"
            f"{' armed' if self.armed else ''} | {link}"
        )


def _num(x: float, fmt: str) -> str:
    return format(x, fmt) if math.isfinite(x) else "-"


class Display(Protocol):
    def start(self) -> None: ...
    def update(self) -> None: ...
    def event(self, text: str) -> None: ...
    def stop(self) -> None: ...


class LineDisplay:
    """Plain output for logs and pipes: events as they happen, a status line every few seconds."""

    def __init__(self, status: FlightStatus, every_s: float = 2.0, out: Any = None) -> None:
        self.status = status
        self.every_s = every_s
        self.out = out or sys.stdout
        self._last = 0.0

    def start(self) -> None:
        self._last = 0.0

    def update(self) -> None:
        now = time.monotonic()
        if now - self._last >= self.every_s:
            self._last = now
            print(self.status.line(), file=self.out, flush=True)

    def event(self, text: str) -> None:
        print(text, file=self.out, flush=True)

    def stop(self) -> None:
        print(self.status.line(), file=self.out, flush=True)


class LiveDisplay:
    """rich Live panel, redrawn a few times a second."""

    def __init__(self, status: FlightStatus) -> None:
        from rich.console import Console
        from rich.live import Live

        self.status = status
        self.console = Console()
        self.live = Live(self._render(), console=self.console, refresh_per_second=4, transient=False)

    def _render(self) -> Any:
        from rich.table import Table
        from rich.text import Text

        s = self.status
        t = Table(title=f"gcs-planner flight — {s.phase}", show_header=False, expand=False)
        t.add_column(style="bold")
        t.add_column()
        link = "[red]LOST[/red]" if not s.connected else "ok"
        if not s.connected and s.lost_since is not None:
            link += f" for {time.monotonic() - s.lost_since:.1f} s"
        rows = [
            ("mission item", f"{s.current_item} / {s.total_items}"),
            ("checkpoints", f"{s.checkpoints_done} / {s.checkpoints_total}"),
            ("flown / remaining", f"{s.flown_m:.0f} m / {_num(s.remaining_m, '.0f')} m"),
            ("ETA", s.eta_text()),
            ("altitude", f"{_num(s.rel_alt_m, '.1f')} m above home"),
            ("ground speed", f"{_num(s.ground_speed_m_s, '.1f')} m/s"),
            ("battery", f"{_num(s.battery_pct, '.0f')} % ({_num(s.battery_v, '.2f')} V)"),
            ("mode", f"{s.mode} ({'armed' if s.armed else 'disarmed'}, {s.landed_state})"),
            ("link", link + (f" (total lost {s.lost_total_s:.1f} s)" if s.lost_total_s else "")),
        ]
        for k, v in rows:
            t.add_row(k, v)
        for text in s.texts:
            t.add_row("", Text(text, style="dim"))  # a vehicle's text is not markup
        return t

    def start(self) -> None:
        self.live.start()

    def update(self) -> None:
        self.live.update(self._render())

    def event(self, text: str) -> None:
        self.status.texts.append(text)
        self.live.console.print(text, markup=False, highlight=False)

    def stop(self) -> None:
        self.live.update(self._render())
        self.live.stop()


class FleetDisplay:
    """One display for a fleet: a row per vehicle (a rich table on a terminal, a line per vehicle
    every few seconds otherwise) and the vehicles' events, each named by its vehicle. Each flight
    talks to its own `view(k)`; the display runs from the first flight's start to the last's stop."""

    def __init__(
        self, statuses: list[FlightStatus], live: bool, every_s: float = 2.0, out: Any = None
    ) -> None:
        self.statuses = statuses
        self.every_s = every_s
        self.out = out or sys.stdout
        self.texts: deque[str] = deque(maxlen=8)
        self._open: set[int] = set()
        self._last = 0.0
        self._live: Any = None
        self._closed = False
        if live and sys.stdout.isatty():
            from rich.live import Live

            self._live = Live(self._render(), refresh_per_second=4, transient=False)

    def view(self, k: int) -> Display:
        """The Display vehicle `k` (1-based) flies with."""
        return _VehicleView(self, k)

    def _render(self) -> Any:
        from rich.console import Group
        from rich.table import Table
        from rich.text import Text

        t = Table(title="gcs-planner fleet", expand=False)
        for name in ("vehicle", "phase", "item", "checkpoints", "flown / left m", "ETA", "alt m", "gs m/s"):
            t.add_column(name)
        for name in ("battery", "mode", "link"):
            t.add_column(name)
        for k, s in enumerate(self.statuses, 1):
            bat = f"{s.battery_pct:.0f} %" if math.isfinite(s.battery_pct) else "-"
            mode = f"{s.mode}{' armed' if s.armed else ''}"
            t.add_row(
                str(k), s.phase, f"{s.current_item}/{s.total_items}",
                f"{s.checkpoints_done}/{s.checkpoints_total}",
                f"{s.flown_m:.0f} / {_num(s.remaining_m, '.0f')}", s.eta_text(),
                _num(s.rel_alt_m, ".1f"), _num(s.ground_speed_m_s, ".1f"), bat, mode,
                "ok" if s.connected else "[red]LOST[/red]",
            )  # fmt: skip
        # the last events under the table, whole lines (a vehicle's text is not markup)
        return Group(t, *(Text(text, style="dim") for text in self.texts))

    def _lines(self) -> None:
        for k, s in enumerate(self.statuses, 1):
            print(f"[vehicle {k}] {s.line()}", file=self.out, flush=True)

    def _start(self, k: int) -> None:
        if not self._open and self._live is not None:
            self._live.start()
        self._open.add(k)
        self._closed = False

    def update(self) -> None:
        if self._live is not None:
            self._live.update(self._render())
            return
        now = time.monotonic()
        if now - self._last >= self.every_s:
            self._last = now
            self._lines()

    def event(self, k: int, text: str) -> None:
        line = f"[vehicle {k}] {text}"
        self.texts.append(line)
        if self._live is not None:
            self._live.console.print(line, markup=False, highlight=False)
        else:
            print(line, file=self.out, flush=True)

    def _stop(self, k: int) -> None:
        self._open.discard(k)
        if not self._open:
            self.close()

    def close(self) -> None:
        """The last picture of every vehicle (also when some never took off), once."""
        if self._closed:
            return
        self._closed = True
        if self._live is not None:
            if self._live.is_started:
                self._live.update(self._render())
                self._live.stop()
            return
        self._lines()


class _VehicleView:
    def __init__(self, fleet: FleetDisplay, k: int) -> None:
        self.fleet, self.k = fleet, k

    def start(self) -> None:
        self.fleet._start(self.k)

    def update(self) -> None:
        self.fleet.update()

    def event(self, text: str) -> None:
        self.fleet.event(self.k, text)

    def stop(self) -> None:
        self.fleet._stop(self.k)


def make_display(status: FlightStatus, live: bool) -> Display:
    """Live panel only on a real terminal and when not disabled (`--no-live`)."""
    if live and sys.stdout.isatty():
        return LiveDisplay(status)
    return LineDisplay(status)
