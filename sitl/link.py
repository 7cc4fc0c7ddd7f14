"""MAVLink transport (UDP like PX4 SITL, TCP server like ArduPilot SITL) with fault injection.

Fault injection sits between the socket and the MAVLink codec so the vehicle logic never knows
about it: loss and the drop window discard whole datagrams / frames, latency delays them.
"""

from __future__ import annotations

import contextlib
import heapq
import itertools
import random
import select
import socket
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink


@dataclass
class Faults:
    """Link impairments; times are wall-clock seconds since the link was opened."""

    loss_pct: float = 0.0
    latency_ms: float = 0.0
    drop_at_s: float | None = None
    drop_for_s: float = 0.0
    seed: int = 0


@dataclass
class LinkStats:
    sent: int = 0
    received: int = 0
    dropped_out: int = 0
    dropped_in: int = 0


@dataclass(order=True)
class _Delayed:
    due: float
    order: int
    payload: object = field(compare=False)


class _Transport:
    """Raw byte transport; subclasses own the sockets."""

    @property
    def local_port(self) -> int:
        raise NotImplementedError

    def fileno_list(self) -> list[socket.socket]:
        raise NotImplementedError

    def send_bytes(self, data: bytes) -> None:
        raise NotImplementedError

    def read_ready(self, ready: list[socket.socket]) -> list[bytes]:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError


class UdpTransport(_Transport):
    """PX4-SITL style: send to a configured target until a peer talks to us, then reply to it.

    Without a target the vehicle stays silent until a ground station sends it something (then
    the OS-chosen port of `bind` = (host, 0) is race-free: nobody else can take it meanwhile)."""

    def __init__(self, bind: tuple[str, int], target: tuple[str, int] | None) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.target = target
        self.learned = False

    @property
    def local_port(self) -> int:
        return self.sock.getsockname()[1]

    def fileno_list(self) -> list[socket.socket]:
        return [self.sock]

    def send_bytes(self, data: bytes) -> None:
        if self.target is None:
            return
        # ICMP port unreachable etc. while nobody listens: keep going like PX4 does.
        with contextlib.suppress(OSError):
            self.sock.sendto(data, self.target)

    def read_ready(self, ready: list[socket.socket]) -> list[bytes]:
        out: list[bytes] = []
        if self.sock not in ready:
            return out
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break  # e.g. ECONNREFUSED surfaced from an earlier sendto
            if addr != self.target:
                self.target = addr
            self.learned = True
            out.append(data)
        return out

    def describe(self) -> str:
        host, port = self.sock.getsockname()
        peer = (
            "(waiting for a ground station)" if self.target is None else f"{self.target[0]}:{self.target[1]}"
        )
        return f"udp {host}:{port} -> {peer}"

    def close(self) -> None:
        self.sock.close()


class TcpServerTransport(_Transport):
    """ArduPilot-SITL style TCP server; every connected client gets every frame."""

    def __init__(self, bind: tuple[str, int]) -> None:
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(bind)
        self.server.listen(4)
        self.server.setblocking(False)
        self.clients: list[socket.socket] = []
        self.ever_connected = False

    @property
    def local_port(self) -> int:
        return self.server.getsockname()[1]

    def fileno_list(self) -> list[socket.socket]:
        return [self.server, *self.clients]

    def send_bytes(self, data: bytes) -> None:
        for c in list(self.clients):
            try:
                c.sendall(data)
            except OSError:
                self._drop(c)

    def _drop(self, c: socket.socket) -> None:
        if c in self.clients:
            self.clients.remove(c)
        c.close()

    def read_ready(self, ready: list[socket.socket]) -> list[bytes]:
        out: list[bytes] = []
        if self.server in ready:
            try:
                c, _ = self.server.accept()
                c.setblocking(True)
                c.settimeout(0.5)
                c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self.clients.append(c)
                self.ever_connected = True
            except OSError:
                pass
        for c in list(self.clients):
            if c not in ready:
                continue
            try:
                data = c.recv(65535)
            except (BlockingIOError, InterruptedError, TimeoutError):
                continue
            except OSError:
                data = b""
            if not data:
                self._drop(c)
            else:
                out.append(data)
        return out

    def describe(self) -> str:
        host, port = self.server.getsockname()
        return f"tcp server {host}:{port}"

    def close(self) -> None:
        for c in self.clients:
            c.close()
        self.server.close()


class Link:
    """MAVLink codec over a transport, with seeded loss, latency and a timed blackout."""

    def __init__(self, transport: _Transport, faults: Faults, sysid: int, compid: int) -> None:
        self.transport = transport
        self.faults = faults
        self.stats = LinkStats()
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self._rx = mavlink.MAVLink(None)
        self._rx.robust_parsing = True
        self._rng = random.Random(faults.seed)
        self._t0 = time.monotonic()
        self._out: list[_Delayed] = []
        self._in: list[_Delayed] = []
        self._order = itertools.count()

    def elapsed(self) -> float:
        return time.monotonic() - self._t0

    def _blacked_out(self) -> bool:
        f = self.faults
        if f.drop_at_s is None:
            return False
        t = self.elapsed()
        return f.drop_at_s <= t < f.drop_at_s + f.drop_for_s

    def _lost(self) -> bool:
        return self.faults.loss_pct > 0 and self._rng.random() * 100.0 < self.faults.loss_pct

    def send(self, msg: mavlink.MAVLink_message) -> None:
        data = msg.pack(self.mav)
        self.stats.sent += 1
        if self._blacked_out() or self._lost():
            self.stats.dropped_out += 1
            return
        if self.faults.latency_ms > 0:
            due = time.monotonic() + self.faults.latency_ms / 1000.0
            heapq.heappush(self._out, _Delayed(due, next(self._order), data))
        else:
            self.transport.send_bytes(data)

    def poll(self, timeout: float) -> list[mavlink.MAVLink_message]:
        """Wait up to timeout for input; return the messages that are due now."""
        now = time.monotonic()
        for q in (self._out, self._in):
            if q:
                timeout = max(0.0, min(timeout, q[0].due - now))
        socks = self.transport.fileno_list()
        try:
            ready, _, _ = select.select(socks, [], [], timeout)
        except (OSError, ValueError):
            ready = []
        msgs: list[mavlink.MAVLink_message] = []
        for data in self.transport.read_ready(ready):
            for m in self._parse(data):
                if self._blacked_out() or self._lost():
                    self.stats.dropped_in += 1
                    continue
                if self.faults.latency_ms > 0:
                    due = time.monotonic() + self.faults.latency_ms / 1000.0
                    heapq.heappush(self._in, _Delayed(due, next(self._order), m))
                else:
                    msgs.append(m)
        now = time.monotonic()
        while self._out and self._out[0].due <= now:
            self.transport.send_bytes(heapq.heappop(self._out).payload)  # type: ignore[arg-type]
        while self._in and self._in[0].due <= now:
            msgs.append(heapq.heappop(self._in).payload)
        self.stats.received += len(msgs)
        return msgs

    def _parse(self, data: bytes) -> list[mavlink.MAVLink_message]:
        try:
            msgs = self._rx.parse_buffer(data) or []
        except mavlink.MAVError:
            return []
        return [m for m in msgs if m.get_type() != "BAD_DATA"]

    def close(self) -> None:
        self.transport.close()
