"""Where the real SITL builds are: the environment, else ../shared/sitl beside the checkout."""

from __future__ import annotations

import os
from pathlib import Path

SHARED_SITL = Path(__file__).resolve().parent.parent / "shared" / "sitl"

# One MAVLink version for the whole run, decided before anything imports pymavlink: pymavlink picks
# its dialect module from MAVLINK20 at first import, while mavwp asks the variable again later, so
# a test module setting it at import (the fidelity client needs MAVLink 2's mission_type) would
# leave the two disagreeing for every test collected after it.
os.environ.setdefault("MAVLINK20", "1")


def pytest_configure(config) -> None:
    if "PX4_SITL_DIR" not in os.environ and (SHARED_SITL / "px4" / "bin" / "px4").is_file():
        os.environ["PX4_SITL_DIR"] = str(SHARED_SITL / "px4")
    if "ARDUPILOT_SITL_BIN" not in os.environ and (SHARED_SITL / "ardupilot" / "arducopter").is_file():
        os.environ["ARDUPILOT_SITL_BIN"] = str(SHARED_SITL / "ardupilot" / "arducopter")
