"""A stop signal whose exception Python would drop (raised inside a `__del__` or a weakref
callback, such as an import's module-lock callback) still stops the command, with no
"Exception ignored" text."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# The handler runs at the first bytecode after raise_signal, inside __del__, where its exception
# is unraisable; the sleep then stands for the rest of the command.
SCRIPT = """
import signal, time
from gcs_planner.cli.app import Terminated, handle_sigterm
handle_sigterm()
class Dropped:
    def __del__(self):
        signal.raise_signal(signal.{name})
        _ = 1
try:
    Dropped()
    print("after the drop", flush=True)
    time.sleep(20)
    print("went on")
except Terminated:
    print("terminated")
except KeyboardInterrupt:
    print("interrupted")
"""


@pytest.mark.parametrize(("name", "said"), [("SIGTERM", "terminated"), ("SIGINT", "interrupted")])
def test_a_signal_dropped_in_a_finaliser_is_delivered_again(name: str, said: str) -> None:
    res = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(name=name)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.stdout.split() == ["after", "the", "drop", said], (res.stdout, res.stderr[-1500:])
    assert res.stderr == ""


def test_other_unraisable_errors_still_reach_the_previous_hook() -> None:
    script = (
        "import gc\nfrom gcs_planner.cli.app import handle_sigterm\nhandle_sigterm()\n"
        "class Bad:\n    def __del__(self):\n        raise ValueError('from a finaliser')\n"
        "Bad()\ngc.collect()\n"
    )
    res = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0
    assert "ValueError: from a finaliser" in res.stderr
