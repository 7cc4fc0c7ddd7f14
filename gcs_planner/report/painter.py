"""A picture drawn by a helper process that is started before planning.

Importing matplotlib takes half a second of a cold `plan` (more than the planners take on a
300-checkpoint field), and the planners leave the second core idle while the package's own imports
run. The helper imports matplotlib there, waits for the one picture it is asked for, and hands
back the PNG bytes; the command writes them with its other outputs as before.

Whatever goes wrong with the helper (it cannot start, dies, hangs, the drawing raises) the picture
is drawn in this process instead, by the same function: the bytes are the same either way, only
the overlap is lost. Where matplotlib is already imported here (a long-lived process, the tests'
in-process runner) there is nothing to overlap and no helper is started.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import threading
from typing import Any

DRAW_TIMEOUT_S = 120.0  # a 3000-checkpoint route draws in about 2 s; beyond this the helper is stuck


class Painter:
    """One picture from `gcs_planner.report.plots`, drawn by the helper when there is one.

    `ask` hands the helper the request and returns at once, so the command builds its other
    outputs while the picture is drawn; `picture` collects it."""

    def __init__(self, helper: bool | None = None) -> None:
        if helper is None:
            helper = "matplotlib" not in sys.modules
        self._proc: subprocess.Popen[bytes] | None = None
        if helper and sys.executable:  # an embedded interpreter has no executable to start
            try:
                self._proc = subprocess.Popen(
                    [sys.executable, "-m", __name__],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL,
                    start_new_session=True,  # the operator's Ctrl-C is the command's, not the helper's
                )
            except OSError:
                self._proc = None
        self._request: tuple[str, tuple[Any, ...], dict[str, Any]] | None = None
        self._answer: list[bytes] = []
        self._reader: threading.Thread | None = None
        self.drawn_by_helper = False

    def __enter__(self) -> Painter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def ask(self, name: str, *args: Any, **kwargs: Any) -> None:
        """Request `plots.<name>(*args, **kwargs)`; one request per painter."""
        if self._request is not None:
            raise RuntimeError("a Painter draws one picture")
        self._request = (name, args, kwargs)
        proc = self._proc
        if proc is None:
            return
        try:
            request = pickle.dumps(self._request)
        except Exception:  # something in it does not pickle: drawn here instead
            self.close()
            return
        self._reader = threading.Thread(target=self._exchange, args=(proc, request), daemon=True)
        self._reader.start()

    def _exchange(self, proc: subprocess.Popen[bytes], request: bytes) -> None:
        try:
            out, _ = proc.communicate(request, timeout=DRAW_TIMEOUT_S)
        except (OSError, ValueError, subprocess.TimeoutExpired):
            return
        if proc.returncode == 0:
            self._answer.append(out)

    def picture(self) -> bytes:
        """The requested picture: the helper's bytes, or this process's own drawing."""
        if self._request is None:
            raise RuntimeError("Painter.picture before Painter.ask")
        if self._reader is not None:
            self._reader.join(DRAW_TIMEOUT_S)
        self.close()
        try:
            ok, value = pickle.loads(self._answer[0]) if self._answer else (False, None)
        except (pickle.UnpicklingError, EOFError, ValueError):
            ok, value = False, None
        if ok and isinstance(value, bytes):
            self.drawn_by_helper = True
            return value
        from gcs_planner.report import plots

        name, args, kwargs = self._request
        return getattr(plots, name)(*args, **kwargs)

    def draw(self, name: str, *args: Any, **kwargs: Any) -> bytes:
        self.ask(name, *args, **kwargs)
        return self.picture()

    def close(self) -> None:
        """Stop the helper (also one never asked for its picture: the command failed first)."""
        proc, self._proc = self._proc, None
        if proc is not None:
            _stop(proc)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for pipe in (proc.stdin, proc.stdout):
        if pipe is not None:
            pipe.close()


def main() -> None:
    """The helper: import matplotlib now, then draw the one request on stdin, answer on stdout."""
    import gcs_planner.plan.result  # noqa: F401  (the request's classes, imported before it arrives)
    from gcs_planner.report import plots  # the import this process exists to overlap

    try:
        name, args, kwargs = pickle.load(sys.stdin.buffer)
    except (EOFError, pickle.UnpicklingError):
        return  # the command ended (or failed) without asking
    try:
        answer: tuple[bool, Any] = (True, getattr(plots, name)(*args, **kwargs))
    except Exception as exc:  # the command draws it again itself and reports what it raises
        answer = (False, f"{type(exc).__name__}: {exc}")
    sys.stdout.buffer.write(pickle.dumps(answer))
    sys.stdout.buffer.flush()


if __name__ == "__main__":
    main()
