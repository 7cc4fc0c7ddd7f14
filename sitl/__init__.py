"""Simulated PX4 / ArduPilot multicopter speaking MAVLink 2, for CI and local testing.

from sitl import SimConfig, SimVehicle
with SimVehicle(SimConfig(speedup=10, udp_target=("127.0.0.1", 14540))) as v:
    ...  # MAVSDK: add_any_connection("udpin://0.0.0.0:14540")
"""

from .vehicle import DEFAULT_HOME, SimConfig, SimVehicle

__all__ = ["DEFAULT_HOME", "SimConfig", "SimVehicle"]
