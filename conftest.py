"""Where the real SITL builds are: the environment, else ../shared/sitl beside the checkout."""

from __future__ import annotations

import os
import sys
from pathlib import Path

SHARED_SITL = Path(__file__).resolve().parent.parent / "shared" / "sitl"


def _numba_without_tests_on_path() -> None:
    """numba's optional coverage support does `import coverage` the first time it compiles; with
    tests/ on sys.path, tests/coverage (a namespace package) would be taken for the coverage tool
    and break every compile in a fresh checkout. Decide that import once, without tests/."""
    here = str(Path(__file__).resolve().parent)
    saved = list(sys.path)
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(here)]
    try:
        import numba.misc.coverage_support  # noqa: F401
    except ImportError:
        pass
    finally:
        sys.path[:] = saved


_numba_without_tests_on_path()


def pytest_configure(config) -> None:
    if "PX4_SITL_DIR" not in os.environ and (SHARED_SITL / "px4" / "bin" / "px4").is_file():
        os.environ["PX4_SITL_DIR"] = str(SHARED_SITL / "px4")
    if "ARDUPILOT_SITL_BIN" not in os.environ and (SHARED_SITL / "ardupilot" / "arducopter").is_file():
        os.environ["ARDUPILOT_SITL_BIN"] = str(SHARED_SITL / "ardupilot" / "arducopter")
