"""How each autopilot stores a mission item: what a download gives back for what was sent.

Read-back verification compares a download with `stored(sent)` field by field, exactly (float32,
NaN equal to NaN, lat/lon as int32 degE7), so the rewrites an autopilot makes are allowed only
where this table says so, and nothing else passes. `lossy` lists the rewrites that would change
what the vehicle does (a hold cut to whole seconds); they are refused before anything is sent.

Derived from the real SITLs (ArduCopter 4.7.0-dev, PX4 main 2025-07 SIH) by uploading every item
the tool writes, with other values too, and downloading it again with MAVSDK and with raw
pymavlink (the two agree: the rewrites are the vehicles'). What every dialect shares:
- `current` is not compared: each vehicle marks its own current item (PX4 the item it will fly
  next, ArduCopter none).
- INT and non-INT frames are the same frame (3 = 6 GLOBAL_RELATIVE_ALT, 0 = 5 GLOBAL): PX4 keeps
  the INT one, ArduCopter the other.
- Non-positional commands (DO_*, RTL) are sent in frame 2 (MISSION); ArduCopter stores every one
  as frame 0.
- Order, command, positions (degE7), altitudes, hold times, the speed value, fence vertices and
  inclusion/exclusion are compared exactly on both: no rule below touches them (but the hold,
  which ArduCopter keeps in whole seconds).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from gcs_planner.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_DO_DIGICAM_CONTROL,
    CMD_DO_MOUNT_CONTROL,
    CMD_NAV_LAND,
    CMD_NAV_LOITER_UNLIM,
    CMD_NAV_RALLY_POINT,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_MISSION,
    MISSION_TYPE_RALLY,
    Dialect,
    MissionItem,
    f32,
)

# Commands whose x/y/z is a position (their frame is a global frame).
POSITIONAL = frozenset({CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LAND, CMD_NAV_TAKEOFF})
COMPARED = (
    "seq",
    "frame",
    "command",
    "autocontinue",
    "mission_type",
    "param1",
    "param2",
    "param3",
    "param4",
    "x",
    "y",
    "z",
)  # fmt: skip  (`current` is the vehicle's own)


@dataclass(frozen=True)
class Storage:
    """What one autopilot does to one kind of item's fields; fields not named are kept exactly."""

    zeroed: frozenset[str] = frozenset()  # stored as 0 whatever was sent
    nan_zeroed: frozenset[str] = frozenset()  # NaN stored as 0, other values kept
    constant: tuple[tuple[str, float], ...] = ()  # stored as this value whatever was sent
    whole_seconds: frozenset[str] = frozenset()  # cut to whole seconds (towards zero)
    wrapped_360: frozenset[str] = frozenset()  # an angle stored in [0, 360)
    why: str = ""


def _s(*zeroed: str, **kw: object) -> Storage:
    return Storage(zeroed=frozenset(zeroed), **kw)  # type: ignore[arg-type]


KEPT = Storage()

# (dialect, command) -> Storage; commands not listed are kept exactly.
COMMANDS: Mapping[tuple[Dialect, int], Storage] = {
    ("px4", CMD_NAV_WAYPOINT): _s("param3", wrapped_360=frozenset({"param4"}), why="p3 (pass radius) unused"),
    ("px4", CMD_NAV_TAKEOFF): _s("param1", "param2", "param3", why="p1-p3 unused by a multicopter"),
    ("px4", CMD_NAV_LAND): _s("param1", "param3", nan_zeroed=frozenset({"param2"})),
    ("px4", CMD_NAV_LOITER_UNLIM): _s("param1", "param2"),
    ("px4", 5001): _s("param2"),
    ("px4", 5002): _s("param2"),
    ("px4", 5003): _s("param2"),
    ("px4", 5004): _s("param2"),
    ("px4", CMD_NAV_RALLY_POINT): _s(nan_zeroed=frozenset({"param1"})),
    ("ardupilot", CMD_NAV_WAYPOINT): _s(
        "param2",
        "param3",
        "param4",
        whole_seconds=frozenset({"param1"}),
        why="acceptance radius: WPNAV_RADIUS rules; yaw: WP_YAW_BEHAVIOR rules",
    ),
    ("ardupilot", CMD_NAV_TAKEOFF): _s("param2", "param3", "param4"),
    ("ardupilot", CMD_NAV_LAND): _s("param2", "param3", constant=(("param4", 1.0),)),
    ("ardupilot", CMD_NAV_LOITER_UNLIM): _s("param1", "param2", "param4"),
    ("ardupilot", CMD_NAV_RETURN_TO_LAUNCH): _s("param1", "param2", "param3", "param4", "x", "y", "z"),
    ("ardupilot", CMD_DO_CHANGE_SPEED): _s("param4", "x", "y", "z"),
    ("ardupilot", CMD_DO_MOUNT_CONTROL): _s(constant=(("z", 2.0),), why="z: mount mode MAVLink targeting"),
    ("ardupilot", CMD_DO_DIGICAM_CONTROL): _s("z"),
    ("ardupilot", 5001): _s("param2", "z"),
    ("ardupilot", 5002): _s("param2", "z"),
    ("ardupilot", 5003): _s("param2", "z"),
    ("ardupilot", 5004): _s("param2", "z"),
    ("ardupilot", CMD_NAV_RALLY_POINT): _s(nan_zeroed=frozenset({"param1"})),
}

