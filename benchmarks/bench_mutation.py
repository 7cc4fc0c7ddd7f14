"""Mutation testing of the rooms that keep a drone out of a tree: kill rate per module.

    pip install -e ".[mutation]" && python benchmarks/bench_mutation.py [--modules a,b] [-j 2] [-w 4]

Each module is mutated by cosmic-ray in a fresh clone of HEAD (the working tree is never
touched), and every mutant runs the tests that guard that module. A mutant the tests do not kill
either changes nothing a program could observe (equivalent: argued below, automatically where the
argument is mechanical) or is a gap in the tests, listed with its diff. Target: at least 90 % of
the non-equivalent mutants killed in each module.

Equivalent by construction (recognised from the source, not from the outcome):
- a mutation inside a type annotation (every module has `from __future__ import annotations`, so
  annotations are never evaluated);
- `==` -> `is` and `!=` -> `is not` on the small ints and literal strings these modules compare
  (CPython keeps one object for each, so the two spell the same test);
- `@dataclass(frozen=True)` -> `frozen=False` (nothing assigns to those objects).
Further equivalent mutants are argued one by one in ARGUED (module, a piece of source holding the
mutated spot, operator).

`-j` mutates modules side by side; `-w N` (`--workers`) runs N mutants of each module at once: the
session is split round-robin into N session files, each run by its own `cosmic-ray exec` in its own
clone (cosmic-ray mutates the file in place, so two mutants never share a checkout), and the N
results are read back as one. Worth it for guards that mostly wait (fly.py's tests wait on the fake
vehicle: 39 s wall, 3 s CPU a run); CPU-bound guards gain little on 2 cores. `--lines 248,250`
runs only the mutants that start on those lines of the module (a survivor run again after its test).
"""

from __future__ import annotations

import argparse
import ast
import json
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# module -> the tests that guard it (run for every mutant, -x: the first failure kills it)
V, M, P, F = "tests/vehicle/", "tests/mission/", "tests/plan/", "tests/field/"
MODULES: dict[str, list[str]] = {
    "gcs_planner/plan/safety.py": [P + "test_safety.py", P + "test_uncoverable.py"],
    "gcs_planner/vehicle/stored.py": [
        V + "test_stored.py",
        V + "test_transfer.py",
        V + "test_transfer_units.py",
    ],
    "gcs_planner/vehicle/transfer.py": [V + "test_transfer.py", V + "test_transfer_units.py"],
    "gcs_planner/mission/fence.py": [
        M + "test_fence_store.py",
        M + "test_fence.py",
        M + "test_build.py",
        M + "test_fence_field.py",
        M + "test_fence_merge.py",
    ],
    "gcs_planner/mission/build.py": [
        M + "test_build_items.py",
        M + "test_build.py",
        M + "test_end_actions.py",
        M + "test_formats.py",
    ],
    "gcs_planner/vehicle/fly.py": [V + "test_fly.py"],
    "gcs_planner/vehicle/flight_report.py": [V + "test_transfer_units.py"],
    "gcs_planner/mission/qgc_plan.py": [
        M + "test_plan_reader.py",
        M + "test_formats.py",
        M + "test_mavsdk_import.py",
    ],
    "gcs_planner/mission/waypoints.py": [
        M + "test_waypoints_reader.py",
        M + "test_formats.py",
        M + "test_export_readback.py",
    ],
    "gcs_planner/mission/kml.py": [M + "test_export_readback.py", M + "test_formats.py"],
    "gcs_planner/mission/route_geojson.py": [
        M + "test_route_geojson.py",
        M + "test_export_readback.py",
        M + "test_formats.py",
    ],
    "gcs_planner/mission/export.py": [
        M + "test_export_paths.py",
        M + "test_formats.py",
        M + "test_export_readback.py",
    ],
    "gcs_planner/field/geojson.py": [F + "test_error_prefix.py", "tests/cli/test_bad_input_cli.py"],
}
# module -> the functions mutated (the room's own code; None: the whole module). fly.py's rooms are
# the abort commands, their confirmation, the link-loss accounting and what makes a flight completed
# (its mission's end reached, else the failsafe named); flight_report.py's the missed line; geojson.py's
# the error messages that name a feature. fence.py's: what decides that every obstacle is held, off
# the path, in a store that fits (fit_fence, its candidate and merged zones, the store formula, the
# module's store sizes and clearances as None); left out for time: the order of the coarsening steps
# (`_coarsened`), the zones' own cost and total, and `zone_ring` (the circles drawn as rings).
# build.py's: the items and end actions and the fence and rally items; left out for time: the checks
# of a malformed GeoRoute (`_check_route`, a planner bug) and the warning lines (`*_notes`).
ONLY: dict[str, tuple[str | None, ...]] = {
    "gcs_planner/vehicle/fly.py": (
        "_mode_is",
        "_set_mode",
        "_abort",
        "_link",
        "close_open_loss",
        "mission_ended",
        "landed_early",
    ),
    "gcs_planner/vehicle/flight_report.py": ("missed_note", "_missed", "_closest"),
    "gcs_planner/mission/fence.py": (
        None,
        "fence_cost",
        "fits",
        "_circle_zone",
        "_candidates",
        "_merged",
        "_merge_neighbours",
        "coarse",
        "fit_fence",
        "xy",
    ),
    "gcs_planner/mission/build.py": (
        "build_mission",
        "nav",
        "do",
        "waypoint_hold_s",
        "mission_items_fence",
        "mission_items_rally",
        "_same_point",
    ),
    "gcs_planner/field/geojson.py": ("describe", "_position", "_radius", "_check_names", "_check_duplicates"),
}

