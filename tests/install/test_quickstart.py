"""The README's Quickstart, in order, in a fresh virtual environment: `pip install .`, run the tool,
`pip install -e ".[test]"`, run the tests, then `gcs-plan` from another directory.

The failure this guards against (issue 14): the first run let numba write its cache into
site-packages/gcs_planner/**/__pycache__; the editable install then uninstalled the package but
not those files, and the directory left behind shadowed the editable install as a namespace
package (`ModuleNotFoundError` from any directory but the checkout; pytest, run from the
checkout, still passed).

Kept quick, not weakened: the venv borrows this environment's third-party packages through one
`.pth` line (pip sees them installed and downloads nothing), so the time goes to installing this
package twice; the first run is `gcs-plan validate`, which compiles and caches the path kernels
(enough to leave files in site-packages) without the minute of `upload --sitl`; the second
command's test run is one quick test file instead of the whole suite this test belongs to.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy

ROOT = Path(__file__).resolve().parents[2]
FIELD = ROOT / "missions" / "fig5_nine.geojson"


def run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 600) -> str:
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(cmd)} (in {cwd}) exit {res.returncode}:\n{res.stderr[-3000:]}"
    assert "Traceback" not in res.stderr
    return res.stdout


def test_quickstart_commands_in_order_then_the_tool_from_another_directory(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    site = Path(
        subprocess.run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    borrowed = Path(numpy.__file__).resolve().parents[1]  # this environment's site-packages
    (site / "zz_borrowed_dependencies.pth").write_text(f"{borrowed}\n")
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    first_cache = tmp_path / "cache"  # the first run's kernels are for a copy no later run uses
    other = tmp_path / "elsewhere"
    other.mkdir()

    run([str(py), "-m", "pip", "install", "-q", "."], ROOT, env)
    installed = site / "gcs_planner"
    assert (installed / "__init__.py").is_file()
    out = run(["gcs-plan", "validate", str(FIELD)], ROOT, env | {"XDG_CACHE_HOME": str(first_cache)})
    assert f"{FIELD}: ok" in out or "fig5_nine.geojson: ok" in out
    stray = [p for p in installed.rglob("*") if p.suffix in (".nbi", ".nbc")]
    cached = list(first_cache.rglob("*.nbi")) + stray
    assert cached, "validate compiled no cached kernel: the test would prove nothing"
    assert not stray, f"numba cache files inside the installed package: {stray[:3]}"

    run([str(py), "-m", "pip", "install", "-q", "-e", ".[test]"], ROOT, env)
    assert not installed.exists(), f"{installed} outlived the uninstall: {list(installed.rglob('*'))[:5]}"
    run([str(py), "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/architecture"], ROOT, env)

    out = run(["gcs-plan", "validate", str(FIELD)], other, env)
    assert "ok" in out.splitlines()[0]
    probe = "import gcs_planner.path.dijkstra as m; print(m.__file__)"
    where = run([str(py), "-c", probe], other, env).strip()
    assert Path(where).resolve().is_relative_to(ROOT), where