# (dialect, kind) -> {frame sent: frame stored}; kind: positional, other (DO_*, RTL), fence, rally
FRAMES: Mapping[tuple[Dialect, str], Mapping[int, int]] = {
    ("px4", "positional"): {3: 6, 0: 5},
    ("px4", "other"): {},
    ("px4", "fence"): {0: 5, 3: 6},
    ("px4", "rally"): {3: 6, 0: 5},
    ("ardupilot", "positional"): {6: 3, 5: 0},
    ("ardupilot", "other"): {2: 0, 3: 0, 6: 0, 5: 0},
    ("ardupilot", "fence"): {3: 0, 5: 0, 6: 0},
    ("ardupilot", "rally"): {6: 3, 5: 0},
}

# (dialect, mission type) -> the autocontinue the vehicle stores (None: as sent)
AUTOCONTINUE: Mapping[tuple[Dialect, int], int | None] = {
    ("px4", MISSION_TYPE_MISSION): None,
    ("px4", MISSION_TYPE_FENCE): 0,
    ("px4", MISSION_TYPE_RALLY): None,
    ("ardupilot", MISSION_TYPE_MISSION): 1,
    ("ardupilot", MISSION_TYPE_FENCE): 0,
    ("ardupilot", MISSION_TYPE_RALLY): 0,
}


Wire = dict[str, float | int]  # the compared fields as MISSION_ITEM_INT carries them (x, y: int32)


def wire(item: MissionItem) -> Wire:
    """The compared fields of one of our items, as the vehicle receives them."""
    return {
        "seq": item.seq, "frame": item.frame, "command": item.command, "autocontinue": item.autocontinue,
        "mission_type": item.mission_type, "param1": item.param1, "param2": item.param2,
        "param3": item.param3, "param4": item.param4, "x": item.x_int, "y": item.y_int, "z": item.z,
    }  # fmt: skip


def as_wire(raw: object) -> Wire:
    """The compared fields of a downloaded item (a MAVSDK MissionRaw item, a pymavlink message or a
    dict with the MISSION_ITEM_INT field names)."""
    out: Wire = {}
    for name in COMPARED:
        value = raw[name] if isinstance(raw, Mapping) else getattr(raw, name)
        out[name] = float(value) if name in FLOAT_FIELDS else int(value)
    return out


def _kind(w: Wire) -> str:
    if w["mission_type"] == MISSION_TYPE_FENCE:
        return "fence"
    if w["mission_type"] == MISSION_TYPE_RALLY:
        return "rally"
    return "positional" if w["command"] in POSITIONAL else "other"


def is_home_slot(w: Wire, dialect: Dialect) -> bool:
    """ArduCopter's seq 0 of the mission: the vehicle's own home, whatever was sent there."""
    return dialect == "ardupilot" and w["mission_type"] == MISSION_TYPE_MISSION and w["seq"] == 0


def stored(sent: Wire, dialect: Dialect) -> Wire:
    """What `dialect` gives back in a download for an item sent as `sent` (module docstring)."""
    out = dict(sent)
    if is_home_slot(sent, dialect):
        return out
    rule = COMMANDS.get((dialect, int(sent["command"])), KEPT)
    out["frame"] = FRAMES[(dialect, _kind(sent))].get(int(sent["frame"]), int(sent["frame"]))
    auto = AUTOCONTINUE[(dialect, int(sent["mission_type"]))]
    if auto is not None:
        out["autocontinue"] = auto
    for name in rule.zeroed:
        out[name] = 0
    for name in rule.nan_zeroed:
        if math.isnan(float(sent[name])):
            out[name] = 0.0
    for name, value in rule.constant:
        out[name] = value
    for name in rule.whole_seconds:
        value = float(sent[name])
        if math.isfinite(value):
            out[name] = float(math.trunc(value))
    for name in rule.wrapped_360:
        value = float(sent[name])
        if math.isfinite(value):
            out[name] = float(f32(value % 360.0))
    return out


def lossy(item: MissionItem, dialect: Dialect) -> list[str]:
    """Rewrites of `stored` that would change what the vehicle does (empty: none)."""
    w = wire(item)
    if is_home_slot(w, dialect):
        return []
    rule = COMMANDS.get((dialect, item.command), KEPT)
    out = []
    for name in rule.whole_seconds:
        value = float(w[name])
        if math.isfinite(value) and value != math.trunc(value):
            out.append(f"{name} {value:g} s would be stored as {math.trunc(value)} s (whole seconds)")
    return out


