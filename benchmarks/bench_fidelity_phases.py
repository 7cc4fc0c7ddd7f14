"""The fidelity tests' short flights, phase by phase, on a real SITL and on the bundled vehicle.

    python benchmarks/bench_fidelity_phases.py [--kinds px4,ardupilot] [--boots 3] [--load 0]

Each boot starts the vehicle afresh and flies what tests/sitl/test_fidelity.py flies (takeoff to
5 m, a waypoint 15 m north, then RTL, then the same ending in LAND), recorded by the same client.
Prints, per flight, arming -> takeoff item reached, the leg to the next item reached and arming
-> disarm (vehicle seconds), then min / mean / max per target: the spread the real autopilot
shows is what the tests' tolerances (KNOWN in test_fidelity.py) and the bundled vehicle's
constants (sitl/px4.py, sitl/ardupilot.py) are measured against. `--load N` runs N busy loops
beside, as a loaded CI machine would. Real SITLs are found as the tests find them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "sitl"
for sub in ("tests/sitl", "tests/kit", ""):
    sys.path.insert(0, str(ROOT / sub))
os.environ.setdefault("PX4_SITL_DIR", str(SHARED / "px4"))
os.environ.setdefault("ARDUPILOT_SITL_BIN", str(SHARED / "ardupilot" / "arducopter"))

import test_fidelity  # noqa: E402
from fidelity_kit import quiet, real_side, short_mission, sim_side  # noqa: E402

from sitl import real  # noqa: E402

PHASES = ("takeoff_s", "leg_s", "flight_s")


def flights(kind: str, target: str, boots: int) -> list[dict[str, float]]:
    out = []
    for boot in range(boots):
        with real_side(kind) if target == "real" else sim_side(kind) as side:
            quiet(side)
            for end in ("rtl", "land"):
                f = test_fidelity._fly(side, short_mission(kind, end))
                row = {p: f[p] for p in PHASES}
                print(
                    f"| {kind} | {target} | {boot} | {end} | " + " | ".join(_s(row[p]) for p in PHASES) + " |"
                )
                out.append({"end": end, **row})
    return out


def _s(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kinds", default="px4,ardupilot")
    ap.add_argument("--boots", type=int, default=3)
    ap.add_argument("--load", type=int, default=0, help="busy loops running beside")
    args = ap.parse_args()
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.load)]
    try:
        print("| autopilot | target | boot | end | takeoff s | leg s | arm-disarm s |")
        print("|---|---|---|---|---|---|---|")
        rows: dict[tuple[str, str], list[dict[str, float]]] = {}
        for kind in args.kinds.split(","):
            why = real.available(kind)  # type: ignore[arg-type]
            if why:
                print(f"| {kind} | real | skipped: {why} |")
            targets = ("sim",) if why else ("real", "sim")
            for target in targets:
                rows[(kind, target)] = flights(kind, target, args.boots)
        print()
        print("| autopilot | target | end | phase | min | mean | max |")
        print("|---|---|---|---|---|---|---|")
        for (kind, target), fl in rows.items():
            for end in ("rtl", "land"):
                for p in PHASES:
                    vals = [f[p] for f in fl if f["end"] == end and f[p] is not None]
                    if vals:
                        print(
                            f"| {kind} | {target} | {end} | {p} | {min(vals):.2f} | "
                            f"{statistics.mean(vals):.2f} | {max(vals):.2f} |"
                        )
    finally:
        for b in burners:
            b.kill()


if __name__ == "__main__":
    main()
