"""A fake MAVSDK vehicle for the transfer and flight tests: the plugins `vehicle/` uses, in-process.

Mission storage: what an upload stores is what the autopilot stores for it (`vehicle/stored.py`,
itself checked against the real SITLs in tests/vehicle/test_stored.py); a test corrupts a download
through `corrupt`. Modes: a DO_SET_MODE sets HEARTBEAT.custom_mode the way each autopilot encodes
it (ArduCopter: the mode number; PX4: main << 16 | sub << 24, FACTS.md section 4), and the tests
compare the result with the numbers the real stacks report, not with the tool's table.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

from mavsdk.asyncio.plugins.mission_raw import MissionItem as RawItem

from gcs_planner.vehicle.connect import Heartbeat
from gcs_planner.vehicle.stored import stored

# custom_mode as the real stacks report it in HEARTBEAT (FACTS.md section 4)
PX4_HOLD, PX4_RTL, PX4_LAND, PX4_MISSION = 50593792, 84148224, 100925440, 67371008
AP_RTL, AP_LAND, AP_BRAKE, AP_GUIDED, AP_AUTO, AP_STABILIZE = 6, 9, 17, 4, 3, 0
MAV_CMD_DO_SET_MODE, MAV_CMD_ARM, MAV_CMD_MISSION_START = 176, 400, 300
FIELDS = ("seq", "frame", "command", "autocontinue", "mission_type", "param1", "param2", "param3", "param4",
          "x", "y", "z")  # fmt: skip


class TransferError(Exception):
    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.result = SimpleNamespace(name=name)


class _Stream:
    """One telemetry value: every subscriber gets the current value, then each change."""

    def __init__(self, value: Any) -> None:
        self.value = value
        self._subs: list[asyncio.Queue[Any]] = []

    def set(self, value: Any) -> None:
        self.value = value
        for q in self._subs:
            q.put_nowait(value)

    async def subscribe(self):
        q: asyncio.Queue[Any] = asyncio.Queue()
        self._subs.append(q)
        q.put_nowait(self.value)
        while True:
            yield await q.get()


def _raw(item: Any, dialect: str) -> RawItem:
    w = {k: getattr(item, k) for k in FIELDS}
    s = stored(w, dialect)  # type: ignore[arg-type]
    ints = {"seq", "frame", "command", "autocontinue", "mission_type", "x", "y"}
    kw = {k: (int(v) if k in ints else float(v)) for k, v in s.items()}
    return RawItem(current=0, **kw)


@dataclass
class FakeMission:
    vehicle: FakeVehicle
    store: dict[int, list[RawItem]] = field(default_factory=lambda: {0: [], 1: [], 2: []})
    corrupt: Callable[[int, list[RawItem]], None] | None = None  # (mission type, download) -> in place
    calls: list[str] = field(default_factory=list)
    fail: dict[str, str] = field(default_factory=dict)  # call name -> MAVSDK result name
    fail_times: dict[str, int] = field(default_factory=dict)  # call name -> fail only this often
    hang: set[str] = field(default_factory=set)  # call names that never answer

    async def _call(self, name: str) -> None:
        self.calls.append(name)
        if name in self.hang:
            await asyncio.Event().wait()
        if name in self.fail:
            left = self.fail_times.get(name)
            if left is None:
                raise TransferError(self.fail[name])
            if left > 0:
                self.fail_times[name] = left - 1
                raise TransferError(self.fail[name])

    async def _upload(self, mtype: int, items: list[Any], name: str) -> None:
        await self._call(name)
        self.store[mtype] = [_raw(it, self.vehicle.autopilot) for it in items]

    async def _download(self, mtype: int, name: str) -> list[RawItem]:
        await self._call(name)
        got = [RawItem(**vars(it)) for it in self.store[mtype]]
        if self.corrupt is not None:
            self.corrupt(mtype, got)
        return got

    async def upload_mission(self, items):
        await self._upload(0, items, "upload_mission")

    async def upload_geofence(self, items):
        await self._upload(1, items, "upload_geofence")

    async def upload_rally_points(self, items):
        await self._upload(2, items, "upload_rally_points")

    async def download_mission(self):
        return await self._download(0, "download_mission")

    async def download_geofence(self):
        return await self._download(1, "download_geofence")

    async def download_rallypoints(self):
        return await self._download(2, "download_rallypoints")

    async def clear_mission(self):
        await self._call("clear_mission")
        self.store[0] = []

    async def subscribe_mission_progress(self):
        async for p in self.vehicle.progress.subscribe():
            yield p


@dataclass
class FakeGeofence:
    mission: FakeMission

    async def clear_geofence(self):
        await self.mission._call("clear_geofence")
        self.mission.store[1] = []


class FakeDirect:
    def __init__(self, vehicle: FakeVehicle) -> None:
        self.v = vehicle
        self.sent: list[dict[str, Any]] = []

    async def send_command(self, msg):
        f = json.loads(msg.fields_json)
        res = await self.v.on_command(int(f["command"]), [f[f"param{i}"] for i in range(1, 8)])
        return SimpleNamespace(fields_json=json.dumps({"result": res}))

    async def send_message(self, msg):
        f = json.loads(msg.fields_json)
        self.sent.append({"name": msg.message_name, "ids": (msg.system_id, msg.component_id,
                          msg.target_system_id, msg.target_component_id), **f})  # fmt: skip
        if msg.message_name == "MISSION_CLEAR_ALL":
            self.v.mission.calls.append(f"clear_all type {f['mission_type']}")
            self.v.mission.store[int(f["mission_type"])] = []

    async def subscribe_message(self, name: str):
        if name == "GLOBAL_POSITION_INT":
            async for p in self.v.position.subscribe():
                yield p


class FakeVehicle:
    """The attributes of `vehicle.connect.Vehicle` that transfer.py and fly.py use.

    Flight: arming in the mode the tool selects makes it take off (PX4 in Mission mode at arming,
    ArduCopter at MISSION_START) unless `takeoff` is False; RTL or LAND lands and disarms after
    `land_after_s`; BRAKE / Hold keeps it in the air."""

    def __init__(self, autopilot: str, home: tuple[float, float] = (2.8167, 101.5012), **kw: Any) -> None:
        self.autopilot = autopilot
        self.autopilot_reported = autopilot
        self.url = "fake://"
        self.sysid = 1
        self.home = home
        self.heartbeat = Heartbeat(custom_mode=PX4_HOLD if autopilot == "px4" else AP_STABILIZE, wall=1.0)
        self.mission = FakeMission(self)
        self.geofence = FakeGeofence(self.mission)
        self.direct = FakeDirect(self)
        self.param = None
        self.tasks: list[asyncio.Task[Any]] = []
        self.arm_result: int = kw.get("arm_result", 0)
        self.takeoff: bool = kw.get("takeoff", True)
        self.land_after_s: float = kw.get("land_after_s", 0.3)
        self.modes: list[int] = []  # custom_mode after each DO_SET_MODE, in order
        self.commands: list[tuple[int, list[float]]] = []
        self.in_air = False
        self.t_s = 0.0
        self.on_state: Callable[[FakeVehicle], None] | None = None  # called after each change
        self.armed = _Stream(False)
        self.landed = _Stream(SimpleNamespace(name="ON_GROUND"))
        self.connected = _Stream(True)
        self.progress = _Stream(SimpleNamespace(current=0, total=4))
        self.position = _Stream(self._position(0.0))
        self.texts = _Stream(SimpleNamespace(type=SimpleNamespace(name="INFO"), text="fake vehicle"))
        self.battery = _Stream(SimpleNamespace(remaining_percent=90.0, voltage_v=16.0))
        self.tel = SimpleNamespace(
            subscribe_armed=self.armed.subscribe,
            subscribe_landed_state=self.landed.subscribe,
            subscribe_battery=self.battery.subscribe,
            subscribe_status_text=self.texts.subscribe,
        )
        self.system = SimpleNamespace(is_connected_state=self.connected.subscribe)

    def _position(self, alt: float) -> Any:
        mm = int(alt * 1000)
        fields = {"lat": round(self.home[0] * 1e7), "lon": round(self.home[1] * 1e7), "alt": mm,
                  "relative_alt": mm, "vx": 0, "vy": 0, "time_boot_ms": int(self.t_s * 1000)}  # fmt: skip
        return SimpleNamespace(system_id=1, fields_json=json.dumps(fields))

    # -- the Vehicle API ----------------------------------------------------------------------
    async def command(self, command: int, *params: float, timeout_s: float = 5.0) -> int:
        p = [*params, *([0.0] * (7 - len(params)))]
        return await self.on_command(command, p)

    async def set_mode_custom(self, base_mode: int, custom_main: float, custom_sub: float = 0.0) -> int:
        return await self.command(MAV_CMD_DO_SET_MODE, base_mode, custom_main, custom_sub)

    def spawn(self, coro: Any) -> asyncio.Task[Any]:
        task = asyncio.ensure_future(coro)
        self.tasks.append(task)
        return task

    async def close(self) -> None:
        for t in self.tasks:
            t.cancel()
        await asyncio.gather(*self.tasks, return_exceptions=True)

    # -- the autopilot --------------------------------------------------------------------------
    def mode_of(self, main: float, sub: float) -> int:
        if self.autopilot == "ardupilot":
            return int(main)
        return int(main) << 16 | int(sub) << 24

    async def on_command(self, command: int, p: list[float]) -> int:
        self.commands.append((command, list(p)))
        if command == MAV_CMD_DO_SET_MODE:
            mode = self.mode_of(p[1], p[2])
            self.heartbeat.custom_mode = mode
            self.modes.append(mode)
            if mode in (PX4_RTL, PX4_LAND, AP_RTL, AP_LAND) and self.armed.value:
                asyncio.get_running_loop().call_later(self.land_after_s, self._touch_down)
            return 0
        if command == MAV_CMD_ARM:
            if p[0] == 0.0:
                self._set_armed(False)
                return 0
            if self.arm_result:
                return self.arm_result
            self._set_armed(True)
            if self.autopilot == "px4" and self.heartbeat.custom_mode == PX4_MISSION:
                self._lift_off()
            return 0
        if command == MAV_CMD_MISSION_START:
            self.heartbeat.custom_mode = AP_AUTO
            if self.armed.value:
                self._lift_off()
            return 0
        return 3  # UNSUPPORTED

    def _set_armed(self, armed: bool) -> None:
        self.armed.set(armed)
        if self.on_state:
            self.on_state(self)

    def _lift_off(self) -> None:
        if not self.takeoff:
            return

        def up() -> None:
            self.in_air = True
            self.t_s += 1.0
            self.position.set(self._position(20.0))
            self.landed.set(SimpleNamespace(name="IN_AIR"))
            self.progress.set(SimpleNamespace(current=2, total=4))
            if self.on_state:
                self.on_state(self)

        asyncio.get_running_loop().call_later(0.1, up)

    def finish_mission(self) -> None:
        """The last item done (MISSION_CURRENT at the item count), then the landing it ends with."""
        self.progress.set(SimpleNamespace(current=self.progress.value.total, total=self.progress.value.total))
        self._touch_down()

    def _touch_down(self) -> None:
        self.in_air = False
        self.t_s += 1.0
        self.position.set(self._position(0.0))
        self.landed.set(SimpleNamespace(name="ON_GROUND"))
        self._set_armed(False)


def shows_after_a_mode_command(v: FakeVehicle, mode: int) -> None:
    """Whatever mode it is commanded in the air, the vehicle answers as before and then shows
    `mode` (a vehicle that does not change, or a failsafe of its own taking over)."""
    real = v.on_command

    async def showing(command: int, p: list[float]) -> int:
        res = await real(command, p)
        if command == MAV_CMD_DO_SET_MODE and v.in_air:
            v.heartbeat.custom_mode = mode
        return res

    v.on_command = showing  # type: ignore[method-assign]