# (module, a substring of the mutated source line, operator) -> why the mutant is equivalent
SAFETY, STORED = "gcs_planner/plan/safety.py", "gcs_planner/vehicle/stored.py"
TRANSFER, FLY = "gcs_planner/vehicle/transfer.py", "gcs_planner/vehicle/fly.py"
REPORT = "gcs_planner/vehicle/flight_report.py"
GEOJSON, FENCE = "gcs_planner/field/geojson.py", "gcs_planner/mission/fence.py"
BUILD = "gcs_planner/mission/build.py"
WAYPOINTS = "gcs_planner/mission/waypoints.py"
QGC = "gcs_planner/mission/qgc_plan.py"
EXPORT = "gcs_planner/mission/export.py"
SEQ = "a seq from enumerate is never negative: <= 0 is == 0"
MOD_T0 = "x - t0 equals x % t0 for monotonic readings t0 <= x < 2 t0 (t0: when the watch began)"
ONLY_AP = "of the two dialects only 'ardupilot' is <= 'ardupilot' ('px4' sorts after it)"
LAST_TRY = "the last try raises (attempt == attempts): a larger bound of the loop is never reached"
TIMEOUT = (
    "a default timeout moved by a second changes only when a silent vehicle is given up; the tests "
    "drive every timeout through timeout_s"
)
FLOAT_EDGE = "< / <= (or > / >=) differ only where a float distance equals the limit exactly"
SAME_LENGTH = (
    "the two sequences zipped are one projection of the other, one row each: zip's length check never fires"
)
SWAP_HINT = (
    "reached only out of range: a latitude within [-90, 90] means a longitude past 180, so "
    "`and abs(lon) <= 90` is false whatever the latitude test says at or below 90"
)
ARGUED: dict[tuple[str, str, str], str] = {
    (SAFETY, "if dist[k] <= 0.0", "LtE_Eq"): "a distance is never negative: <= 0 and == 0 are one test",
    (SAFETY, "elif dist[k] < safety_margin_m - MARGIN_TOLERANCE_M", "Lt_LtE"): FLOAT_EDGE,
    (SAFETY, "<= margin + MARGIN_TOLERANCE_M for o in obstacles", "LtE_Lt"): FLOAT_EDGE,
    (SAFETY, "(visit_xy - xy[i])) > 1e-3", "Gt_GtE"): FLOAT_EDGE,
    (SAFETY, "zip(fld.obstacles, obstacles, strict=True", "ReplaceTrueWithFalse"): SAME_LENGTH,
    (SAFETY, "zip(at, flown, strict=True", "ReplaceTrueWithFalse"): SAME_LENGTH,
    (SAFETY, "line = LineString(xy) if len(xy) > 1", "Gt_"): "a GeoRoute path has two vertices at least "
    "(start and finish): the Point branch never runs (> 2 is killed by the two-vertex test)",
    (SAFETY, "Point(xy[0])", "NumberReplacer"): "the Point branch never runs (path of two vertices at least)",
    (SAFETY, "if len(xy) > 1 else", "NumberReplacer"): "> 0 on a path of two vertices at least is > 1",
    (SAFETY, "frame = Frame(fld.start.lat, fld.start.lon, 0.0)", "NumberReplacer"): "the frame's origin "
    "height moves every projected point by far less than a millimetre within 20 km",
    (SAFETY, "            break", "ReplaceBreakWithContinue"): "no segment: the loop body does nothing "
    "else after it, so break and continue both end it with nothing found",
    (SAFETY, "pt = Point(frame.xy(cp.lat, cp.lon)[0])", "NumberReplacer"): "frame.xy of one point is one "
    "row: [0] and [-1] are the same row",
    (STORED, 'dialect == "ardupilot" and w["mission_type"]', "Eq_LtE"): "of the two dialects only "
    "'ardupilot' is <= 'ardupilot' ('px4' sorts after it)",
    (TRANSFER, "range(1, attempts + 1)", "Add_LShift"): LAST_TRY,
    (TRANSFER, "range(1, STEP_ATTEMPTS + 1)", "Add_LShift"): LAST_TRY,
    (TRANSFER, "range(1, STEP_ATTEMPTS + 1)", "Add_BitOr"): "4 | 1 is 4 + 1",
    (TRANSFER, "range(1, STEP_ATTEMPTS + 1)", "Add_BitXor"): "4 ^ 1 is 4 + 1",
    (TRANSFER, "attempts + 1)", "NumberReplacer"): LAST_TRY,
    (TRANSFER, "STEP_ATTEMPTS + 1)", "NumberReplacer"): LAST_TRY,
    (TRANSFER, "if len(ver.mismatches) > 1", "Gt_NotEq"): "reached only with a mismatch: len >= 1",
    (TRANSFER, 'if v.autopilot == "ardupilot"', "Eq_LtE"): ONLY_AP,
    (TRANSFER, "if attempt == attempts", "Eq_GtE"): "attempt never exceeds attempts",
    (TRANSFER, "if attempt == STEP_ATTEMPTS", "Eq_GtE"): "attempt never exceeds STEP_ATTEMPTS",
    (TRANSFER, "), 10)", "NumberReplacer"): TIMEOUT,
    (TRANSFER, "timeout_s: float = 60.0", "NumberReplacer"): TIMEOUT,
    (FLY, "since - self.t0", "Sub_Mod"): MOD_T0,
    (FLY, "self.s.lost_since - self.t0", "Sub_Mod"): MOD_T0,
    (FLY, "now - self.s.lost_since", "Sub_Mod"): MOD_T0,
    (FLY, 'if v.autopilot == "ardupilot"', "Eq_LtE"): ONLY_AP,
    (FLY, "(cm >> 24) & 0xFF", "BitAnd_Mod"): "x % 255 is x & 255 for 0 <= x < 255, and no PX4 sub "
    "mode is 255",
    (FLY, 'action == "hold"', "Eq_LtE"): "of rtl, land and hold only 'hold' is <= 'hold'",
    (REPORT, 'c["status"] == "missed"', "Eq_LtE"): "the other statuses, reached and unverified, sort "
    "after missed: <= 'missed' and == 'missed' pick the same checkpoints",
    (FLY, "total > 0 and (current", "Gt_NotEq"): "a mission's item count is never negative: != 0 and > 0 "
    "are one test",
    (FLY, 't.split(":", 1)', "NumberReplacer"): "the first piece of a split is the same for any maxsplit "
    "of 1 or more (maxsplit 0 is killed)",
    (FLY, "not self.s.connected and self.s.lost_since", "ReplaceAndWithOr"): "connected and lost_since "
    "change together (lost: False and a time; back: True and None), so either test alone decides",
    (FENCE, "if c.area > 0 else 0.0", ""): "the zone is max(h, r): r, the area radius of the bounding "
    "circle's polygon, is below h, the farthest obstacle point (on that circle); whatever r becomes at or "
    "below h (0, -1, a smaller root) the zone is h (a larger else value is killed)",
    (FENCE, "len(zones) > 1:", "Gt_"): "with one zone (or none) there is no pair: the loop finds no merge "
    "and breaks",
    (FENCE, "len(zones) > 1:", "NumberReplacer"): "> 0: with one zone there is no pair, the loop finds no "
    "merge and breaks (> 2 is killed by the two crowns beside a full boundary)",
    (FENCE, "isinstance(coarse, Polygon) and coarse.buffer", "ReplaceAndWithOr"): "a polygon grown by "
    "1.05 t and simplified with tolerance t (no point moves more than t) is one polygon and holds the "
    "obstacle: both tests pass, and `or` decides the same",
    (FENCE, "float(ll[0", "NumberReplacer"): "a circle's projected ring is its "
    "centre alone, one row: [0] and [-1] are the same row",
    (FENCE, ".reshape(-1", "NumberReplacer"): "numpy reads any negative size as the one to infer",
    (FENCE, ".reshape(-1", "ReplaceUnaryOperator_USub_Invert"): "~1 is -2: numpy reads any negative "
    "size as the one to infer",
    (FENCE, "nearest[:, 1:6].tolist(), strict=True", "ReplaceTrueWithFalse"): SAME_LENGTH,
    (FENCE, "zip(zones, lls, strict=True", "ReplaceTrueWithFalse"): SAME_LENGTH,
    (FENCE, "2 + 8 * len(z.vertices)", "Add_BitXor"): "8 n has bit 1 clear: 2 ^ 8 n is 2 + 8 n",
    (FENCE, "2 + 8 * len(z.vertices)", "Add_BitOr"): "8 n has bit 1 clear: 2 | 8 n is 2 + 8 n",
    (FENCE, "math.sqrt(c.area / math.pi)", "Div_FloorDiv"): "a smaller r: the zone is max(h, r) = h all "
    "the same (see the argument of this line's condition)",
    (FENCE, ", 0.0)", "NumberReplacer"): "the frame's origin height (the line's only 0.0) moves "
    "every projected point by far less than a millimetre within 20 km",
    (FENCE, "else Point(path_xy[0])", "NumberReplacer"): "the Point branch is a path of one vertex: [0] and "
    "[-1] are the same",
    (FENCE, "t >= 0.05", "GtE_Gt"): FLOAT_EDGE,
    (FENCE, ">= need", "GtE_Gt"): FLOAT_EDGE,
    (FENCE, "len(rect.exterior.coords) == 5", "Eq_LtE"): "a rotated rectangle grown with mitred corners has "
    "4 corners, 5 coordinates closed (a round one, grown from a point, more): never fewer",
    (
        BUILD,
        "def nav(command: int, lat: float, lon: float, z: float, p1=0.0, p2=0.0, p3=0.0, p4=0.0)",
        "NumberReplacer",
    ): "every call of nav passes all four params: its defaults are never used",
    (
        BUILD,
        "            continue",
        "ReplaceContinueWithBreak",
    ): "the only skip that continues late is on the "
    "last vertex (i == last): break ends the loop there just the same",
    (BUILD, 'ardu = autopilot == "ardupilot"', "Eq_LtE"): ONLY_AP,
    (BUILD, 'if autopilot == "ardupilot" else options.hold_s', "Eq_LtE"): ONLY_AP,
    (BUILD, 'options.end if options.end != "auto"', "NotEq_Gt"): "'auto' sorts before land, loiter and rtl: "
    "> 'auto' is != 'auto'",
    (BUILD, 'end == "rtl"', "Eq_GtE"): "of land, loiter and rtl only rtl is >= 'rtl'",
    (BUILD, 'elif end == "land"', "Eq_LtE"): "of land and loiter (rtl is taken above) only land is <= 'land'",
    (BUILD, 'if options.camera == "photo"', "Eq_GtE"): "of none and photo only photo is >= 'photo'",
    (BUILD, "if i == 0 and not visit", "Eq_LtE"): "an index from enumerate is never negative: <= 0 is == 0",
    (BUILD, "if i == last and not visit", "Eq_GtE"): "an index of the path never exceeds its last",
    (BUILD, "current=1 if seq == 0 else 0", "Eq_LtE"): SEQ,
    (BUILD, "current=int(seq == 0)", "Eq_LtE"): SEQ,
    (GEOJSON, "if len(pos) > 2", "Gt_NotEq"): "a position of fewer than 2 values was refused above: "
    "!= 2 is > 2",
    (GEOJSON, "swapped = abs(lat) > 90", "Gt_NotEq"): SWAP_HINT,
    (GEOJSON, "swapped = abs(lat) > 90", "Gt_GtE"): SWAP_HINT,
    (GEOJSON, "swapped = abs(lat) > 90", "NumberReplacer"): SWAP_HINT + " (> 89; > 91 is killed by 90.5)",
    (GEOJSON, "'...' + shown[0]", "NumberReplacer"): "the repr of a str opens and closes with the same "
    "quote: shown[0] is shown[-1] (shown[1] is killed)",
    (GEOJSON, "if first is not cp", "IsNot_NotEq"): "two checkpoints of one name come from two features "
    "(a MultiPoint's points differ by their .k suffix), so they are never equal: `!=` is `is not`",
    (GEOJSON, "if len(checkpoints) < 2", "NumberReplacer"): "< 1: one checkpoint has no pair, so the "
    "search after the early return finds none (< 3 is killed by the duplicate pair)",
    (FLY, "lost = now - since", "Sub_Mod"): "now % since is now - since for monotonic readings since <= "
    "now < 2 since (a loss shorter than the clock's count when it began)",
    (FLY, ") & 0xFF, (", "NumberReplacer"): "& 254 differs from & 255 on odd main modes only: 5 & 254 "
    "is AUTO's 4, but PX4 reports ACRO (5) with sub mode 0, never an abort sub mode (3, 5, 6)",
    (FLY, "res = -1", ""): "the value before a loop that always runs (range(3)) is never read",
    (STORED, 'w["seq"] == 0', "Eq_LtE"): "a seq is never negative: <= 0 is == 0",
    (STORED, 'w["mission_type"] == MISSION_TYPE_MISSION and', "Eq_LtE"): "mission types are 0, 1, 2: "
    "<= 0 is == 0",
    (STORED, 'if w["mission_type"] == MISSION_TYPE_RALLY', "Eq_GtE"): "mission types are 0, 1, 2: "
    ">= 2 is == 2",
    (WAYPOINTS, '"1" if index == 0 else "0"', "Eq_LtE"): "an index from enumerate is never negative: "
    "<= 0 is == 0",
    (WAYPOINTS, "current=1 if seq == 0 else 0", "Eq_LtE"): SEQ,
    (WAYPOINTS, 'if mission.dialect == "ardupilot"', "Eq_LtE"): ONLY_AP,
    (WAYPOINTS, 'if dialect == "ardupilot" else rows[1:]', "Eq_LtE"): ONLY_AP,
    (WAYPOINTS, "            seq=0,", "NumberReplacer"): "the writer numbers the rows by their index "
    "(enumerate): the PX4 home item's own seq is never written",
    (WAYPOINTS, "home = MissionItem(seq=0,", "NumberReplacer"): "the items are renumbered by enumerate "
    "right after: the home item's own seq is never read",
    (QGC, 'if mission.dialect == "ardupilot" and', "Eq_LtE"): ONLY_AP,
    (QGC, 'if dialect == "ardupilot":', "Eq_LtE"): ONLY_AP,
    (QGC, "abs(number) < 2**53", ""): "the bound only picks the text of a whole number (20 or 20.0): at "
    "and beyond 2**52 both read back as the same double in every JSON reader (json, Qt, jsoncpp), and no "
    "shortest float32 text is exactly 2**53 (it has at most 9 significant digits)",
    (EXPORT, 'if names and suffix != ".geojson"', "NotEq_Gt"): "past the writer check the suffix is "
    ".geojson, .kml, .plan or .waypoints: all but .geojson sort after '.geojson', so > is !=",
    (EXPORT, 'if suffix == ".geojson":', "Eq_LtE"): "past the writer check the suffix is .geojson, .kml, "
    ".plan or .waypoints: only .geojson is <= '.geojson'",
    (EXPORT, 'if suffix == ".waypoints"', "Eq_GtE"): "past the format check the suffix is .plan or "
    ".waypoints: only .waypoints is >= '.waypoints'",
    (QGC, "except ValueError as exc:", "ExceptionReplacer"): "json.loads of a str, with parse_int turning "
    "long digit strings into floats, raises only JSONDecodeError (caught above) or RecursionError: no other "
    "ValueError reaches this handler",
}


