"""Coverage loss from the lens (intersection) area of the target and attainable coverage circles.

The paper's Eq. 3.0 is garbled (it reads (C_target - C_loss) / C_target); what it means, and what
its worked example computes, is the share of the target circle that the photo taken from P_adj
misses: CL% = 100 * (1 - C_effective / C_target), C_effective being the lens area of Eq. 3.1.
For R = 2, d = 2 that gives C_effective = 4.913 and CL = 60.9 %; the paper prints 60.7 % because it
rounds C_target to 12.5 instead of 4 pi = 12.566.
"""

from __future__ import annotations

import numpy as np


def lens_area(
    r_target: np.ndarray | float, r_attained: np.ndarray | float, d: np.ndarray | float
) -> np.ndarray:
    """Area of the intersection of two circles with radii R, r and centre distance d (Eq. 3.1).

    Correct in every case: d = 0, one circle inside the other, tangent, disjoint, unequal radii.
    """
    big_r, r, d = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (r_target, r_attained, d)))
    out = np.zeros(big_r.shape)
    inside = d <= np.abs(big_r - r)
    out[inside] = np.pi * np.minimum(big_r, r)[inside] ** 2
    part = ~inside & (d < big_r + r)
    if np.any(part):
        rr, bb, dd = r[part], big_r[part], d[part]
        c1 = np.clip((dd**2 + rr**2 - bb**2) / (2 * dd * rr), -1.0, 1.0)
        c2 = np.clip((dd**2 + bb**2 - rr**2) / (2 * dd * bb), -1.0, 1.0)
        kite = (-dd + rr + bb) * (dd + rr - bb) * (dd - rr + bb) * (dd + rr + bb)
        out[part] = rr**2 * np.arccos(c1) + bb**2 * np.arccos(c2) - 0.5 * np.sqrt(np.maximum(kite, 0.0))
    return out


def coverage_loss_pct(
    r_target: np.ndarray | float, d: np.ndarray | float, r_attained: np.ndarray | float | None = None
) -> np.ndarray:
    """CL% of a checkpoint photographed from d metres away; the attainable circle defaults to R."""
    r_att = r_target if r_attained is None else r_attained
    target = np.pi * np.asarray(r_target, dtype=float) ** 2
    return 100.0 * (1.0 - lens_area(r_target, r_att, d) / target)
