"""Helpers shared by the sitl tests: a raw pymavlink GCS, mission transfer (ports: tests/kit/ports.py)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil

HOME = (47.397742, 8.545594, 488.0)


class Gcs:
    """A raw pymavlink GCS bound to a port the vehicle sends to."""

    def __init__(self, url: str) -> None:
        self.conn = mavutil.mavlink_connection(url, source_system=255, source_component=190)
        self.mav = self.conn.mav

    def recv(self, types: str | list[str], timeout: float = 3.0, cond: Callable[[Any], bool] | None = None):
        deadline = time.monotonic() + timeout
        types_l = [types] if isinstance(types, str) else types
        while time.monotonic() < deadline:
            m = self.conn.recv_match(
                type=types_l, blocking=True, timeout=max(0.01, deadline - time.monotonic())
            )
            if m is not None and (cond is None or cond(m)):
                return m
        return None

    def drain(self, seconds: float) -> list[Any]:
        out = []
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            m = self.conn.recv_match(blocking=True, timeout=0.05)
            if m is not None:
                out.append(m)
        return out

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command(self, cmd: int, *params: float, timeout: float = 3.0, attempts: int = 3):
        """COMMAND_LONG, re-sent (confirmation + 1) when no ACK comes, as ground stations do: at
        speed-up 20 PX4's unasked streams can overflow this client's socket on a loaded machine."""
        p = [*params, *([0.0] * (7 - len(params)))]
        for confirmation in range(attempts):
            self.mav.command_long_send(1, 1, cmd, confirmation, *p)
            ack = self.recv("COMMAND_ACK", timeout, cond=lambda m: m.command == cmd)
            if ack is not None:
                return ack
        return None

    def close(self) -> None:
        self.conn.close()


def upload(gcs: Gcs, items: list[tuple], mission_type: int = 0, use_int: bool = True) -> Any:
    """Upload (frame, command, p1..p4, lat, lon, alt) tuples; return the final MISSION_ACK."""
    gcs.mav.mission_count_send(1, 1, len(items), mission_type)
    while True:
        m = gcs.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 3.0)
        assert m is not None, "vehicle stopped talking during upload"
        if m.get_type() == "MISSION_ACK":
            return m
        frame, cmd, p1, p2, p3, p4, lat, lon, alt = items[m.seq]
        if use_int:
            gcs.mav.mission_item_int_send(
                1, 1, m.seq, frame, cmd, int(m.seq == 0), 1, p1, p2, p3, p4,
                round(lat * 1e7), round(lon * 1e7), alt, mission_type,
            )  # fmt: skip
        else:
            gcs.mav.mission_item_send(
                1, 1, m.seq, frame, cmd, int(m.seq == 0), 1, p1, p2, p3, p4, lat, lon, alt, mission_type
            )


def download(gcs: Gcs, mission_type: int = 0, use_int: bool = True) -> list[Any]:
    gcs.mav.mission_request_list_send(1, 1, mission_type)
    cnt = gcs.recv("MISSION_COUNT", 3.0)
    assert cnt is not None and cnt.mission_type == mission_type
    out = []
    for seq in range(cnt.count):
        if use_int:
            gcs.mav.mission_request_int_send(1, 1, seq, mission_type)
            out.append(gcs.recv("MISSION_ITEM_INT", 3.0))
        else:
            gcs.mav.mission_request_send(1, 1, seq, mission_type)
            out.append(gcs.recv("MISSION_ITEM", 3.0))
        assert out[-1] is not None and out[-1].seq == seq
    gcs.mav.mission_ack_send(1, 1, 0, mission_type)
    return out


def offset(dn: float, de: float) -> tuple[float, float]:
    """Lat/lon of a point dn metres north, de metres east of HOME."""
    import math

    return HOME[0] + math.degrees(dn / 6378137.0), HOME[1] + math.degrees(
        de / (6378137.0 * math.cos(math.radians(HOME[0])))
    )