@dataclass
class Result:
    module: str
    total: int = 0
    killed: int = 0
    equivalent: list[str] = field(default_factory=list)
    survived: list[str] = field(default_factory=list)
    incompetent: int = 0  # the mutant could not run (a timeout of the test run counts as killed)
    seconds: float = 0.0

    @property
    def rate(self) -> float:
        judged = self.total - len(self.equivalent) - self.incompetent
        return 100.0 * self.killed / judged if judged else 100.0


def _annotation_spans(source: str) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    spans = []
    for node in ast.walk(ast.parse(source)):
        ann = []
        if isinstance(node, ast.arg) and node.annotation is not None:
            ann.append(node.annotation)
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.returns is not None:
            ann.append(node.returns)
        elif isinstance(node, ast.AnnAssign):
            ann.append(node.annotation)
        for a in ann:
            spans.append(((a.lineno, a.col_offset), (a.end_lineno or a.lineno, a.end_col_offset or 0)))
    return spans


def _equivalent(module: str, source_lines: list[str], spans, op: str, pos: tuple[int, int]) -> str | None:
    line = source_lines[pos[0] - 1] if 0 < pos[0] <= len(source_lines) else ""
    if any(a <= pos < b for a, b in spans):
        return "inside a type annotation (never evaluated)"
    if op.endswith(("Eq_Is", "NotEq_IsNot")):
        return "== / is on a small int or literal string (one object in CPython)"
    if "ReplaceTrueWithFalse" in op and "frozen=True" in line:
        return "dataclass frozen flag (nothing assigns to the objects)"
    for (mod, text, operator), why in ARGUED.items():  # `text` must hold the mutated spot
        if mod != module or operator not in op:
            continue
        starts = [i for i in range(len(line)) if line.startswith(text, i)]
        if any(a <= pos[1] < a + len(text) for a in starts):
            return why
    return None


