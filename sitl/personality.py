"""What a personality (PX4 in `px4.py`, ArduCopter in `ardupilot.py`) must say about itself.

Every rule a ground station can observe over MAVLink lives in the personality modules, written
the way that autopilot stores and answers: its mode numbers and HEARTBEAT fields, how it stores
each mission item and gives it back, what it accepts or rejects, what it streams unasked and
how it answers rate requests, its readiness timeline after boot, its texts, and how it flies
(speed limits, acceleration, corners, takeoff, RTL and landing). The shared machinery
(`mission_protocol.py`, `autopilot.py`, `telemetry.py`, `flight_model.py`) asks these questions
and never branches on the autopilot's name.

All times are simulated seconds (the vehicle's time_boot_ms), all rates per simulated second.
"""

from __future__ import annotations

import enum
import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .profile import Transition

if TYPE_CHECKING:
    from .autopilot import Autopilot
    from .flight_model import Geo
    from .mission_protocol import MissionItem


class Mode(enum.Enum):
    """Internal flight modes (union of both autopilots; each personality maps a subset)."""

    MANUAL = "MANUAL"
    STABILIZE = "STABILIZE"
    ACRO = "ACRO"
    ALTCTL = "ALTCTL"
    POSCTL = "POSCTL"
    OFFBOARD = "OFFBOARD"
    READY = "READY"
    TAKEOFF = "TAKEOFF"
    HOLD = "HOLD"
    MISSION = "MISSION"
    RTL = "RTL"
    LAND = "LAND"
    GUIDED = "GUIDED"
    BRAKE = "BRAKE"
    POSHOLD = "POSHOLD"
    CIRCLE = "CIRCLE"
    SMART_RTL = "SMART_RTL"


NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_UNLIM = mavlink.MAV_CMD_NAV_LOITER_UNLIM
NAV_LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
NAV_RTL = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
NAV_LAND = mavlink.MAV_CMD_NAV_LAND
NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
DO_JUMP = mavlink.MAV_CMD_DO_JUMP
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
NAV_COMMANDS = frozenset({NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RTL, NAV_LAND, NAV_TAKEOFF})
#: Nav commands with a position in x/y/z (RTL ignores its x/y/z).
POSITIONAL = frozenset({NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF})
FENCE_VERTEX_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
FENCE_VERTEX_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
FENCE_CIRCLE_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
FENCE_CIRCLE_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
FENCE_VERTICES = frozenset({FENCE_VERTEX_INCLUSION, FENCE_VERTEX_EXCLUSION})
FENCE_CIRCLES = frozenset({FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION})
RALLY_POINT = mavlink.MAV_CMD_NAV_RALLY_POINT

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY


@dataclass(frozen=True)
class Rejection:
    """A MAV_MISSION_RESULT for an upload, with the STATUSTEXTs the autopilot sends with it and a
    line for the simulator's own log (e.g. where the real autopilot would hang or abort)."""

    result: int
    texts: tuple[str, ...] = ()
    log: str = ""


@dataclass(frozen=True)
class Stream:
    """A message the autopilot sends periodically: its default rate (Hz, sim time; 0 = off by
    default) and whether the ground station tool needs it at full rate (others may be capped)."""

    hz: float
    used: bool = True


@dataclass(frozen=True)
class Step:
    """One event of the readiness timeline after boot: at `t` s, these texts, and these fields."""

    t: float
    texts: tuple[str, ...] = ()
    set: Mapping[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class Flight:
    """How a personality flies, from its parameters (SI units), for the autopilot's planner."""

    cruise: float  # horizontal speed of a mission without DO_CHANGE_SPEED
    speed_cap: float  # the highest horizontal speed it really flies
    accel: float
    jerk: float
    stop: Transition  # ramp rule from / to rest
    corner: Transition  # ramp rule through a fly-through waypoint
    climb: float
    descent: float
    accel_z: float
    jerk_z: float
    acceptance_m: float  # default waypoint acceptance radius
    stop_dwell_s: float  # at rest at a stop waypoint before the hold starts
    short_leg_floor: float = 0.0  # a leg takes at least this x its stop-to-stop time
    #: velocity-loop lag (k, tau s, blend, v_ref), see FlightModel
    lag: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 0.0)

    def ramp(self, v0: float, v1: float, peak: float) -> float:
        """Ramp duration: the stop rule when one end is at rest, else the corner rule."""
        return self.stop(v0, v1, peak) if min(v0, v1) <= 1e-6 else self.corner(v0, v1, peak)


