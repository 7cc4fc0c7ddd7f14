"""Flight-time estimate against the flown time, on the real SITLs and on the bundled vehicle.

    python benchmarks/bench_flight_time.py [--fields fig5_nine,scenario1] [--targets ...]

Each run is `gcs-plan upload FIELD --sitl TARGET --no-live` in a fresh process, as a user types it;
flight.json gives the airborne time the vehicle reported (its landed state, vehicle seconds) and
the model's estimate with the parameters read from the vehicle. Target: |error| <= 10 % on every
flight. Real SITLs are found as the tests find them (PX4_SITL_DIR / ARDUPILOT_SITL_BIN, else
../shared/sitl); a target whose build is absent is skipped with the reason.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "sitl"
TARGETS = {
    "px4 SIH": ["--sitl", "px4"],
    "ArduCopter SITL": ["--sitl", "ardupilot"],
    "bundled px4": ["--sitl", "--autopilot", "px4"],
    "bundled ardupilot": ["--sitl", "--autopilot", "ardupilot"],
}


def env() -> dict[str, str]:
    e = dict(os.environ)
    if "PX4_SITL_DIR" not in e and (SHARED / "px4" / "bin" / "px4").is_file():
        e["PX4_SITL_DIR"] = str(SHARED / "px4")
    if "ARDUPILOT_SITL_BIN" not in e and (SHARED / "ardupilot" / "arducopter").is_file():
        e["ARDUPILOT_SITL_BIN"] = str(SHARED / "ardupilot" / "arducopter")
    return e


def fly(field: str, args: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rec"
        cmd = [sys.executable, "-m", "gcs_planner", "upload", str(ROOT / "missions" / f"{field}.geojson")]
        cmd += [*args, "--no-live", "-o", str(out)]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True, env=env(), timeout=3600)
        wall = time.perf_counter() - t0
        if res.returncode != 0 or not (out / "flight.json").exists():
            tail = (res.stdout + res.stderr).strip().splitlines()[-3:]
            return {"error": " / ".join(tail), "wall_s": wall}
        flight = json.loads((out / "flight.json").read_text())
        upload = json.loads((out / "upload.json").read_text())
        return {**flight, "wall_s": wall, "limits": upload.get("vehicle_limits", {}).get("source")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fields", default="fig5_nine,scenario1")
    ap.add_argument("--targets", default=",".join(TARGETS))
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from sitl import real

    os.environ.update(env())
    rows, worst = [], 0.0
    print("| target | field | airborne flown s | planned s | error % | arm-disarm flown / planned s | "
          "checkpoints | wall s | parameters |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for target in a.targets.split(","):
        kind = {"px4 SIH": "px4", "ArduCopter SITL": "ardupilot"}.get(target)
        why = real.available(kind) if kind else None  # type: ignore[arg-type]
        for field in a.fields.split(","):
            if why:
                print(f"| {target} | {field} | skipped: {why} | | | | | | |")
                continue
            r = fly(field, TARGETS[target])
            if "error" in r:
                print(f"| {target} | {field} | FAILED: {r['error']} | | | | | {r['wall_s']:.0f} | |")
                continue
            err = r["time_error_pct"]
            worst = max(worst, abs(err))
            rows.append(r)
            print(
                f"| {target} | {field} | {r['airborne_time_s']} | {r['planned_time_s']} | {err:+.1f} | "
                f"{r['arm_to_disarm_s']} / {r['planned_arm_to_disarm_s']} | "
                f"{r['checkpoints_reached']}/{r['checkpoints_total']} | {r['wall_s']:.0f} | {r['limits']} |",
                flush=True,
            )
    verdict = "MET" if rows and worst <= 10.0 else "NOT MET"
    print(f"\nworst |error| {worst:.1f} % over {len(rows)} flights (target <= 10 %: {verdict})")


if __name__ == "__main__":
    main()
