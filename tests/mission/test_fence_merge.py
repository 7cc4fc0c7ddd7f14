"""The geofence's merge rounds keep each zone's best pair from round to round (a zone whose five
nearest did not change is not priced again); the fence must be the one the plain rounds give, every
pair priced afresh each round (written out below), on fields that need many merges."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.field.frame import Frame
from gcs_planner.mission import fence
from gcs_planner.mission.fence import FENCE_CLEARANCE_M, _merged, _over, _total, fit_fence

HOME = (2.8167, 101.5012)
FRAME = Frame(*HOME)


def ll(xy: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((float(a), float(b)) for a, b in FRAME.latlon(np.asarray(xy, dtype=float)))


def plain_rounds(zones, fixed, store, shapes, line):
    """Each round: every zone against each of its 5 nearest, the most items saved, the first such
    in zone order; the two replaced by their merge."""
    while _over(_total(zones, fixed), store) and len(zones) > 1:
        centres = np.array([z.centre() for z in zones])
        nearest = np.argsort(
            np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1)), axis=1
        )
        best = None
        for a in range(len(zones)):
            for b in nearest[a, 1:6].tolist():
                need = min(FENCE_CLEARANCE_M, min(zones[a].gap_m, zones[b].gap_m))
                m = _merged(zones[a], zones[b], shapes, line, need)
                if m is None:
                    continue
                saved = zones[a].cost()[0] + zones[b].cost()[0] - m.cost()[0]
                if saved > 0 and (best is None or saved > best[0]):
                    best = (saved, a, b, m)
        if best is None:
            break
        _, a, b, m = best
        zones = [z for k, z in enumerate(zones) if k not in (a, b)] + [m]
    return zones


def field(seed: int, n: int) -> tuple[list[tuple[tuple[float, float], ...]], list[str], np.ndarray]:
    """n obstacles (squares and 12-gons, 2-9 m) scattered over 300 m x 300 m, a zigzag path."""
    rng = np.random.default_rng(seed)
    rings = []
    for k in range(n):
        cx, cy = rng.uniform(-150, 150, 2)
        r = rng.uniform(2, 9)
        sides = 4 if k % 2 else 12
        ang = np.linspace(0, 2 * np.pi, sides, endpoint=False) + rng.uniform(0, np.pi)
        rings.append(ll(np.column_stack([cx + r * np.cos(ang), cy + r * np.sin(ang)])))
    path = np.column_stack([np.linspace(-160, 160, 9), np.where(np.arange(9) % 2, 160.0, -160.0)])
    return rings, [f"o{k}" for k in range(n)], path


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(40, 90), dialect=st.sampled_from(["px4", "ardupilot"]))
def test_merging_keeps_the_fence_of_the_plain_rounds(seed, n, dialect) -> None:
    rings, names, path = field(seed, n)
    got = fit_fence(None, rings, names, ll(path), HOME, dialect)
    kept = fence._merge_neighbours
    fence._field_shapes.cache_clear()
    try:
        fence._merge_neighbours = plain_rounds
        want = fit_fence(None, rings, names, ll(path), HOME, dialect)
    finally:
        fence._merge_neighbours = kept
    assert got == want


def test_the_fields_above_need_merges() -> None:
    """Without merging (the rounds stopped at once) these fields do not fit: the test above
    compares real merge rounds."""
    rings, names, path = field(1, 80)
    calls = []

    def count(zones, fixed, store, shapes, line):
        calls.append(len(zones))
        return plain_rounds(zones, fixed, store, shapes, line)

    kept = fence._merge_neighbours
    try:
        fence._merge_neighbours = count
        plan = fit_fence(None, rings, names, ll(path), HOME, "px4")
    finally:
        fence._merge_neighbours = kept
    assert calls and len(plan.zones) < calls[0] and not plan.omitted