class Personality:
    """The interface; `px4.Px4` and `ardupilot.ArduCopter` implement it."""

    name = "generic"
    mav_autopilot = mavlink.MAV_AUTOPILOT_GENERIC
    boot_mode = Mode.HOLD
    home_in_mission = False  # ArduPilot keeps home at mission seq 0
    params: ClassVar[Mapping[str, tuple[float, int]]] = {}
    param_bytewise = False
    flight_sw_version = 0
    capabilities = 0
    #: Streams and their default rates; the key is the message id.
    streams: ClassVar[Mapping[int, Stream]] = {}
    #: Time (s) until the position estimate is good (the end of the readiness timeline).
    ready_s = 0.0

    # -- modes and heartbeat ---------------------------------------------------------------------

    def custom_mode(self, mode: Mode) -> int:
        raise NotImplementedError

    def mode_from_custom(self, custom_mode: int) -> Mode | None:
        raise NotImplementedError

    def mode_from_params(self, p2: float, p3: float) -> Mode | None:
        raise NotImplementedError

    def supports(self, mode: Mode) -> bool:
        return self.mode_from_custom(self.custom_mode(mode)) == mode if self._known(mode) else False

    def _known(self, mode: Mode) -> bool:
        try:
            self.custom_mode(mode)
        except KeyError:
            return False
        return True

    def mode_name(self, mode: Mode) -> str:
        return mode.value

    def base_mode(self, mode: Mode, armed: bool) -> int:
        raise NotImplementedError

    def system_status(self, ap: Autopilot) -> int:
        raise NotImplementedError

    # -- mission storage -------------------------------------------------------------------------

    def max_items(self, mission_type: int) -> int:
        raise NotImplementedError

    def check_count(self, status: Mapping[str, object], mission_type: int, count: int) -> Rejection | None:
        """Refuse an upload at MISSION_COUNT (too many items, store not ready)."""
        if count > self.max_items(mission_type):
            return Rejection(mavlink.MAV_MISSION_NO_SPACE)
        return None

    def check_item(self, item: MissionItem) -> Rejection | None:
        """Refuse an upload at this item (before it is stored)."""
        return None

    def out_of_sequence_ack(self) -> int | None:
        """The MISSION_ACK result for an upload item other than the one requested, the upload
        going on (None: the item is ignored and the request sent again at once)."""
        return None

    def check_upload(self, mission_type: int, items: list[MissionItem]) -> Rejection | None:
        """Refuse a completed upload as a whole (fence layout, storage size)."""
        return None

    def store(self, item: MissionItem) -> MissionItem:
        """What the autopilot keeps of an item (fields it drops or rewrites at storage)."""
        return item

    def answer(self, item: MissionItem, use_int: bool, current_seq: int) -> MissionItem:
        """How a stored item goes back to a download (MISSION_ITEM_INT or MISSION_ITEM)."""
        return item

    def committed_texts(self, mission_type: int) -> tuple[str, ...]:
        return ()

    def request_int(self, int_mode: bool) -> bool:
        """Whether the next item request is MISSION_REQUEST_INT (else MISSION_REQUEST)."""
        return True

    def nack_switches_int(self) -> bool:
        """Whether a MISSION_ACK UNSUPPORTED from the ground station during an upload means "ask
        in the other form" (the request is re-sent as the other message) rather than "cancel"."""
        return False

    def item_texts(self, msg_type: str, mission_type: int) -> tuple[str, ...]:
        """Texts on receiving an item of this message type (e.g. a deprecation warning)."""
        return ()

    def request_texts(self, msg_type: str) -> tuple[str, ...]:
        """Texts on a download request of this message type."""
        return ()

    def texts_before_ack(self, mission_type: int) -> bool:
        return False

    @staticmethod
    def e7_degrees(deg: float) -> int:
        """A float MISSION_ITEM coordinate as this autopilot stores it (1e7 degrees)."""
        return round(deg * 1e7)

    @staticmethod
    def float_degrees(e7: int) -> float:
        """A 1e7-degree coordinate as this autopilot puts it into a float MISSION_ITEM."""
        return e7 * 1e-7

    def clear_result(self, mission_type: int) -> int:
        return mavlink.MAV_MISSION_ACCEPTED

    def home_item(self, home: Geo) -> MissionItem:
        raise NotImplementedError

    partial_write = False  # MISSION_WRITE_PARTIAL_LIST supported

    # -- telemetry -------------------------------------------------------------------------------

    interval_failed: frozenset[int] = frozenset()  # SET_MESSAGE_INTERVAL answered FAILED
    interval_denied: frozenset[int] = frozenset()  # ... answered DENIED
    interval_unknown_result = mavlink.MAV_RESULT_UNSUPPORTED
    #: REQUEST_DATA_STREAM groups -> message names (empty: the request is ignored).
    data_streams: ClassVar[Mapping[int, tuple[str, ...]]] = {}
    heartbeat_interval_fixed = True
    ack_set_mode_message = False  # answers a SET_MODE message with COMMAND_ACK 11
    #: Messages published at once when they change (besides their stream rate).
    publish_on_change: frozenset[str] = frozenset({"HOME_POSITION"})

    @staticmethod
    def statustext_chunks(msg: str) -> Iterable[tuple[int, int, bytes]]:
        """(id, chunk_seq, text) of the STATUSTEXT messages that carry `msg`."""
        return [(0, 0, msg.encode()[:50])]

    # -- flight ----------------------------------------------------------------------------------

    def flight(self, p: Mapping[str, float]) -> Flight:
        raise NotImplementedError

    def corner_speed(
        self, f: Flight, turn_deg: float, len_in: float, len_out: float, v: float, accept_m: float
    ) -> float:
        raise NotImplementedError


def turn_angle_deg(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float] | None) -> float:
    """Heading change at b on the way a -> b -> c (0 straight on, 180 back); 180 without c."""
    if c is None:
        return 180.0
    ux, uy = b[0] - a[0], b[1] - a[1]
    wx, wy = c[0] - b[0], c[1] - b[1]
    nu, nw = math.hypot(ux, uy), math.hypot(wx, wy)
    if nu < 1e-6 or nw < 1e-6:
        return 0.0
    cos = max(-1.0, min(1.0, (ux * wx + uy * wy) / (nu * nw)))
    return math.degrees(math.acos(cos))


def interp(table: tuple[tuple[float, float], ...], x: float) -> float:
    for (x0, y0), (x1, y1) in itertools.pairwise(table):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 > x0 else y1
    return table[-1][1]


def make_personality(name: str) -> Personality:
    if name == "px4":
        from .px4 import Px4

        return Px4()
    if name == "ardupilot":
        from .ardupilot import ArduCopter

        return ArduCopter()
    raise ValueError(f"unknown autopilot personality {name!r} (px4 | ardupilot)")