def _mechanical(lines: list[str], spans, op: str, pos: tuple[int, int]) -> str | None:
    """The equivalences that hold by construction (annotations, ==/is, frozen), not argued ones."""
    return _equivalent("", lines, spans, op, pos)


def _prune(
    db: Path,
    module: str,
    lines: list[str],
    spans,
    res: Result,
    argued_only: bool,
    at: frozenset[int] = frozenset(),
) -> None:
    """Take out of the session, before anything runs, the mutants equivalent by construction
    (counted as equivalent) and those outside the module's rooms (ONLY: not counted at all).
    Argued mutants do run: an argument holds only for a mutant the tests do not kill. With
    `argued_only`, only the argued mutants run (to check that each argument is still needed); with
    `at`, only the mutants starting on those lines (the others not counted)."""
    only = ONLY.get(module)
    con = sqlite3.connect(db)
    with con:
        rows = con.execute(
            "select job_id, operator_name, start_pos_row, start_pos_col, definition_name from mutation_specs"
        ).fetchall()
        drop = []
        for job, op, row, col, definition in rows:
            if (only is not None and definition not in only) or (at and row not in at):
                drop.append(job)
                continue
            if argued_only:
                argued = _equivalent(module, lines, spans, op, (row, col))
                if not argued or _mechanical(lines, spans, op, (row, col)):
                    drop.append(job)
                continue
            why = _mechanical(lines, spans, op, (row, col))
            if why:
                res.total += 1
                res.equivalent.append(f"{row}: {op}: {why}")
                drop.append(job)
        for job in drop:
            con.execute("delete from mutation_specs where job_id = ?", (job,))
            con.execute("delete from work_items where job_id = ?", (job,))
    con.close()


