"""Planned home (the field's start) against the vehicle's home: refuse a mission planned elsewhere.

Why it matters: the takeoff climbs where the vehicle stands and RTL lands at the vehicle's home,
so a displaced home moves the first and last legs off the obstacle-checked path. 5 m default:
above a consumer GNSS receiver's typical horizontal error (~2-3 m CEP, so a vehicle put down on
the start mark passes), and below the usual obstacle safety margins. Use RTK or carry the vehicle
to the start mark rather than raising the tolerance. Altitude is only reported: waypoints are
relative to home, and GNSS altitude is too noisy to refuse on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_planner.errors import OptionError, VehicleError

DEFAULT_TOLERANCE_M = 5.0
_R = 6371008.8  # mean Earth radius, m: plenty for metre-scale distances


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Great-circle (haversine) distance in metres."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * _R * math.asin(min(1.0, math.sqrt(a)))


@dataclass(frozen=True)
class HomeCheck:
    planned: tuple[float, float, float]
    vehicle: tuple[float, float, float]
    distance_m: float
    altitude_diff_m: float
    tolerance_m: float

    @property
    def ok(self) -> bool:
        return self.distance_m <= self.tolerance_m

    def as_dict(self) -> dict[str, object]:
        return {
            "planned": list(self.planned),
            "vehicle": list(self.vehicle),
            "distance_m": round(self.distance_m, 3),
            "altitude_diff_m": round(self.altitude_diff_m, 3)
            if math.isfinite(self.altitude_diff_m)
            else None,
            "tolerance_m": self.tolerance_m,
            "ok": self.ok,
        }


def check_tolerance(tolerance_m: float) -> float:
    if not (math.isfinite(tolerance_m) and 0 < tolerance_m <= 1000):
        raise OptionError(f"--home-tolerance-m: must be > 0 and <= 1000, got {tolerance_m}")
    return tolerance_m


def check_home(
    planned: tuple[float, float, float], vehicle: tuple[float, float, float], tolerance_m: float
) -> HomeCheck:
    """HomeCheck; raises VehicleError saying the distance when the homes are too far apart."""
    if not all(math.isfinite(v) for v in vehicle[:2]):
        raise VehicleError("the vehicle reports no home position; cannot check it against the planned start")
    d = distance_m(planned[0], planned[1], vehicle[0], vehicle[1])
    check = HomeCheck(planned, vehicle, d, vehicle[2] - planned[2], tolerance_m)
    if not check.ok:
        raise VehicleError(
            f"vehicle home ({vehicle[0]:.7f}, {vehicle[1]:.7f}) is {d:.1f} m from the planned start "
            f"({planned[0]:.7f}, {planned[1]:.7f}); the limit is {tolerance_m:g} m (--home-tolerance-m). "
            "Move the vehicle to the start or plan from where it is"
        )
    return check
