"""Fixtures: simulated vehicles on random free ports with a raw pymavlink GCS attached."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
from ports import claim_udp_port
from signalguard import sigint_given_back  # noqa: F401
from sitl_testkit import HOME, Gcs

from sitl import SimConfig, SimVehicle
from sitl.mission_protocol import MissionTiming


@pytest.fixture
def sim() -> Iterator[Callable[..., tuple[SimVehicle, Gcs]]]:
    """Factory: sim(**SimConfig fields) -> (vehicle, gcs) already exchanging heartbeats over UDP."""
    made: list[tuple[SimVehicle, Gcs]] = []

    def make(**kw: Any) -> tuple[SimVehicle, Gcs]:
        port = claim_udp_port()
        gcs = Gcs(f"udpin:127.0.0.1:{port}")
        kw.setdefault("home", HOME)
        kw.setdefault("mission_timing", MissionTiming(retry_s=0.3, retries=5))
        v = SimVehicle(SimConfig(udp_target=("127.0.0.1", port), **kw)).start()
        made.append((v, gcs))
        assert gcs.recv("HEARTBEAT", 3.0) is not None
        gcs.heartbeat()  # lets the vehicle learn our address, as MAVSDK's first packet would
        return v, gcs

    yield make
    for v, g in made:
        v.stop()
        g.close()
