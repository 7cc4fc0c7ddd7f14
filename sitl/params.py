"""A small parameter set and the MAVLink parameter protocol.

Integer parameters are encoded the way each autopilot does it, because MAVSDK decodes them per
autopilot: PX4 packs the int bits into the float field (PARAM_ENCODE_BYTEWISE), ArduPilot casts
the value to float (PARAM_ENCODE_C_CAST).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT32 = mavlink.MAV_PARAM_TYPE_INT32

PX4_PARAMS: dict[str, tuple[float, int]] = {
    "MIS_TAKEOFF_ALT": (2.5, REAL32),
    "MPC_XY_CRUISE": (5.0, REAL32),
    "MPC_XY_VEL_MAX": (12.0, REAL32),
    "MPC_ACC_HOR": (3.0, REAL32),
    "MPC_Z_VEL_MAX_UP": (3.0, REAL32),
    "MPC_Z_VEL_MAX_DN": (1.5, REAL32),
    "MPC_LAND_SPEED": (0.7, REAL32),
    "NAV_ACC_RAD": (2.0, REAL32),
    "RTL_RETURN_ALT": (30.0, REAL32),
    "COM_DISARM_LAND": (2.0, REAL32),
    "COM_DISARM_PRFLT": (10.0, REAL32),
    "MAV_SYS_ID": (1, INT32),
    "SYS_AUTOSTART": (4001, INT32),
    "SYS_HITL": (0, INT32),
    "CAL_ACC0_ID": (1, INT32),
    "CAL_GYRO0_ID": (1, INT32),
    "CAL_MAG0_ID": (1, INT32),
}

ARDUPILOT_PARAMS: dict[str, tuple[float, int]] = {
    "WPNAV_SPEED": (1000.0, REAL32),  # cm/s
    "WPNAV_SPEED_UP": (250.0, REAL32),
    "WPNAV_SPEED_DN": (150.0, REAL32),
    "WPNAV_ACCEL": (250.0, REAL32),
    "WPNAV_RADIUS": (200.0, REAL32),
    "LAND_SPEED": (50.0, REAL32),
    "RTL_ALT": (1500.0, REAL32),
    "PILOT_TKOFF_ALT": (0.0, REAL32),
    "DISARM_DELAY": (10.0, REAL32),
    "SYSID_THISMAV": (1.0, REAL32),
    "FRAME_CLASS": (1.0, REAL32),
    "FENCE_ENABLE": (0.0, REAL32),
}


@dataclass
class Param:
    name: str
    value: float
    type: int


class ParamStore:
    """PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET with autopilot-specific int encoding."""

    HANDLED = frozenset({"PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"})

    def __init__(
        self,
        defaults: dict[str, tuple[float, int]],
        bytewise: bool,
        send: Callable[[mavlink.MAVLink_message], None],
    ) -> None:
        self.params = [Param(k, float(v), t) for k, (v, t) in defaults.items()]
        self.index = {p.name: i for i, p in enumerate(self.params)}
        self.bytewise = bytewise
        self.send = send
        self.on_change: Callable[[str, float], None] = lambda _n, _v: None
        self._pending_list: list[int] = []

    def get(self, name: str) -> float:
        return self.params[self.index[name]].value

    def set(self, name: str, value: float) -> None:
        self.params[self.index[name]].value = value
        self.on_change(name, value)

    def _encode(self, p: Param) -> float:
        if p.type == REAL32 or not self.bytewise:
            return p.value
        return struct.unpack("<f", struct.pack("<i", int(p.value)))[0]

    def _decode(self, value: float, ptype: int) -> float:
        if ptype == REAL32 or not self.bytewise:
            return value
        return float(struct.unpack("<i", struct.pack("<f", value))[0])

    def _value_msg(self, i: int) -> mavlink.MAVLink_param_value_message:
        p = self.params[i]
        return mavlink.MAVLink_param_value_message(
            p.name.encode(), self._encode(p), p.type, len(self.params), i
        )

    def handle(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            self._pending_list = list(range(len(self.params)))
        elif kind == "PARAM_REQUEST_READ":
            i = msg.param_index
            if i < 0:
                i = self.index.get(_name(msg.param_id), -1)
            if 0 <= i < len(self.params):
                self.send(self._value_msg(i))
        elif kind == "PARAM_SET":
            i = self.index.get(_name(msg.param_id), -1)
            if i < 0:
                return  # unknown: real autopilots stay silent, the GCS times out
            p = self.params[i]
            v = self._decode(msg.param_value, p.type)
            if math.isfinite(v):
                self.set(p.name, v)
            self.send(self._value_msg(i))

    def tick(self) -> None:
        """Stream a requested list a few params per tick so the link isn't flooded."""
        for _ in range(min(5, len(self._pending_list))):
            self.send(self._value_msg(self._pending_list.pop(0)))


def _name(raw: str | bytes) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode(errors="replace")
    return raw.rstrip("\x00")
