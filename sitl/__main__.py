"""CLI: python -m sitl --home LAT,LON,ALT [options]; prints one 'ready' line, stops on SIGINT/SIGTERM."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .vehicle import DEFAULT_HOME, SimConfig, SimVehicle


def _floats(text: str, n: int) -> tuple[float, ...]:
    parts = [float(x) for x in text.split(",")]
    if len(parts) != n:
        raise argparse.ArgumentTypeError(f"expected {n} comma-separated numbers, got {text!r}")
    return tuple(parts)


def _target(text: str) -> tuple[str, int] | None:
    return None if text.lower() == "none" else _hostport(text)


def _hostport(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit():
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    return host, int(port)


def _mission_result(text: str) -> int:
    name = text.upper()
    if not name.startswith("MAV_MISSION_"):
        name = "MAV_MISSION_" + name
    value = getattr(mavlink, name, None)
    if not isinstance(value, int):
        raise argparse.ArgumentTypeError(f"unknown MAV_MISSION_RESULT {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m sitl", description="Simulated MAVLink multicopter.")
    ap.add_argument("--home", type=lambda s: _floats(s, 3), default=DEFAULT_HOME, help="LAT,LON,ALT_AMSL")
    ap.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    ap.add_argument("--speedup", type=float, default=1.0, help="sim time runs N x wall clock")
    ap.add_argument(
        "--udp-target", type=_target, default=("127.0.0.1", 14540),
        help="HOST:PORT to send to until a ground station speaks; 'none': stay silent until then",
    )  # fmt: skip
    ap.add_argument("--udp-bind", type=_hostport, default=("127.0.0.1", 0), help="local HOST:PORT")
    ap.add_argument(
        "--tcp-server", type=int, metavar="PORT", help="serve TCP (ArduPilot style) instead of UDP"
    )
    ap.add_argument("--bind-host", default="127.0.0.1", help="TCP server bind address")
    ap.add_argument("--loss-pct", type=float, default=0.0, help="packet loss %% in both directions")
    ap.add_argument("--latency-ms", type=float, default=0.0, help="one-way latency, both directions")
    ap.add_argument("--drop-at-s", type=float, help="link blackout starts T wall seconds after start")
    ap.add_argument("--drop-for-s", type=float, default=0.0, help="blackout length in wall seconds")
    ap.add_argument(
        "--reject-upload", type=int, nargs="?", const=-1, default=0, metavar="N",
        help="reject mission uploads (all, or the first N)",
    )  # fmt: skip
    ap.add_argument("--reject-result", type=_mission_result, default=mavlink.MAV_MISSION_DENIED,
                    help="MAV_MISSION_RESULT name for rejections, e.g. DENIED, NO_SPACE, ERROR")  # fmt: skip
    ap.add_argument("--corrupt-download", action="store_true", help="return a shifted lat on one item")
    ap.add_argument("--wind", type=lambda s: _floats(s, 2), default=(0.0, 0.0), help="E,N m/s")
    ap.add_argument("--gps-noise-m", type=float, default=0.0, help="horizontal position noise std (m)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--prearm-s", type=float, help="sim seconds until pre-arm checks pass")
    ap.add_argument("--duration-s", type=float, help="exit after this many wall seconds")
    ap.add_argument(
        "--unused-stream-cap-hz", type=float, default=2.0,
        help="sim-time rate cap of the streams the tool does not use (0: none, the real rates)",
    )  # fmt: skip
    ap.add_argument("--sysid", type=int, default=1)
    ap.add_argument("-v", "--verbose", action="store_true", help="log events to stderr")
    return ap


def config_from_args(ns: argparse.Namespace) -> SimConfig:
    return SimConfig(
        home=ns.home,
        autopilot=ns.autopilot,
        speedup=ns.speedup,
        udp_target=ns.udp_target,
        udp_bind=ns.udp_bind,
        tcp_server=ns.tcp_server,
        bind_host=ns.bind_host,
        loss_pct=ns.loss_pct,
        latency_ms=ns.latency_ms,
        drop_at_s=ns.drop_at_s,
        drop_for_s=ns.drop_for_s,
        reject_upload=ns.reject_upload,
        reject_result=ns.reject_result,
        corrupt_download=ns.corrupt_download,
        wind=ns.wind,
        gps_noise_m=ns.gps_noise_m,
        seed=ns.seed,
        prearm_s=ns.prearm_s,
        duration_s=ns.duration_s,
        sysid=ns.sysid,
        unused_stream_cap_hz=ns.unused_stream_cap_hz or None,
        verbose=ns.verbose,
    )


def main(argv: Sequence[str] | None = None) -> int:
    ns = build_parser().parse_args(argv)
    vehicle = SimVehicle(config_from_args(ns))

    def _stop(_sig: int, _frame: object) -> None:
        vehicle.stop()

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    c = vehicle.config
    if c.tcp_server is not None:
        url = f"tcpout://127.0.0.1:{vehicle.port}"
    elif c.udp_target is None:
        url = f"udpout://127.0.0.1:{vehicle.port}"
    else:
        url = f"udpin://0.0.0.0:{c.udp_target[1]}"
    print(f"sitl ready: {vehicle.describe()} speedup {c.speedup:g} (MAVSDK: {url})", flush=True)
    vehicle.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
