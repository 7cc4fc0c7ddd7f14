"""Uploads to the real ArduCopter SITL over a slow link: which round-trip times the tool survives.

    python benchmarks/bench_link_latency.py [--delays-s 0.25,0.4,0.6] [--speedup 1]

ArduCopter asks again for an upload item after 1 s of its own time; when that request crosses
the ground station's answer, MAVSDK sends the item twice and ArduCopter answers the duplicate
with MISSION_ACK INVALID_SEQUENCE, which ends MAVSDK's upload. The tool repeats such a step
(vehicle/transfer.TRANSIENT). For each one-way delay, a fresh ArduCopter SITL (speed-up 1, so its
second is ours) behind a TCP proxy that holds every byte that long each way, and
`gcs-plan upload missions/fig5_nine.geojson --connect` through it (upload and read-back, no
flight): its exit code, the steps it repeated, the wall time. Needs ARDUPILOT_SITL_BIN or the
build in ../shared/sitl/; says so and exits 2 without it.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sitl import real  # noqa: E402

FIELD = ROOT / "missions" / "fig5_nine.geojson"
HOME = (2.8167, 101.5012, 12.0)  # fig5_nine's start


async def _pipe(reader: asyncio.StreamReader, writer: asyncio.StreamWriter, delay_s: float) -> None:
    """Bytes from reader to writer, each chunk delivered delay_s after it arrived, in order."""
    queue: asyncio.Queue[tuple[float, bytes] | None] = asyncio.Queue()

    async def receive() -> None:
        while data := await reader.read(65536):
            queue.put_nowait((time.monotonic() + delay_s, data))
        queue.put_nowait(None)

    async def deliver() -> None:
        while (item := await queue.get()) is not None:
            due, data = item
            await asyncio.sleep(max(0.0, due - time.monotonic()))
            writer.write(data)
            await writer.drain()
        writer.close()

    try:
        await asyncio.gather(receive(), deliver())
    except (ConnectionError, OSError):
        writer.close()  # the other end went away: the upload is over


async def _upload_through(url: str, delay_s: float, out: Path) -> tuple[int, list[str], float]:
    host, port = url.split("//")[1].rsplit(":", 1)

    async def handle(cr: asyncio.StreamReader, cw: asyncio.StreamWriter) -> None:
        sr, sw = await asyncio.open_connection(host, int(port))
        await asyncio.gather(_pipe(cr, sw, delay_s), _pipe(sr, cw, delay_s))

    server = await asyncio.start_server(handle, "127.0.0.1", 0)
    proxy_port = server.sockets[0].getsockname()[1]
    t0 = time.monotonic()
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "gcs_planner", "upload", str(FIELD),
        "--connect", f"tcpout://127.0.0.1:{proxy_port}", "-o", str(out),
        cwd=ROOT, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT,
    )  # fmt: skip
    stdout, _ = await proc.communicate()
    server.close()
    lines = stdout.decode(errors="replace").splitlines()
    said = [ln for ln in lines if ln.startswith(("warning: uploading", "warning: downloading", "error:"))]
    return proc.returncode or 0, said, time.monotonic() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--delays-s", default="0.25,0.4,0.6", help="one-way delays to try, seconds")
    ap.add_argument("--speedup", type=float, default=1.0)
    args = ap.parse_args()
    why = real.available("ardupilot")
    if why is not None:
        print(f"skipped: {why}")
        return 2
    print(f"ArduCopter SITL at speed-up {args.speedup:g}; {FIELD.name}, upload and read-back")
    print(f"{'one-way s':>9} {'RTT s':>6} {'exit':>4} {'repeats':>7} {'wall s':>6}  outcome")
    with tempfile.TemporaryDirectory() as tmp:
        for delay in (float(d) for d in args.delays_s.split(",")):
            s = real.start("ardupilot", HOME, speedup=args.speedup)
            try:
                rc, said, wall = asyncio.run(_upload_through(s.url, delay, Path(tmp) / f"d{delay:g}"))
            finally:
                s.stop()
            repeats = sum("retrying" in ln for ln in said)
            outcome = next((ln for ln in said if ln.startswith("error:")), "verified")
            print(f"{delay:9.2f} {2 * delay:6.2f} {rc:4d} {repeats:7d} {wall:6.0f}  {outcome}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
