"""MAVLink mission protocol (upload / download / clear) per mission_type, vehicle side.

The vehicle drives an upload (it requests each item and retransmits requests on timeout); the GCS
drives a download (we answer whatever is asked, statelessly). Uploads are staged and committed
atomically, so a failed or timed-out upload leaves the previous plan intact, like PX4 and ArduPilot.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
ALL = mavlink.MAV_MISSION_TYPE_ALL
TYPES = (MISSION, FENCE, RALLY)
MAX_ITEMS = {MISSION: 1000, FENCE: 256, RALLY: 32}

#: Frames whose x/y are latitude/longitude (int form: degrees * 1e7).
GLOBAL_FRAMES = frozenset({0, 3, 5, 6, 10, 11})


@dataclass(frozen=True)
class MissionItem:
    """One stored item, in MISSION_ITEM_INT form (x/y are 1e7 degrees in global frames)."""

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

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7


def item_from_msg(msg: mavlink.MAVLink_message) -> MissionItem:
    """Accept MISSION_ITEM_INT or the deprecated float MISSION_ITEM (converted to the int form)."""
    x, y = msg.x, msg.y
    if msg.get_type() == "MISSION_ITEM":
        scale = 1e7 if msg.frame in GLOBAL_FRAMES else 1e4
        x = 0 if not math.isfinite(x) else round(x * scale)
        y = 0 if not math.isfinite(y) else round(y * scale)
    return MissionItem(
        seq=msg.seq,
        frame=msg.frame,
        command=msg.command,
        current=msg.current,
        autocontinue=msg.autocontinue,
        param1=msg.param1,
        param2=msg.param2,
        param3=msg.param3,
        param4=msg.param4,
        x=int(x),
        y=int(y),
        z=msg.z,
        mission_type=getattr(msg, "mission_type", MISSION),
    )


def item_to_msg(
    it: MissionItem, target: tuple[int, int], use_int: bool
) -> mavlink.MAVLink_mission_item_int_message | mavlink.MAVLink_mission_item_message:
    args = (it.param1, it.param2, it.param3, it.param4)
    if use_int:
        return mavlink.MAVLink_mission_item_int_message(
            target[0], target[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
            *args, it.x, it.y, it.z, it.mission_type,
        )  # fmt: skip
    scale = 1e-7 if it.frame in GLOBAL_FRAMES else 1e-4
    return mavlink.MAVLink_mission_item_message(
        target[0], target[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
        *args, it.x * scale, it.y * scale, it.z, it.mission_type,
    )  # fmt: skip


class MissionHooks:
    """Personality-specific policy; the default accepts everything and stores items verbatim."""

    def validate(self, item: MissionItem) -> int | None:
        """Return a MAV_MISSION_RESULT error for a bad item, None if it is acceptable."""
        return None

    def commit(self, mission_type: int, items: list[MissionItem]) -> list[MissionItem]:
        """Transform a completed upload before storing it (ArduPilot rewrites seq 0 as home)."""
        return items

    def empty(self, mission_type: int) -> list[MissionItem]:
        """What the store holds after a clear (ArduPilot keeps home at seq 0)."""
        return []

    def changed(self, mission_type: int) -> None:
        """Called after a commit or clear, e.g. to reset mission execution."""


@dataclass
class MissionTiming:
    """Wall-clock retry policy for item requests during an upload."""

    retry_s: float = 0.4
    retries: int = 10
    ack_linger_s: float = 3.0


@dataclass
class _Upload:
    mission_type: int
    count: int
    partner: tuple[int, int]
    items: list[MissionItem]
    use_int: bool = True
    last_request_t: float = 0.0
    retries_left: int = 0


@dataclass
class _Done:
    mission_type: int
    count: int
    partner: tuple[int, int]
    result: int
    t: float


class MissionProtocol:
    """Handles MISSION_* messages; call handle() for each received message and tick() regularly."""

    HANDLED = frozenset(
        {
            "MISSION_COUNT",
            "MISSION_ITEM",
            "MISSION_ITEM_INT",
            "MISSION_REQUEST_LIST",
            "MISSION_REQUEST",
            "MISSION_REQUEST_INT",
            "MISSION_ACK",
            "MISSION_CLEAR_ALL",
        }
    )

    def __init__(
        self,
        send: Callable[[mavlink.MAVLink_message], None],
        hooks: MissionHooks,
        timing: MissionTiming | None = None,
        reject_upload: int = 0,
        reject_result: int = mavlink.MAV_MISSION_DENIED,
        corrupt_download: bool = False,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.send = send
        self.hooks = hooks
        self.timing = timing or MissionTiming()
        self.store: dict[int, list[MissionItem]] = {t: hooks.empty(t) for t in TYPES}
        self.reject_upload = reject_upload  # >0: reject that many mission uploads, <0: reject all
        self.reject_result = reject_result
        self.corrupt_download = corrupt_download
        self.log = log or (lambda _s: None)
        self.upload: _Upload | None = None
        self._done: _Done | None = None
        self.uploads_completed = 0

    # -- helpers ---------------------------------------------------------------------------------

    def _ack(self, partner: tuple[int, int], result: int, mission_type: int) -> None:
        self.send(mavlink.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type))

    def _request(self, up: _Upload, now: float) -> None:
        seq = len(up.items)
        if up.use_int:
            m = mavlink.MAVLink_mission_request_int_message(*up.partner, seq, up.mission_type)
        else:
            m = mavlink.MAVLink_mission_request_message(*up.partner, seq, up.mission_type)
        self.send(m)
        up.last_request_t = now

    def items(self, mission_type: int) -> list[MissionItem]:
        return self.store[mission_type]

    def clear(self, mission_type: int) -> None:
        for t in TYPES if mission_type == ALL else (mission_type,):
            self.store[t] = self.hooks.empty(t)
            self.hooks.changed(t)

    # -- message dispatch ------------------------------------------------------------------------

    def handle(self, msg: mavlink.MAVLink_message, now: float) -> None:
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.get_type()
        mtype = getattr(msg, "mission_type", MISSION)
        if kind == "MISSION_COUNT":
            self._on_count(msg, partner, mtype, now)
        elif kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
            self._on_item(msg, partner, mtype, now)
        elif kind == "MISSION_REQUEST_LIST":
            if mtype not in TYPES:
                self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED_FRAME, mtype)
                return
            count = len(self.store[mtype])
            self.send(mavlink.MAVLink_mission_count_message(*partner, count, mtype))
        elif kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
            self._on_request(msg, partner, mtype, use_int=kind == "MISSION_REQUEST_INT")
        elif kind == "MISSION_ACK":
            up = self.upload
            if up is not None and up.partner == partner and up.mission_type == mtype:
                self.log(f"upload of type {mtype} cancelled by GCS (ack {msg.type})")
                self.upload = None
        elif kind == "MISSION_CLEAR_ALL":
            if self.upload is not None and mtype in (ALL, self.upload.mission_type):
                self.upload = None
            if mtype != ALL and mtype not in TYPES:
                self._ack(partner, mavlink.MAV_MISSION_ERROR, mtype)
                return
            self.clear(mtype)
            self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mtype)

    def _on_count(
        self, msg: mavlink.MAVLink_message, partner: tuple[int, int], mtype: int, now: float
    ) -> None:
        if mtype not in TYPES:
            self._ack(partner, mavlink.MAV_MISSION_ERROR, mtype)
            return
        up = self.upload
        if up is not None and up.mission_type != mtype and up.partner == partner:
            self._ack(partner, mavlink.MAV_MISSION_DENIED, mtype)  # busy with another type
            return
        if mtype == MISSION and self.reject_upload != 0:
            if self.reject_upload > 0:
                self.reject_upload -= 1
            self.log(f"fault injection: rejecting mission upload with result {self.reject_result}")
            self._ack(partner, self.reject_result, mtype)
            return
        if msg.count > MAX_ITEMS[mtype]:
            self._ack(partner, mavlink.MAV_MISSION_NO_SPACE, mtype)
            return
        if msg.count == 0:
            self.upload = None
            self.clear(mtype)
            self._finish(partner, mtype, 0, now)
            return
        # A repeated COUNT (our first request got lost, or the GCS restarted) restarts the transfer.
        self.upload = _Upload(mtype, msg.count, partner, [], retries_left=self.timing.retries)
        self._done = None
        self._request(self.upload, now)

    def _on_item(
        self, msg: mavlink.MAVLink_message, partner: tuple[int, int], mtype: int, now: float
    ) -> None:
        up = self.upload
        if up is None or up.partner != partner or up.mission_type != mtype:
            d = self._done
            if d and d.partner == partner and d.mission_type == mtype and msg.seq == d.count - 1:
                self._ack(partner, d.result, mtype)  # our final ACK was lost: repeat it
            return
        up.use_int = msg.get_type() == "MISSION_ITEM_INT"
        expected = len(up.items)
        if msg.seq != expected:
            # Spec: ignore out-of-sequence items and (re-)request the one we need.
            self._request(up, now)
            return
        item = item_from_msg(msg)
        err = self.hooks.validate(item)
        if err is not None:
            self.log(f"rejecting item {item.seq} cmd {item.command}: result {err}")
            self.upload = None
            self._ack(partner, err, mtype)
            return
        up.items.append(item)
        up.retries_left = self.timing.retries
        if len(up.items) < up.count:
            self._request(up, now)
            return
        self.store[mtype] = self.hooks.commit(mtype, up.items)
        self.upload = None
        self.uploads_completed += 1
        self.hooks.changed(mtype)
        self._finish(partner, mtype, up.count, now)

    def _finish(self, partner: tuple[int, int], mtype: int, count: int, now: float) -> None:
        self._done = _Done(mtype, count, partner, mavlink.MAV_MISSION_ACCEPTED, now)
        self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mtype)

    def _on_request(
        self, msg: mavlink.MAVLink_message, partner: tuple[int, int], mtype: int, use_int: bool
    ) -> None:
        if mtype not in TYPES:
            self._ack(partner, mavlink.MAV_MISSION_ERROR, mtype)
            return
        items = self.store[mtype]
        if not 0 <= msg.seq < len(items):
            self._ack(partner, mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        it = items[msg.seq]
        if self.corrupt_download and mtype == MISSION and msg.seq == self._corrupt_index(items):
            it = replace(it, x=it.x + 1000)  # +1e-4 deg latitude, about 11 m north
        self.send(item_to_msg(it, partner, use_int))

    @staticmethod
    def _corrupt_index(items: list[MissionItem]) -> int:
        """Last item with a real global position (seq 0 excluded so ArduPilot home stays intact)."""
        for it in reversed(items):
            if it.seq > 0 and it.frame in GLOBAL_FRAMES and (it.x or it.y):
                return it.seq
        return len(items) - 1

    def tick(self, now: float) -> None:
        up = self.upload
        if up is None:
            return
        if now - up.last_request_t < self.timing.retry_s:
            return
        if up.retries_left <= 0:
            self.log(f"upload of type {up.mission_type} timed out at item {len(up.items)}")
            self.upload = None
            self._ack(up.partner, mavlink.MAV_MISSION_OPERATION_CANCELLED, up.mission_type)
            return
        up.retries_left -= 1
        self._request(up, now)
