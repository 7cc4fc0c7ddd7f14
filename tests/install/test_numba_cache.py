"""Where numba caches the compiled kernels: never beside the package's own sources.

numba's default (`__pycache__` next to each module) puts files pip does not record into
site-packages, which then outlive an uninstall and shadow the next install (issue 14). Checked in
fresh interpreters, since the choice is made when the package is imported.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

PROBE = """
import json, os, numba, gcs_planner
from gcs_planner.route.local_search import tour_length
import numpy as np
tour_length(np.arange(3), np.ones((3, 3)))  # compiles a cache=True kernel, so a cache file is written
print(json.dumps({"env": os.environ.get("NUMBA_CACHE_DIR"), "config": numba.config.CACHE_DIR}))
"""


def probe(env: dict[str, str], code: str = PROBE) -> dict[str, str]:
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


def bare_env(tmp_path: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    return env


def test_default_is_a_per_user_directory_outside_the_package(tmp_path: Path) -> None:
    got = probe(bare_env(tmp_path))
    expected = tmp_path / "xdg" / "gcs-planner" / "numba"
    assert got == {"env": str(expected), "config": str(expected)}
    assert list(expected.rglob("local_search.tour_length-*.nbi")), "the kernel was not cached there"
    package = ROOT / "gcs_planner"
    assert not list(package.rglob("*.nbi")) and not list(package.rglob("*.nbc"))


def test_numba_cache_dir_set_by_the_user_wins(tmp_path: Path) -> None:
    env = bare_env(tmp_path) | {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    got = probe(env)
    assert got == {"env": str(tmp_path / "mine"), "config": str(tmp_path / "mine")}
    assert not (tmp_path / "xdg").exists()


def test_numba_imported_before_the_package_is_redirected_too(tmp_path: Path) -> None:
    code = "import numba\n" + PROBE
    got = probe(bare_env(tmp_path), code)
    assert got["config"] == str(tmp_path / "xdg" / "gcs-planner" / "numba")
