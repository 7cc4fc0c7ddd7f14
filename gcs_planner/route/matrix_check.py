"""Input validation: a bad matrix must fail loudly with one line, never produce a silent nonsense route."""

from __future__ import annotations

import operator

import numpy as np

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
        d = np.array(dist, dtype=np.float64)
    except (TypeError, ValueError):
        raise OptionError("route distance matrix is not numeric") from None
    if d.ndim != 2:
        raise OptionError(f"route distance matrix must be 2-D, got {d.ndim}-D")
    n, m = d.shape
    if n != m:
        raise OptionError(f"route distance matrix must be square, got {n}x{m}")
    if n == 0:
        raise OptionError("route distance matrix is empty")
    if not np.all(np.isfinite(d)):
        raise OptionError("route distance matrix contains NaN or infinite values")
    if np.any(d < 0):
        raise OptionError("route distance matrix contains negative distances")
    gap = np.abs(d - d.T)
    scale = np.maximum(np.abs(d), np.abs(d.T))
    tol = SYMMETRY_RTOL * np.maximum(scale, max(float(scale.max(initial=0.0)), 1.0) * 1e-6)
    if np.any(gap > tol):
        i, j = np.unravel_index(int(np.argmax(gap - tol)), gap.shape)
        raise OptionError(
            f"route distance matrix is not symmetric: d[{i},{j}]={d[i, j]} vs d[{j},{i}]={d[j, i]}"
        )
    s = _index(start, "start", n)
    f = _index(finish, "finish", n)
    d = np.ascontiguousarray(0.5 * (d + d.T))
    np.fill_diagonal(d, 0.0)
    return d, s, f