FLOAT_FIELDS = frozenset({"param1", "param2", "param3", "param4", "z"})  # float32 on the wire


def same_value(name: str, a: float | int, b: float | int) -> bool:
    """Equal as MISSION_ITEM_INT carries field `name`: float32 with NaN equal to NaN, else int."""
    if name in FLOAT_FIELDS:
        fa, fb = float(f32(float(a))), float(f32(float(b)))
        return (math.isnan(fa) and math.isnan(fb)) or fa == fb
    return int(a) == int(b)


def differences(kind: str, sent: Sequence[MissionItem], got: Sequence[object], dialect: Dialect) -> list[str]:
    """One line per field where the vehicle holds something other than what it stores for `sent`."""
    out: list[str] = []
    if len(got) != len(sent):
        out.append(f"{kind}: sent {len(sent)} items, vehicle holds {len(got)}")
    for item, raw in zip(sent, got, strict=False):
        w = wire(item)
        want, have = stored(w, dialect), as_wire(raw)
        names = ("seq", "frame", "command", "mission_type") if is_home_slot(w, dialect) else COMPARED
        for name in names:
            if not same_value(name, want[name], have[name]):
                label = {"x": "x (latitude degE7)", "y": "y (longitude degE7)"}.get(name, name)
                sent_note = "" if same_value(name, want[name], w[name]) else f" (sent {w[name]!r})"
                out.append(
                    f"{kind} item {item.seq}: {label} expected {want[name]!r}{sent_note}, "
                    f"vehicle has {have[name]!r}"
                )
    return out


def markdown_table() -> str:
    """The storage rules as the README's *Mission files* table (a test keeps the two equal)."""
    names = {16: "NAV_WAYPOINT", 17: "NAV_LOITER_UNLIM", 20: "NAV_RETURN_TO_LAUNCH", 21: "NAV_LAND",
             22: "NAV_TAKEOFF", 178: "DO_CHANGE_SPEED", 203: "DO_DIGICAM_CONTROL", 205: "DO_MOUNT_CONTROL",
             5001: "FENCE_POLYGON_VERTEX_INCLUSION", 5002: "FENCE_POLYGON_VERTEX_EXCLUSION",
             5003: "FENCE_CIRCLE_INCLUSION", 5004: "FENCE_CIRCLE_EXCLUSION",
             1000: "DO_GIMBAL_MANAGER_PITCHYAW", 2000: "IMAGE_START_CAPTURE",
             5100: "NAV_RALLY_POINT"}  # fmt: skip

    def cell(rule: Storage) -> str:
        parts = []
        if rule.zeroed:
            parts.append(", ".join(sorted(rule.zeroed)) + " → 0")
        if rule.nan_zeroed:
            parts.append(", ".join(sorted(rule.nan_zeroed)) + " NaN → 0")
        parts += [f"{n} → {v:g}" for n, v in rule.constant]
        if rule.whole_seconds:
            parts.append(", ".join(sorted(rule.whole_seconds)) + " → whole seconds")
        if rule.wrapped_360:
            parts.append(", ".join(sorted(rule.wrapped_360)) + " → [0, 360)")
        return "; ".join(parts) or "kept"

    def frames(d: Dialect) -> str:
        return "; ".join(
            f"{k}: " + (", ".join(f"{a} → {b}" for a, b in sorted(v.items())) or "kept")
            for (dd, k), v in FRAMES.items()
            if dd == d
        )

    def autocontinue(d: Dialect) -> str:
        kinds = {MISSION_TYPE_MISSION: "mission", MISSION_TYPE_FENCE: "fence", MISSION_TYPE_RALLY: "rally"}
        return "; ".join(
            f"{kinds[t]}: {'kept' if v is None else f'→ {v}'}"
            for (dd, t), v in AUTOCONTINUE.items()
            if dd == d
        )

    rows = ["| item | PX4 | ArduCopter |", "|---|---|---|"]
    rows.append(f"| frames | {frames('px4')} | {frames('ardupilot')} |")
    rows.append(f"| autocontinue | {autocontinue('px4')} | {autocontinue('ardupilot')} |")
    rows.append("| current | not compared (the vehicle's own) | not compared (the vehicle's own) |")
    rows.append("| mission seq 0 | the first item | the vehicle's home: command and frame compared |")
    for cmd, name in names.items():
        px4 = cell(COMMANDS.get(("px4", cmd), KEPT))
        ardu = cell(COMMANDS.get(("ardupilot", cmd), KEPT))
        rows.append(f"| {cmd} {name} | {px4} | {ardu} |")
    return "\n".join(rows)
