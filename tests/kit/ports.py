"""Ports and pipes for the tests, without races and without blocking forever.

`claim_udp_port` / `claim_tcp_port`: a free port (the kernel's pick for port 0) claimed with a lock
file held for the rest of the process, so that two test processes on one machine never pick the
same port between the probe and its use (the bind-close-reuse race). `LineReader`: readline with a
timeout.
"""

from __future__ import annotations

import fcntl
import os
import queue
import socket
import tempfile
import threading
from pathlib import Path
from typing import IO

LOCKS = Path(tempfile.gettempdir()) / "gcs-planner-test-ports"
_held: list[int] = []  # lock file descriptors, held until the process ends


def claim_udp_port(host: str = "127.0.0.1") -> int:
    return _claim(socket.SOCK_DGRAM, "udp", host)


def claim_tcp_port(host: str = "127.0.0.1") -> int:
    return _claim(socket.SOCK_STREAM, "tcp", host)


def _claim(kind: int, name: str, host: str) -> int:
    LOCKS.mkdir(exist_ok=True)
    for _ in range(100):
        with socket.socket(socket.AF_INET, kind) as s:
            s.bind((host, 0))
            port = s.getsockname()[1]
        fd = os.open(LOCKS / f"{name}-{port}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        _held.append(fd)
        return port
    raise RuntimeError(f"no free {name.upper()} port could be claimed")


class LineReader:
    """Lines of a text stream read on a thread; `line(timeout_s)` raises TimeoutError."""

    def __init__(self, stream: IO[str]) -> None:
        self._q: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._pump, args=(stream,), daemon=True).start()

    def _pump(self, stream: IO[str]) -> None:
        for line in iter(stream.readline, ""):
            self._q.put(line)
        self._q.put("")  # end of stream

    def line(self, timeout_s: float) -> str:
        try:
            return self._q.get(timeout=timeout_s)
        except queue.Empty:
            raise TimeoutError(f"no line within {timeout_s:g} s") from None
