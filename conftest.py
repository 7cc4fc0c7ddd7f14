"""Where the real SITL builds are: the environment, else ../shared/sitl beside the checkout."""

from __future__ import annotations

import os
from pathlib import Path

SHARED_SITL = Path(__file__).resolve().parent.parent / "shared" / "sitl"


def pytest_configure(config) -> None:
    if "PX4_SITL_DIR" not in os.environ and (SHARED_SITL / "px4" / "bin" / "px4").is_file():
        os.environ["PX4_SITL_DIR"] = str(SHARED_SITL / "px4")
    if "ARDUPILOT_SITL_BIN" not in os.environ and (SHARED_SITL / "ardupilot" / "arducopter").is_file():
        os.environ["ARDUPILOT_SITL_BIN"] = str(SHARED_SITL / "ardupilot" / "arducopter")
