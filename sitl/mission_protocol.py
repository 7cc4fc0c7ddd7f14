"""MAVLink mission protocol (upload / download / clear) per mission_type, vehicle side.

The vehicle drives an upload (it requests each item and re-requests on timeout); the GCS drives
a download (answered statelessly). Uploads are staged and committed as a whole, so a refused,
failed or timed-out upload leaves the previous plan in place, as on both real autopilots.

What is accepted, how an item is stored and how it is given back are the personality's rules
(`Personality.check_count / check_item / check_upload / store / answer`); this module is only
the transfer machinery. Retry timing is wall-clock (it is a property of the link, not of the
simulated vehicle).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

if TYPE_CHECKING:
    from .flight_model import Geo
    from .personality import Personality, Rejection

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
ALL = mavlink.MAV_MISSION_TYPE_ALL
TYPES = (MISSION, FENCE, RALLY)

#: Frames whose x/y are latitude/longitude (int form: degrees * 1e7).
GLOBAL_FRAMES = frozenset({0, 3, 5, 6, 10, 11})
#: Commands whose x/y are not a position even in a global frame (MAVLink spec; both autopilots).
RAW_XY_COMMANDS = frozenset({203, 202, 1000})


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

    @property
    def has_latlon(self) -> bool:
        return self.frame in GLOBAL_FRAMES and self.command not in RAW_XY_COMMANDS


def _f32(v: float) -> float:
    """Round to float32 as the wire does (NaN stays NaN)."""
    import struct

    return struct.unpack("<f", struct.pack("<f", v))[0] if math.isfinite(v) else v


def item_from_msg(msg: mavlink.MAVLink_message, e7: Callable[[float], int] | None = None) -> MissionItem:
    """Accept MISSION_ITEM_INT or the deprecated float MISSION_ITEM (converted to the int form
    the way the autopilot does it: `e7`, default rounding)."""
    x, y = msg.x, msg.y
    if msg.get_type() == "MISSION_ITEM":
        geo = msg.frame in GLOBAL_FRAMES and msg.command not in RAW_XY_COMMANDS
        conv = (e7 or (lambda v: round(v * 1e7))) if geo else (lambda v: round(v))
        x = 0 if not math.isfinite(x) else conv(x)
        y = 0 if not math.isfinite(y) else conv(y)
    return MissionItem(
        seq=msg.seq, frame=msg.frame, command=msg.command, current=msg.current,
        autocontinue=msg.autocontinue, param1=msg.param1, param2=msg.param2, param3=msg.param3,
        param4=msg.param4, x=int(x), y=int(y), z=msg.z, mission_type=getattr(msg, "mission_type", MISSION),
    )  # fmt: skip


def item_to_msg(
    it: MissionItem, target: tuple[int, int], use_int: bool, degrees: Callable[[int], float] | None = None
) -> mavlink.MAVLink_mission_item_int_message | mavlink.MAVLink_mission_item_message:
    """The item in MISSION_ITEM_INT or MISSION_ITEM form; `degrees` converts 1e7 degrees to
    the float the autopilot computes (ArduPilot does it in single precision)."""
    args = (it.param1, it.param2, it.param3, it.param4)
    if use_int:
        return mavlink.MAVLink_mission_item_int_message(
            target[0], target[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
            *args, it.x, it.y, it.z, it.mission_type,
        )  # fmt: skip
    conv = degrees or (lambda v: v * 1e-7)
    x, y = (conv(it.x), conv(it.y)) if it.has_latlon else (float(it.x), float(it.y))
    return mavlink.MAVLink_mission_item_message(
        target[0], target[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
        *args, x, y, it.z, it.mission_type,
    )  # fmt: skip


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
    first: int = 0  # partial write: items first..first+count-1 replace the stored ones
    last_request_t: float = 0.0
    retries_left: int = 0


@dataclass
class _Done:
    mission_type: int
    last_seq: int
    partner: tuple[int, int]
    result: int
    t: float


class MissionProtocol:
    """Handles MISSION_* messages; call handle() for each received message and tick() regularly."""

    HANDLED = frozenset(
        {
            "MISSION_COUNT", "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_REQUEST_LIST",
            "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_CLEAR_ALL",
            "MISSION_WRITE_PARTIAL_LIST",
        }
    )  # fmt: skip

    def __init__(
        self,
        send: Callable[[mavlink.MAVLink_message], None],
        personality: Personality,
        timing: MissionTiming | None = None,
        reject_upload: int = 0,
        reject_result: int = mavlink.MAV_MISSION_DENIED,
        corrupt_download: bool = False,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.send = send
        self.p = personality
        self.timing = timing or MissionTiming()
        self.store: dict[int, list[MissionItem]] = {t: [] for t in TYPES}
        self.reject_upload = reject_upload  # >0: reject that many mission uploads, <0: reject all
        self.reject_result = reject_result
        self.corrupt_download = corrupt_download
        self.log = log or (lambda _s: None)
        self.upload: _Upload | None = None
        self._done: _Done | None = None
        self.uploads_completed = 0
        self.int_mode = False  # PX4 answers in the form of the last item it received
        # Wired by the vehicle: the autopilot's home (None until it has one), its current item,
        # its STATUSTEXT, its status flags, and who wants to know about a change.
        self.home: Callable[[], Geo | None] = lambda: None
        self.current_seq: Callable[[], int] = lambda: 0
        self.say: Callable[[int, str], None] = lambda _sev, _msg: None
        self.status: Callable[[], dict[str, object]] = dict
        self.changed: Callable[[int], None] = lambda _t: None
        self._home_pending = personality.home_in_mission  # the boot store gets home once it exists

    # -- the stores ------------------------------------------------------------------------------

    def items(self, mission_type: int) -> list[MissionItem]:
        return self.store[mission_type]

    def clear(self, mission_type: int) -> None:
        for t in TYPES if mission_type == ALL else (mission_type,):
            self.store[t] = []
            self.changed(t)
        if mission_type in (ALL, MISSION):
            self._home_pending = False

    def home_changed(self) -> None:
        """ArduPilot keeps home in seq 0: refresh it (and create it at boot, once home exists)."""
        if not self.p.home_in_mission:
            return
        home = self.home()
        if home is None:
            return
        m = self.store[MISSION]
        if m:
            m[0] = self.p.home_item(home)
        elif self._home_pending:
            self.store[MISSION] = [self.p.home_item(home)]
            self._home_pending = False

    # -- helpers ---------------------------------------------------------------------------------

    def _ack(self, partner: tuple[int, int], result: int, mission_type: int) -> None:
        self.send(mavlink.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type))

    def _refuse(self, partner: tuple[int, int], r: Rejection, mission_type: int) -> None:
        if r.log:
            self.log(r.log)
        self._ack(partner, r.result, mission_type)
        for text in r.texts:
            self.say(self._severity(r.result), text)

    @staticmethod
    def _severity(result: int) -> int:
        return (
            mavlink.MAV_SEVERITY_WARNING
            if result != mavlink.MAV_MISSION_ACCEPTED
            else mavlink.MAV_SEVERITY_INFO
        )

    def _request(self, up: _Upload, now: float) -> None:
        seq = up.first + len(up.items)
        if self.p.request_int(self.int_mode):
            m = mavlink.MAVLink_mission_request_int_message(*up.partner, seq, up.mission_type)
        else:
            m = mavlink.MAVLink_mission_request_message(*up.partner, seq, up.mission_type)
        self.send(m)
        up.last_request_t = now

    # -- message dispatch ------------------------------------------------------------------------

    def handle(self, msg: mavlink.MAVLink_message, now: float) -> None:
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.get_type()
        mtype = getattr(msg, "mission_type", MISSION)
        if kind == "MISSION_COUNT":
            self._on_count(msg.count, 0, partner, mtype, now)
        elif kind == "MISSION_WRITE_PARTIAL_LIST":
            if self.p.partial_write and 0 <= msg.start_index <= msg.end_index < len(self.store[mtype]):
                self._on_count(msg.end_index - msg.start_index + 1, msg.start_index, partner, mtype, now)
        elif kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
            self._on_item(msg, partner, mtype, now)
        elif kind == "MISSION_REQUEST_LIST":
            if mtype not in TYPES:
                self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
                return
            self.send(mavlink.MAVLink_mission_count_message(*partner, len(self.store[mtype]), mtype))
        elif kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
            self._on_request(msg, partner, mtype, use_int=kind == "MISSION_REQUEST_INT")
        elif kind == "MISSION_ACK":
            up = self.upload
            if up is not None and up.partner == partner and up.mission_type == mtype:
                if msg.type == mavlink.MAV_MISSION_UNSUPPORTED and self.p.nack_switches_int():
                    self.int_mode = not self.int_mode
                    self._request(up, now)
                    return
                self.log(f"upload of type {mtype} cancelled by GCS (ack {msg.type})")
                self.upload = None
        elif kind == "MISSION_CLEAR_ALL":
            result = self.p.clear_result(mtype)
            if result == mavlink.MAV_MISSION_ACCEPTED:
                if self.upload is not None and mtype in (ALL, self.upload.mission_type):
                    self.upload = None
                self.clear(mtype)
            self._ack(partner, result, mtype)

    def _on_count(self, count: int, first: int, partner: tuple[int, int], mtype: int, now: float) -> None:
        if mtype not in TYPES:
            self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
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
        refusal = self.p.check_count(self.status(), mtype, count)
        if refusal is not None:
            self.upload = None
            self._refuse(partner, refusal, mtype)
            return
        if count == 0:
            self.upload = None
            self.clear(mtype)
            self._finish(partner, mtype, -1, now)
            self._say_committed(mtype)
            return
        # A repeated COUNT (our first request got lost, or the GCS restarted) restarts the transfer.
        self.upload = _Upload(mtype, count, partner, [], first, retries_left=self.timing.retries)
        self._done = None
        self._request(self.upload, now)

    def _on_item(
        self, msg: mavlink.MAVLink_message, partner: tuple[int, int], mtype: int, now: float
    ) -> None:
        up = self.upload
        if up is None or up.partner != partner or up.mission_type != mtype:
            d = self._done
            if d and d.partner == partner and d.mission_type == mtype and msg.seq == d.last_seq:
                self._ack(partner, d.result, mtype)  # our final ACK was lost: repeat it
            return
        self.int_mode = msg.get_type() == "MISSION_ITEM_INT"
        expected = up.first + len(up.items)
        if msg.seq != expected:
            result = self.p.out_of_sequence_ack()
            if result is None:
                self._request(up, now)  # ignore it and ask again for the one we need
            else:
                self._ack(partner, result, mtype)  # the upload goes on: tick() asks again
            return
        for text in self.p.item_texts(msg.get_type(), mtype):
            self.say(mavlink.MAV_SEVERITY_WARNING, text)
        item = item_from_msg(msg, self.p.e7_degrees)
        refusal = self.p.check_item(item)
        if refusal is not None:
            self.log(f"rejecting item {item.seq} cmd {item.command}: result {refusal.result}")
            self.upload = None
            self._refuse(partner, refusal, mtype)
            return
        up.items.append(item)
        up.retries_left = self.timing.retries
        if len(up.items) < up.count:
            self._request(up, now)
            return
        self.upload = None
        items = up.items
        if up.first > 0:
            items = [*self.store[mtype][: up.first], *items, *self.store[mtype][up.first + up.count :]]
        refusal = self._commit(mtype, items)
        if refusal is not None:
            self._refuse(partner, refusal, mtype)
            return
        if self.p.texts_before_ack(mtype):
            self._say_committed(mtype)
            self._finish(partner, mtype, msg.seq, now)
        else:
            self._finish(partner, mtype, msg.seq, now)
            self._say_committed(mtype)

    def _commit(self, mtype: int, items: list[MissionItem]) -> Rejection | None:
        refusal = self.p.check_upload(mtype, items)
        if refusal is not None:
            return refusal
        stored = [self.p.store(it) for it in items]
        home = self.home()
        if mtype == MISSION and self.p.home_in_mission and home is not None and stored:
            stored[0] = self.p.home_item(home)
        self.store[mtype] = stored
        if mtype == MISSION:
            self._home_pending = False
        self.uploads_completed += 1
        self.changed(mtype)
        return None

    def _say_committed(self, mtype: int) -> None:
        for text in self.p.committed_texts(mtype):
            self.say(mavlink.MAV_SEVERITY_INFO if mtype == MISSION else mavlink.MAV_SEVERITY_DEBUG, text)

    def upload_now(self, mtype: int, items: list[MissionItem]) -> int:
        """An upload without the wire (for `headless`): the same checks, storage and texts."""
        refusal = self.p.check_count(self.status(), mtype, len(items))
        for it in items:
            refusal = refusal or self.p.check_item(it)
        refusal = refusal or self._commit(mtype, items)
        if refusal is not None:
            for text in refusal.texts:
                self.say(self._severity(refusal.result), text)
            return refusal.result
        self._say_committed(mtype)
        return mavlink.MAV_MISSION_ACCEPTED

    def _finish(self, partner: tuple[int, int], mtype: int, last_seq: int, now: float) -> None:
        self._done = _Done(mtype, last_seq, partner, mavlink.MAV_MISSION_ACCEPTED, now)
        self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mtype)

    def _on_request(
        self, msg: mavlink.MAVLink_message, partner: tuple[int, int], mtype: int, use_int: bool
    ) -> None:
        if mtype not in TYPES:
            self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
            return
        items = self.store[mtype]
        if not 0 <= msg.seq < len(items):
            self._ack(partner, mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        for text in self.p.request_texts(msg.get_type()):
            self.say(mavlink.MAV_SEVERITY_WARNING, text)
        it = self.p.answer(items[msg.seq], use_int, self.current_seq() if mtype == MISSION else -1)
        if self.corrupt_download and mtype == MISSION and msg.seq == self._corrupt_index(items):
            it = replace(it, x=it.x + 1000)  # +1e-4 deg latitude, about 11 m north
        self.send(item_to_msg(it, partner, use_int, self.p.float_degrees))

    @staticmethod
    def _corrupt_index(items: list[MissionItem]) -> int:
        """Last item with a real global position (seq 0 excluded so ArduPilot home stays intact)."""
        for it in reversed(items):
            if it.seq > 0 and it.has_latlon and (it.x or it.y):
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
