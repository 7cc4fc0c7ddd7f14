"""A raw pymavlink ground station for tests that write to a vehicle behind the tool's back."""

from __future__ import annotations

import struct
import time
from collections.abc import Sequence
from typing import Any

from pymavlink import mavutil

from gcs_planner.mission.items import MissionItem


class RawGcs:
    """pymavlink on `url` (udpin:0.0.0.0:PORT for PX4's API link, tcp:127.0.0.1:PORT for ArduCopter)."""

    def __init__(self, url: str, timeout_s: float = 30.0) -> None:
        self.conn = mavutil.mavlink_connection(url, source_system=254, source_component=190)
        hb = self.conn.wait_heartbeat(timeout=timeout_s)
        if hb is None:
            raise TimeoutError(f"no heartbeat on {url} within {timeout_s:g} s")
        self.target = (self.conn.target_system, self.conn.target_component or 1)

    def recv(self, types: Sequence[str], timeout_s: float = 5.0) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.conn.mav.heartbeat_send(
                mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
            )
            m = self.conn.recv_match(type=list(types), blocking=True, timeout=0.5)
            if m is not None:
                return m
        return None

    def upload(self, items: Sequence[MissionItem], mission_type: int = 0) -> str:
        """Send `items` with MISSION_ITEM_INT (answering either request kind); the ACK's result name."""
        sysid, comp = self.target
        self.conn.mav.mission_count_send(sysid, comp, len(items), mission_type)
        while True:
            m = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 10.0)
            if m is None:
                raise TimeoutError("the vehicle stopped answering the upload")
            if m.get_type() == "MISSION_ACK":
                return mavutil.mavlink.enums["MAV_MISSION_RESULT"][m.type].name
            it = items[m.seq]
            self.conn.mav.mission_item_int_send(
                sysid, comp, it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1,
                it.param2, it.param3, it.param4, it.x_int, it.y_int, it.z, mission_type,
            )  # fmt: skip

    def set_param(self, name: str, value: float, int32: bool = False) -> float:
        """PARAM_SET until the vehicle's PARAM_VALUE echoes it; the value it now holds. PX4 sends an
        INT32 parameter's bytes in the float field (bytewise encoding)."""
        kind = mavutil.mavlink.MAV_PARAM_TYPE_INT32 if int32 else mavutil.mavlink.MAV_PARAM_TYPE_REAL32
        sent = struct.unpack("<f", struct.pack("<i", int(value)))[0] if int32 else float(value)
        for _ in range(5):
            self.conn.mav.param_set_send(*self.target, name.encode(), sent, kind)
            m = self.recv(["PARAM_VALUE"], 2.0)
            while m is not None and m.param_id != name:
                m = self.recv(["PARAM_VALUE"], 2.0)
            if m is not None:
                return struct.unpack("<i", struct.pack("<f", m.param_value))[0] if int32 else m.param_value
        raise TimeoutError(f"{name}: no PARAM_VALUE after 5 PARAM_SETs")

    def close(self) -> None:
        self.conn.close()
