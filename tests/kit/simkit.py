"""The bundled simulator made to store missions as the real stacks do (vehicle/stored.py).

On this branch the bundled vehicle stores every item verbatim while the read-back verification
expects the rewrites measured on PX4 and ArduCopter, so every bundled-sim upload fails its
verification (tests/vehicle/test_upload_sim.py fails the same way); the simulator is being
reworked for that on another branch. Tests of what happens around the upload (sorties one after
the other, resume) apply the measured rewrites here until then.
"""

from __future__ import annotations

import dataclasses

import pytest

from gcs_planner.vehicle.stored import stored
from sitl import mission_protocol, personality


def _rewrite(items: list, dialect: str) -> list:
    out = []
    for it in items:
        wire = {f.name: getattr(it, f.name) for f in dataclasses.fields(it) if f.name != "current"}
        out.append(dataclasses.replace(it, **stored(wire, dialect)))  # type: ignore[arg-type]
    return out


def stores_like_the_real_stacks(monkeypatch: pytest.MonkeyPatch) -> None:
    base = mission_protocol.MissionHooks.commit
    ardu = personality.ArduPilotMissionHooks.commit

    def px4_commit(self, mission_type, items):
        return _rewrite(base(self, mission_type, items), "px4")

    def ardu_commit(self, mission_type, items):
        return _rewrite(ardu(self, mission_type, items), "ardupilot")

    monkeypatch.setattr(mission_protocol.MissionHooks, "commit", px4_commit)
    monkeypatch.setattr(personality.ArduPilotMissionHooks, "commit", ardu_commit)


def rtl_at_item(monkeypatch: pytest.MonkeyPatch, seq: int) -> None:
    """The simulated vehicle switches to RTL by itself once its mission reaches item `seq`, as a
    battery failsafe or another ground station would: the flight ends half way."""
    from sitl.autopilot import Autopilot
    from sitl.personality import Mode

    step = Autopilot.step
    fired: list[bool] = []

    def stepping(self, dt):
        step(self, dt)
        if not fired and self.mode == Mode.MISSION and self.run.seq >= seq:
            fired.append(True)
            self.set_mode(Mode.RTL)

    monkeypatch.setattr(Autopilot, "step", stepping)
