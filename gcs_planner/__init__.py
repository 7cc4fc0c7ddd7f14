"""gcs-planner: coverage-aware UAV mission planning for agricultural monitoring (Hawary & Chipperfield).

Importing the package points numba's cache (the compiled kernels, `cache=True`) at a per-user
directory unless NUMBA_CACHE_DIR is set. numba's default is the `__pycache__` beside each source
file: inside site-packages those files are not in pip's record, so `pip uninstall` (or the
`pip install -e .` that follows `pip install .`) leaves `gcs_planner/` behind as a namespace
package that shadows the new install. A per-user directory also serves read-only installs.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

__version__ = "0.1.0"


def numba_cache_dir() -> Path:
    """Where the kernels are cached: the platform's per-user cache directory, under gcs-planner."""
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = str(Path.home() / "Library" / "Caches")
    else:
        base = os.environ.get("XDG_CACHE_HOME") or ""
        if not os.path.isabs(base):  # the XDG spec: a relative value is to be ignored
            base = str(Path.home() / ".cache") if "HOME" in os.environ else ""
    if not base:
        base = os.path.join(
            tempfile.gettempdir(), f"gcs-planner-{os.getuid() if hasattr(os, 'getuid') else 0}"
        )
    return Path(base) / "gcs-planner" / "numba"


def _keep_numba_cache_out_of_the_package() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    os.environ["NUMBA_CACHE_DIR"] = str(numba_cache_dir())  # read when numba is imported
    config = getattr(sys.modules.get("numba"), "config", None)
    if config is not None:  # numba already imported by the host program: set its parsed value too
        config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]


_keep_numba_cache_out_of_the_package()
