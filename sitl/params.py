"""The MAVLink parameter protocol over a personality's parameter table.

Each personality carries a curated subset of its autopilot's parameters (names, default values
and wire types as read from the real SITL builds; see `px4.PARAMS`, `ardupilot.PARAMS`).
Integer parameters are encoded the way each autopilot does it, because MAVSDK decodes them per
autopilot: PX4 packs the int bits into the float field (PARAM_ENCODE_BYTEWISE), ArduPilot casts
the value to float (PARAM_ENCODE_C_CAST).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT8 = mavlink.MAV_PARAM_TYPE_INT8
INT16 = mavlink.MAV_PARAM_TYPE_INT16
INT32 = mavlink.MAV_PARAM_TYPE_INT32
UINT32 = mavlink.MAV_PARAM_TYPE_UINT32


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
        defaults: Mapping[str, tuple[float, int]],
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

    def values(self) -> dict[str, float]:
        return {p.name: p.value for p in self.params}

    def _encode(self, p: Param) -> float:
        if p.type == REAL32 or not self.bytewise:
            return p.value
        fmt = "<I" if p.type == UINT32 else "<i"
        return float(struct.unpack("<f", struct.pack(fmt, int(p.value)))[0])

    def _decode(self, value: float, ptype: int) -> float:
        if ptype == REAL32 or not self.bytewise:
            return value
        fmt = "<I" if ptype == UINT32 else "<i"
        return float(struct.unpack(fmt, struct.pack("<f", value))[0])

    def value_msg(self, name: str) -> mavlink.MAVLink_param_value_message:
        return self._value_msg(self.index[name])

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
