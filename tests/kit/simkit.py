"""The bundled simulator driven into situations a test needs (a flight cut short half way)."""

from __future__ import annotations

import pytest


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