def _split(db: Path, parts: int) -> list[Path]:
    """The session's pending work items dealt round-robin into `parts` session files."""
    con = sqlite3.connect(db)
    jobs = [j for (j,) in con.execute("select job_id from work_items order by job_id")]
    con.close()
    out = []
    for k in range(parts):
        part = db.with_name(f"{db.stem}-{k}{db.suffix}")
        shutil.copyfile(db, part)
        con = sqlite3.connect(part)
        with con:
            for i, job in enumerate(jobs):
                if i % parts != k:
                    con.execute("delete from mutation_specs where job_id = ?", (job,))
                    con.execute("delete from work_items where job_id = ?", (job,))
        con.close()
        out.append(part)
    return out


def run_module(
    module: str,
    tests: list[str],
    timeout_s: float,
    argued_only: bool = False,
    workers: int = 1,
    at: frozenset[int] = frozenset(),
) -> Result:
    t0 = time.perf_counter()
    res = Result(module)
    with tempfile.TemporaryDirectory(prefix="mutation-") as tmp:
        clone = Path(tmp) / "repo"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        shared = ROOT.parent / "shared"
        if shared.is_dir():  # the tests find the real SITL builds and data beside the checkout
            (Path(tmp) / "shared").symlink_to(shared)
        missing = [t for t in tests if not (clone / t.split("::")[0]).exists()]
        tests = [t for t in tests if t not in missing]
        # -n 0: one process per mutant run (the project's addopts ask pytest-xdist for two workers)
        test_cmd = f"{sys.executable} -m pytest -x -q -p no:cacheprovider -n 0 {' '.join(tests)}"
        cfg = Path(tmp) / "cr.toml"
        cfg.write_text(
            "[cosmic-ray]\n"
            f'module-path = "{module}"\n'
            f"timeout = {timeout_s}\n"
            "excluded-modules = []\n"
            f'test-command = "{test_cmd}"\n\n'
            "[cosmic-ray.distributor]\n"
            'name = "local"\n'
        )
        db = Path(tmp) / "session.sqlite"
        cr = shutil.which("cosmic-ray") or "cosmic-ray"
        subprocess.run([cr, "init", str(cfg), str(db)], cwd=clone, check=True, capture_output=True)
        source = (clone / module).read_text()
        lines = source.splitlines()
        spans = _annotation_spans(source)
        _prune(db, module, lines, spans, res, argued_only, at)
        parts = _split(db, workers) if workers > 1 else [db]
        clones = [clone]
        for k in range(1, len(parts)):  # one checkout per worker: a mutant is written into its clone
            clones.append(Path(tmp) / f"repo-{k}")
            subprocess.run(["git", "clone", "-q", str(clone), str(clones[-1])], check=True)
        with ThreadPoolExecutor(len(parts)) as pool:
            list(
                pool.map(
                    lambda pc: subprocess.run(
                        [cr, "exec", str(cfg), str(pc[0])], cwd=pc[1], check=True, capture_output=True
                    ),
                    zip(parts, clones, strict=True),
                )
            )
        dumped = []
        for part in parts:
            dump = subprocess.run(
                [cr, "dump", str(part)], cwd=clone, check=True, capture_output=True, text=True
            )
            dumped.extend(dump.stdout.splitlines())
        for row in dumped:
            job, outcome = json.loads(row)
            if not outcome:
                continue
            m = job["mutations"][0]
            op, pos = m["operator_name"], tuple(m["start_pos"])
            res.total += 1
            if outcome.get("worker_outcome") not in ("normal", "timeout"):
                res.incompetent += 1
                continue
            why = _equivalent(module, lines, spans, op, pos)  # type: ignore[arg-type]
            if outcome.get("test_outcome") == "killed" or outcome.get("worker_outcome") == "timeout":
                res.killed += 1
            elif why:
                res.equivalent.append(f"{pos[0]}: {op}: {why}")
            else:
                diff = [
                    d
                    for d in (outcome.get("diff") or "").splitlines()
                    if d.startswith("+") and not d.startswith("+++")
                ]
                res.survived.append(f"{pos[0]}: {op}: {diff[0][1:].strip() if diff else ''}")
        if missing:
            res.survived.append(f"(tests missing from this checkout: {', '.join(missing)})")
    res.seconds = time.perf_counter() - t0
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modules", default="", help="comma-separated subset of MODULES (paths)")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="modules mutated at once")
    ap.add_argument("--timeout-s", type=float, default=300.0, help="per mutant test run")
    ap.add_argument(
        "--argued-only",
        action="store_true",
        help="run only the mutants ARGUED calls equivalent (each must survive)",
    )
    ap.add_argument(
        "-w", "--workers", type=int, default=1, help="mutants of one module run at once (own clones)"
    )
    ap.add_argument("--lines", default="", help="only the mutants starting on these lines (comma-separated)")
    a = ap.parse_args()
    at = frozenset(int(n) for n in a.lines.split(",") if n.strip())
    chosen = [m for m in MODULES if not a.modules or m in a.modules.split(",")]
    if shutil.which("cosmic-ray") is None:
        sys.exit('error: cosmic-ray is not installed: pip install -e ".[mutation]"')
    with ThreadPoolExecutor(max(1, a.jobs)) as pool:
        results = list(
            pool.map(lambda m: run_module(m, MODULES[m], a.timeout_s, a.argued_only, a.workers, at), chosen)
        )
    print("| module | mutants | equivalent | killed | survived | kill rate | target 90 % | minutes |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        verdict = "MET" if r.rate >= 90.0 else "NOT MET"
        print(
            f"| {r.module} | {r.total} | {len(r.equivalent)} | {r.killed} | {len(r.survived)} | "
            f"{r.rate:.1f} % | {verdict} | {r.seconds / 60:.1f} |"
        )
    for r in results:
        if r.survived:
            print(f"\nsurviving in {r.module} (each a gap in the tests, or an equivalent mutant to argue):")
            for s in r.survived:
                print(f"  {s}")
        if r.equivalent:
            print(f"\nequivalent in {r.module}: {len(r.equivalent)}")
            kinds: dict[str, int] = {}
            for e in r.equivalent:
                why = e.split(": ", 2)[2]
                kinds[why] = kinds.get(why, 0) + 1
            for why, n in sorted(kinds.items(), key=lambda kv: -kv[1]):
                print(f"  {n} x {why}")


if __name__ == "__main__":
    main()
