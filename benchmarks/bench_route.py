"""Route planner benchmark: memetic GA vs the paper's plain GA vs LKH-3 (elkai), TSPLIB and random.

    python benchmarks/bench_route.py [--quick] [--instances eil51 kroA100 ...] [--seeds 3]

Gaps are against the proven optimum (TSPLIB) or the LKH-3 length (random, open paths).  Open paths
(start 0, finish n-1) use the LKH-3 reference of a dummy node at distance 0 to start and finish and
a large distance to the rest.  The table goes to stdout and benchmarks/route_results.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tsplib import euc2d_matrix, load, tsplib_dir

from gcs_planner.route import RouteOptions, paper_ga, solve_route
from gcs_planner.route.paper_ga import PAPER_OPTIONS

OPTIMUM = {
    "eil51": 426, "berlin52": 7542, "st70": 675, "kroA100": 21282, "ch150": 6528, "kroA200": 29368,
    "a280": 2579, "lin318": 42029, "pcb442": 50778, "rat783": 8806, "pr1002": 259045,
}  # fmt: skip
SMALL = ["eil51", "berlin52", "st70", "kroA100", "ch150"]
MEDIUM = ["kroA200", "a280", "lin318", "pcb442"]
LARGE = ["rat783", "pr1002"]
RANDOM = [200, 500, 1000]
OPEN = ["eil51", "kroA100", "pcb442", "pr1002", "rand1000"]
TARGETS = {"small": (0.5, 1.0, 1.0), "medium": (1.5, None, 5.0), "large": (3.0, 3.0, 20.0)}
PAPER_CAP_S = 1.0


@dataclass
class Row:
    name: str
    kind: str
    n: int
    reference: float
    ref_label: str
    rp_lengths: list[float]
    rp_seconds: list[float]
    paper_length: float
    paper_seconds: float
    lkh_length: float
    lkh_seconds: float

    def gap(self, length: float) -> float:
        return 100.0 * (length / self.reference - 1.0)

    @property
    def rp_gaps(self) -> list[float]:
        return [self.gap(x) for x in self.rp_lengths]


def random_instance(n: int, seed: int = 12345) -> np.ndarray:
    return euc2d_matrix(np.random.default_rng(seed + n).random((n, 2)) * 100_000.0)


def open_matrix(d: np.ndarray, start: int, finish: int) -> np.ndarray:
    n = len(d)
    e = np.full((n + 1, n + 1), 100.0 * float(d.max()) + 1.0)
    e[:n, :n] = d
    e[n, n] = 0.0
    e[n, [start, finish]] = e[[start, finish], n] = 0.0
    return e


def lkh(d: np.ndarray, runs: int) -> tuple[float, float]:
    import elkai

    t0 = time.perf_counter()
    tour = elkai.DistanceMatrix(np.rint(d).astype(np.int64).tolist()).solve_tsp(runs=runs)
    seconds = time.perf_counter() - t0
    return float(sum(d[tour[i], tour[i + 1]] for i in range(len(tour) - 1))), seconds


def run(name: str, kind: str, d: np.ndarray, start: int, finish: int, seeds: int, ref: float | None,
        lkh_runs: int) -> Row:  # fmt: skip
    lengths, seconds = [], []
    for seed in range(seeds):
        t0 = time.perf_counter()
        r = solve_route(d, start, finish, RouteOptions(seed=seed))
        seconds.append(time.perf_counter() - t0)
        lengths.append(r.length)
    cap = max(PAPER_CAP_S, statistics.mean(seconds))
    t0 = time.perf_counter()
    base = paper_ga(d, start, finish, replace(PAPER_OPTIONS, time_limit_s=cap))
    paper_seconds = time.perf_counter() - t0
    if start == finish:
        lkh_len, lkh_s = lkh(d, lkh_runs)
    else:
        lkh_len, lkh_s = lkh(open_matrix(d, start, finish), lkh_runs)
    label = "optimum" if ref is not None else "LKH-3"
    return Row(name, kind, len(d), ref if ref is not None else lkh_len, label, lengths, seconds, base.length,
               paper_seconds, lkh_len, lkh_s)  # fmt: skip


def cold_start() -> tuple[float, float, float, float]:
    """(process wall s, in-process import+first solve s) with an empty and then a warm numba cache."""
    code = (
        "import time; t=time.perf_counter(); import numpy as np; from gcs_planner.route import solve_route; "
        "p=np.random.default_rng(0).random((40,2)); d=np.sqrt(((p[:,None]-p[None])**2).sum(-1)); "
        "solve_route(d,0,0); solve_route(d,0,39); print(time.perf_counter()-t)"
    )
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            t0 = time.perf_counter()
            res = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            out += [time.perf_counter() - t0, float(res.stdout.strip())]
    return out[0], out[1], out[2], out[3]


def table(rows: list[Row], seeds: int) -> str:
    head = (
        f"| instance | n | reference | RP mean | RP gap % mean / max | RP s mean | paper GA | paper gap % "
        f"| paper s | LKH-3 | LKH gap % | LKH s |\n|{'---|' * 12}"
    )
    lines = [head]
    for r in rows:
        gaps = r.rp_gaps
        lines.append(
            f"| {r.name} | {r.n} | {r.reference:.0f} ({r.ref_label}) | {statistics.mean(r.rp_lengths):.1f} "
            f"| {statistics.mean(gaps):.2f} / {max(gaps):.2f} | {statistics.mean(r.rp_seconds):.2f} "
            f"| {r.paper_length:.0f} | {r.gap(r.paper_length):.1f} | {r.paper_seconds:.2f} "
            f"| {r.lkh_length:.0f} | {r.gap(r.lkh_length):.2f} | {r.lkh_seconds:.2f} |"
        )
    return "\n".join(lines)


def verdicts(rows: list[Row], open_rows: list[Row]) -> list[str]:
    groups = {"small": SMALL, "medium": MEDIUM, "large": [*LARGE, "rand1000"]}
    out = []
    for group, names in groups.items():
        mean_t, max_t, secs_t = TARGETS[group]
        chosen = [r for r in rows if r.name in names]
        if not chosen:
            continue
        gaps = [g for r in chosen for g in r.rp_gaps]
        secs = [s for r in chosen for s in r.rp_seconds]
        ok_mean = all(statistics.mean(r.rp_gaps) <= mean_t for r in chosen) if group == "large" else (
            statistics.mean(gaps) <= mean_t)  # fmt: skip
        ok_max = max_t is None or max(gaps) <= max_t
        ok_time = max(secs) <= secs_t
        verdict = "MET" if ok_mean and ok_max and ok_time else "NOT MET"
        out.append(
            f"{group} ({', '.join(r.name for r in chosen)}): mean gap {statistics.mean(gaps):.2f}% "
            f"(target {mean_t}%), max gap {max(gaps):.2f}%"
            + (f" (target {max_t}%)" if max_t is not None else "")
            + f", max time {max(secs):.2f}s (target {secs_t}s): {verdict}"
        )
    if open_rows:
        worst = max(max(r.rp_gaps) for r in open_rows)
        closed = {r.name: statistics.mean(r.rp_gaps) for r in rows}
        pairs = [
            f"{r.name} open {statistics.mean(r.rp_gaps):.2f}% vs closed {closed.get(r.name, np.nan):.2f}%"
            for r in open_rows
        ]
        out.append(f"open paths vs LKH-3 dummy-node reference: worst gap {worst:.2f}%; " + "; ".join(pairs))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick", action="store_true", help="one seed; small and medium TSPLIB, random 200, two open rows"
    )
    ap.add_argument("--instances", nargs="*", help="TSPLIB names and/or rand<N>")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--lkh-runs", type=int, default=1)
    ap.add_argument("--output", default=str(Path(__file__).resolve().parent / "route_results.md"))
    ap.add_argument("--no-cold-start", action="store_true")
    args = ap.parse_args()
    seeds = 1 if args.quick else args.seeds
    if args.instances:
        names = args.instances
        open_names = [x for x in OPEN if x in names]
    elif args.quick:
        names = [*SMALL, *MEDIUM, "rand200"]
        open_names = ["eil51", "kroA100"]
    else:
        names = [*SMALL, *MEDIUM, *LARGE, *(f"rand{n}" for n in RANDOM)]
        open_names = OPEN
    data_dir = tsplib_dir()
    warm = random_instance(60)
    solve_route(warm, 0, 0)
    solve_route(warm, 0, 59)
    paper_ga(warm, 0, 59, RouteOptions(population=20, group_size=4, max_generations=5))

    def matrix(name: str) -> tuple[np.ndarray, float | None]:
        if name.startswith("rand"):
            return random_instance(int(name[4:])), None
        return load(name), float(OPTIMUM[name])

    rows, open_rows = [], []
    for name in names:
        if not name.startswith("rand") and not (data_dir / f"{name}.tsp").exists():
            print(f"skip {name}: not in {data_dir}")
            continue
        d, ref = matrix(name)
        rows.append(run(name, "closed", d, 0, 0, seeds, ref, args.lkh_runs))
        print(table(rows[-1:], seeds).splitlines()[-1], flush=True)
    for name in open_names:
        if not name.startswith("rand") and not (data_dir / f"{name}.tsp").exists():
            continue
        d, _ = matrix(name)
        open_rows.append(run(name, "open", d, 0, len(d) - 1, seeds, None, args.lkh_runs))
        print(table(open_rows[-1:], seeds).splitlines()[-1], flush=True)

    report = [
        "# Route planner benchmark",
        "",
        f"Machine: {os.cpu_count()} cores (shared).  RP = `solve_route` with default `RouteOptions(seed=s)`, "
        f"seeds 0..{seeds - 1} (mean of lengths, mean and max of gaps, mean seconds).  Paper GA = `paper_ga` "
        f"(population 200, groups of 4, swap/flip/slide + 10 % single-point crossover, no local search, "
        f"random start, stop after 2000 stall generations) time-limited to max({PAPER_CAP_S:.0f} s, "
        "RP mean seconds), seed 0.  "
        f"LKH-3 = elkai `solve_tsp(runs={args.lkh_runs})` on the same integer matrix.  "
        "Distances are TSPLIB EUC_2D nint; "
        "random instances are uniform in a 100 km square (nint metres), reference = LKH-3.",
        "",
        "## Closed tours",
        "",
        table(rows, seeds),
        "",
    ]
    if open_rows:
        report += [
            "## Open paths (start 0, finish n-1; reference = LKH-3 on the dummy-node closed transformation)",
            "",
            table(open_rows, seeds),
            "",
        ]
    if not args.no_cold_start:
        cold_wall, cold_in, warm_wall, warm_in = cold_start()
        report += [
            "## Cold start (fresh process: import gcs_planner.route + closed and open solve on 40 points)",
            "",
            f"- empty numba cache (compiles): process {cold_wall:.2f} s, in-process {cold_in:.2f} s",
            f"- warm numba cache: process {warm_wall:.2f} s, in-process {warm_in:.2f} s",
            "",
        ]
    report += ["## Targets", "", *(f"- {line}" for line in verdicts(rows, open_rows)), ""]
    text = "\n".join(report)
    print()
    print(text)
    Path(args.output).write_text(text)


if __name__ == "__main__":
    main()
