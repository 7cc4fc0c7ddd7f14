"""Input validation: a bad matrix must fail loudly with one line, never produce a silent nonsense route."""

from __future__ import annotations

import operator

import numpy as np
from numba import njit

from gcs_planner.errors import OptionError

SYMMETRY_RTOL = 1e-9


def _index(value: object, name: str, n: int) -> int:
    if isinstance(value, bool):
        raise OptionError(f"route {name} must be an integer index, got {value!r}")
    try:
        idx = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise OptionError(f"route {name} must be an integer index, got {value!r}") from None
    if not 0 <= idx < n:
        raise OptionError(f"route {name} index {idx} is out of range for {n} points")
    return idx


def checked_matrix(dist: object, start: object, finish: object) -> tuple[np.ndarray, int, int]:
    """Return a C-contiguous float64 copy, exactly symmetrised, so kernels never see two dtypes or a skew."""
    try:
        d = np.asarray(dist, dtype=np.float64)
    except (TypeError, ValueError):
        raise OptionError("route distance matrix is not numeric") from None
    if d.ndim != 2:
        raise OptionError(f"route distance matrix must be 2-D, got {d.ndim}-D")
    n, m = d.shape
    if n != m:
        raise OptionError(f"route distance matrix must be square, got {n}x{m}")
    if n == 0:
        raise OptionError("route distance matrix is empty")
    out = np.empty((n, n))
    status, i, j = _symmetrised(np.ascontiguousarray(d), out, SYMMETRY_RTOL)
    if status == 1:
        raise OptionError("route distance matrix contains NaN or infinite values")
    if status == 2:
        raise OptionError("route distance matrix contains negative distances")
    if status == 3:
        raise OptionError(
            f"route distance matrix is not symmetric: d[{i},{j}]={d[i, j]} vs d[{j},{i}]={d[j, i]}"
        )
    s = _index(start, "start", n)
    f = _index(finish, "finish", n)
    return out, s, f


@njit(cache=True)
def _symmetrised(d, out, rtol):
    """One pass over the pairs (no n x n temporaries: 3000 nodes are 72 MB a matrix): status 1 if
    not finite, 2 if negative, 3 (and the pair) if |d_ij - d_ji| exceeds rtol of the larger (floored
    at 1e-6 of the matrix's largest, or of 1), else 0 with `out` the symmetric mean, zero diagonal."""
    n = d.shape[0]
    big = 0.0
    for i in range(n):
        for j in range(n):
            v = d[i, j]
            if not np.isfinite(v):
                return 1, i, j
            if v < 0:
                return 2, i, j
            if v > big:
                big = v
    floor = max(big, 1.0) * 1e-6
    for i in range(n):
        out[i, i] = 0.0
        for j in range(i + 1, n):
            a = d[i, j]
            b = d[j, i]
            if abs(a - b) > rtol * max(max(a, b), floor):
                return 3, i, j
            m = 0.5 * (a + b)
            out[i, j] = m
            out[j, i] = m
    return 0, 0, 0
