"""One raw pymavlink ground station for the bundled vehicle and the real SITLs alike.

A reader thread keeps every message from the autopilot (its system id, component 1) with the
vehicle's own time (the latest time_boot_ms seen, so rates and delays are in SIM seconds); a
second thread sends a GCS heartbeat every wall second. Mission transfers follow the protocol
step by step, so both vehicles are asked exactly the same questions.
"""

from __future__ import annotations

import contextlib
import math
import os
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import partial
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav

MISSION, FENCE, RALLY = 0, 1, 2


@dataclass(frozen=True)
class Item:
    """A mission item as MISSION_ITEM_INT carries it (x/y int; NaN compares equal to NaN)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MISSION

    FIELDS = (
        "frame",
        "command",
        "current",
        "autocontinue",
        "param1",
        "param2",
        "param3",
        "param4",
        "x",
        "y",
        "z",
        "mission_type",
    )

    def key(self) -> tuple[Any, ...]:
        return tuple(
            "NaN" if isinstance(v, float) and math.isnan(v) else v for v in (self.seq, *self.values())
        )

    def values(self) -> tuple[Any, ...]:
        return tuple(getattr(self, f) for f in self.FIELDS)

    @staticmethod
    def of(m: Any) -> Item:
        return Item(
            m.seq,
            m.frame,
            m.command,
            m.current,
            m.autocontinue,
            m.param1,
            m.param2,
            m.param3,
            m.param4,
            int(m.x),
            int(m.y),
            m.z,
            m.mission_type,
        )


def diff(a: list[Item], b: list[Item]) -> list[str]:
    """Field-by-field differences between two downloads ("" when identical)."""
    out = []
    if len(a) != len(b):
        out.append(f"count {len(a)} != {len(b)}")
    for x, y in zip(a, b, strict=False):
        for f, vx, vy in zip(Item.FIELDS, x.values(), y.values(), strict=True):
            same = vx == vy or (
                isinstance(vx, float) and isinstance(vy, float) and math.isnan(vx) and math.isnan(vy)
            )
            if not same:
                out.append(f"seq {x.seq} cmd {x.command} {f}: {vx!r} != {vy!r}")
    return out


def _is_item(seq: int, mtype: int, m: Any) -> bool:
    return bool(m.seq == seq and m.mission_type == mtype)


class Client:
    def __init__(
        self,
        url: str,
        sysid: int | None = None,
        timeout_s: float = 60.0,
        alive: Callable[[], bool] | None = None,
    ) -> None:
        deadline = time.monotonic() + timeout_s
        # mission_type etc. are MAVLink 2 extensions. Switched here, with the dialect, as
        # pymavlink itself switches on the first MAVLink 2 packet: setting only the variable (at
        # import, during collection) left mavutil on the 1.0 dialect while mavwp asked the
        # variable, and broke every later pymavlink waypoint-file read in the same run.
        os.environ["MAVLINK20"] = "1"
        mavutil.set_dialect("ardupilotmega")
        while True:
            try:
                self.conn = mavutil.mavlink_connection(
                    url, source_system=245, source_component=190, dialect="ardupilotmega", autoreconnect=False
                )
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        with contextlib.suppress(Exception):  # PX4's unasked streams: a small buffer drops ACKs
            self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
        self.mav = self.conn.mav
        self.alive = alive or (lambda: True)
        self.msgs: list[tuple[float, float, Any]] = []  # (wall, sim s, message) from the autopilot
        self.sim = 0.0
        self.clock_wall = -1e9  # when the vehicle's clock (a time_boot_ms) was last seen
        self.cv = threading.Condition()
        self.running = True
        self.sysid = sysid
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=self._beat, daemon=True).start()
        hb = self.wait("HEARTBEAT", timeout_s, since=0)
        if hb is None:
            raise RuntimeError(f"no heartbeat from the autopilot at {url}")
        self.sysid = hb.get_srcSystem()

    # -- threads ---------------------------------------------------------------------------------

    def _read(self) -> None:
        while self.running:
            try:
                m = self.conn.recv_match(blocking=True, timeout=0.2)
            except Exception:
                if not self.running:
                    return
                time.sleep(0.05)
                continue
            if m is None or m.get_type() == "BAD_DATA":
                if not self.alive():
                    self.running = False
                continue
            if m.get_srcComponent() != 1 or (self.sysid is not None and m.get_srcSystem() != self.sysid):
                continue
            ms = getattr(m, "time_boot_ms", None)
            with self.cv:
                if ms is not None:
                    self.sim = max(self.sim, ms / 1000.0)
                    self.clock_wall = time.monotonic()
                self.msgs.append((time.monotonic(), self.sim, m))
                self.cv.notify_all()

    def _beat(self) -> None:
        while self.running:
            with contextlib.suppress(Exception):
                self.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(1.0)

    def close(self) -> None:
        self.running = False
        time.sleep(0.25)
        with contextlib.suppress(Exception):
            self.conn.close()

    # -- waiting ---------------------------------------------------------------------------------

    def mark(self) -> int:
        with self.cv:
            return len(self.msgs)

    def wait(
        self,
        types: str | Iterable[str],
        timeout: float = 5.0,
        pred: Callable[[Any], bool] | None = None,
        since: int | None = None,
    ) -> Any:
        return self.wait_i(types, timeout, pred, since)[0]

    def wait_i(
        self,
        types: str | Iterable[str],
        timeout: float = 5.0,
        pred: Callable[[Any], bool] | None = None,
        since: int | None = None,
    ) -> tuple[Any, int]:
        """The first matching message after mark `since` (default: now) and the mark after it."""
        names = {types} if isinstance(types, str) else set(types)
        deadline = time.monotonic() + timeout
        with self.cv:
            i = len(self.msgs) if since is None else since
            while True:
                while i < len(self.msgs):
                    m = self.msgs[i][2]
                    i += 1
                    if m.get_type() in names and (pred is None or pred(m)):
                        return m, i
                left = deadline - time.monotonic()
                if left <= 0:
                    return None, i
                self.cv.wait(left)

    def since(self, i: int, types: str | Iterable[str] | None = None) -> list[Any]:
        with self.cv:
            out = [m for _, _, m in self.msgs[i:]]
        if types is None:
            return out
        names = {types} if isinstance(types, str) else set(types)
        return [m for m in out if m.get_type() in names]

    def texts(self, i: int) -> list[str]:
        """STATUSTEXTs since mark i, chunks joined (PX4 splits texts over 50 characters)."""
        out: list[str] = []
        pending: dict[int, str] = {}
        for m in self.since(i, "STATUSTEXT"):
            cid = getattr(m, "id", 0)
            if cid:
                pending[cid] = pending.get(cid, "") + m.text
                if len(m.text) < 50:
                    out.append(pending.pop(cid))
            else:
                out.append(m.text)
        return out + list(pending.values())

    def heartbeat(self, timeout: float = 5.0, pred: Callable[[Any], bool] | None = None) -> Any:
        return self.wait("HEARTBEAT", timeout, pred)

    def settle(self) -> None:
        """Let the vehicle finish what it says about the last request: a second of its time and
        0.8 s of ours (PX4 queues its STATUSTEXTs behind the ACK)."""
        t0 = time.monotonic()
        self.sim_wait(1.0)
        time.sleep(max(0.0, 0.8 - (time.monotonic() - t0)))

    def clock_fresh(self) -> bool:
        return time.monotonic() - self.clock_wall < 1.0

    def sim_wait(self, seconds: float, wall_timeout: float = 60.0) -> None:
        """Let `seconds` of the vehicle's own time pass: by its clock (time_boot_ms) while it
        streams one, else by its heartbeats (1 Hz of sim time on both autopilots)."""
        i, t0 = self.mark(), self.sim
        deadline = time.monotonic() + wall_timeout
        while time.monotonic() < deadline:
            # Asked each time: a clock that stops (its streams were just turned off, e.g. by
            # REQUEST_DATA_STREAM ALL stop) hands over to the heartbeats instead of timing out.
            if self.clock_fresh() and self.sim - t0 >= seconds:
                return
            if not self.clock_fresh() and len(self.since(i, "HEARTBEAT")) >= seconds + 1:
                return
            time.sleep(0.02)

    def rates(self, sim_seconds: float, wall_timeout: float = 60.0) -> tuple[dict[str, float], float]:
        """Messages per SIM second of each type over a window; the sim length from the vehicle's
        clock (time_boot_ms), or from its heartbeats (1 Hz on both) when it sends no clock."""
        i, fresh = self.mark(), self.clock_fresh()
        self.sim_wait(sim_seconds, wall_timeout)
        msgs = self.since(i)
        timed = [
            m.time_boot_ms / 1000.0 for m in msgs if m.get_type() in ("GLOBAL_POSITION_INT", "SYSTEM_TIME")
        ]
        if fresh and len(timed) >= 2 and max(timed) > min(timed):
            span = max(timed) - min(timed)  # the vehicle's own clock, from a message it always keeps
        else:
            span = max(1.0, sum(m.get_type() == "HEARTBEAT" for m in msgs) - 1.0)
        c = Counter(m.get_type() for m in msgs)
        return {k: n / span for k, n in c.items()}, span

    # -- commands --------------------------------------------------------------------------------

    def command(self, cmd: int, *params: float, timeout: float = 3.0, retries: int = 2) -> Any:
        p = [*params, *([0.0] * (7 - len(params)))]
        for attempt in range(retries + 1):
            i = self.mark()
            self.mav.command_long_send(self.sysid, 1, cmd, attempt, *p)
            ack = self.wait("COMMAND_ACK", timeout, lambda m: m.command == cmd, since=i)
            if ack is not None:
                return ack
        return None

    def set_interval(self, msg_id: int, hz: float) -> Any:
        return self.command(
            mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1 if hz < 0 else (0 if hz == 0 else 1e6 / hz)
        )

    def param(self, name: str, timeout: float = 3.0) -> Any:
        for _ in range(3):
            i = self.mark()
            self.mav.param_request_read_send(self.sysid, 1, name.encode(), -1)
            m = self.wait("PARAM_VALUE", timeout, lambda m: m.param_id.rstrip("\x00") == name, since=i)
            if m is not None:
                return m
        return None

    # -- mission protocol ------------------------------------------------------------------------

    def upload(
        self, items: list[Item], mission_type: int = MISSION, use_int: bool = True, timeout: float = 30.0
    ) -> tuple[int | None, list[tuple[str, int]]]:
        """(MAV_MISSION_RESULT or None on timeout, the (request type, seq) asked, repeats of the
        same request dropped: PX4 re-requests after 250 ms of its own time, so their number
        depends on how fast this client answers)."""
        t = mission_type
        i = self.mark()
        self.mav.mission_count_send(self.sysid, 1, len(items), t)
        requests: list[tuple[str, int]] = []
        deadline = time.monotonic() + timeout
        last = time.monotonic()
        while time.monotonic() < deadline:
            m, i = self._next_answer(t, i)
            if m is None:
                if time.monotonic() - last > 4.0:
                    self.mav.mission_count_send(self.sysid, 1, len(items), t)
                    last = time.monotonic()
                continue
            last = time.monotonic()
            if m.get_type() == "MISSION_ACK":
                return m.type, requests
            if (m.get_type(), m.seq) not in requests:
                requests.append((m.get_type(), m.seq))
            if m.seq < len(items):
                self._send_item(items[m.seq], use_int)
        return None, requests

    def upload_answering(
        self, items: list[Item], mission_type: int, instead: dict[int, int], timeout: float = 30.0
    ) -> list[int]:
        """Every MISSION_ACK result of an upload whose request for seq k is answered, once, with
        item instead[k]; the upload is over once an ACK is followed by 1.5 s without a request."""
        t, sent_instead = mission_type, set()
        i = self.mark()
        self.mav.mission_count_send(self.sysid, 1, len(items), t)
        acks: list[int] = []
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            m, i = self._next_answer(t, i)
            if m is None:
                if acks:
                    break
                continue
            if m.get_type() == "MISSION_ACK":
                acks.append(m.type)
                continue
            seq = m.seq
            if seq in instead and seq not in sent_instead:
                sent_instead.add(seq)
                seq = instead[seq]
            if seq < len(items):
                self._send_item(items[seq], True)
        return acks

    def _next_answer(self, mission_type: int, since: int) -> tuple[Any, int]:
        """The vehicle's next request or ACK of an upload of this type, within 1.5 s (None)."""
        return self.wait_i(
            ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"),
            1.5,
            lambda m: getattr(m, "mission_type", 0) == mission_type,
            since=since,
        )

    def _send_item(self, it: Item, use_int: bool) -> None:
        args = (it.param1, it.param2, it.param3, it.param4)
        if use_int:
            self.mav.mission_item_int_send(
                self.sysid,
                1,
                it.seq,
                it.frame,
                it.command,
                it.current,
                it.autocontinue,
                *args,
                it.x,
                it.y,
                it.z,
                it.mission_type,
            )
        else:
            geo = it.frame in (0, 3, 5, 6, 10, 11) and it.command not in (203, 202, 1000)
            s = 1e-7 if geo else 1.0
            self.mav.mission_item_send(
                self.sysid,
                1,
                it.seq,
                it.frame,
                it.command,
                it.current,
                it.autocontinue,
                *args,
                it.x * s,
                it.y * s,
                it.z,
                it.mission_type,
            )

    def download(
        self, mission_type: int = MISSION, use_int: bool = True, timeout: float = 20.0
    ) -> list[Item] | None:
        t = mission_type
        count = None
        for _ in range(3):
            i = self.mark()
            self.mav.mission_request_list_send(self.sysid, 1, t)
            c = self.wait("MISSION_COUNT", 3.0, lambda m: m.mission_type == t, since=i)
            if c is not None:
                count = c.count
                break
        if count is None:
            return None
        out: list[Item] = []
        deadline = time.monotonic() + timeout
        while len(out) < count and time.monotonic() < deadline:
            seq = len(out)
            i = self.mark()
            if use_int:
                self.mav.mission_request_int_send(self.sysid, 1, seq, t)
            else:
                self.mav.mission_request_send(self.sysid, 1, seq, t)
            r = self.wait(
                ("MISSION_ITEM_INT", "MISSION_ITEM"),
                1.5,
                partial(_is_item, seq, t),
                since=i,
            )
            if r is None:
                continue
            if r.get_type() == "MISSION_ITEM":
                geo = r.frame in (0, 3, 5, 6, 10, 11) and r.command not in (203, 202, 1000)
                s = 1e7 if geo else 1.0
                r.x, r.y = round(r.x * s), round(r.y * s)
            out.append(Item.of(r))
        self.mav.mission_ack_send(self.sysid, 1, 0, t)
        return out if len(out) == count else None

    def clear(self, mission_type: int = MISSION) -> int | None:
        i = self.mark()
        self.mav.mission_clear_all_send(self.sysid, 1, mission_type)
        a = self.wait("MISSION_ACK", 3.0, lambda m: m.mission_type == mission_type, since=i)
        return None if a is None else a.type
