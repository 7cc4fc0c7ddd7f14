"""Minimal TSPLIB readers: EUC_2D instances and optimal tours, enough for the route benchmark and tests."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def tsplib_dir() -> Path:
    """`GCS_TSPLIB_DIR` if set, else ../shared/data/tsplib beside the repo."""
    env = os.environ.get("GCS_TSPLIB_DIR")
    return Path(env) if env else (REPO / ".." / "shared" / "data" / "tsplib").resolve()


def _sections(path: Path) -> tuple[dict[str, str], list[str]]:
    header: dict[str, str] = {}
    body: list[str] = []
    in_body = False
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if not line or line == "EOF":
            continue
        if in_body:
            body.append(line)
        elif line.endswith("SECTION"):
            in_body = True
        elif ":" in line:
            key, value = line.split(":", 1)
            header[key.strip().upper()] = value.strip()
    return header, body


def read_euc2d(path: Path) -> np.ndarray:
    """Coordinates (n x 2) of an EUC_2D instance."""
    header, body = _sections(path)
    if header.get("EDGE_WEIGHT_TYPE") != "EUC_2D":
        raise ValueError(f"{path.name}: only EUC_2D is supported, got {header.get('EDGE_WEIGHT_TYPE')}")
    n = int(header["DIMENSION"])
    xy = np.array([[float(v) for v in line.split()[1:3]] for line in body[:n]])
    if xy.shape != (n, 2):
        raise ValueError(f"{path.name}: expected {n} coordinates, got {xy.shape[0]}")
    return xy


def euc2d_matrix(xy: np.ndarray) -> np.ndarray:
    """TSPLIB nint distance: floor(sqrt(dx^2 + dy^2) + 0.5)."""
    diff = xy[:, None, :] - xy[None, :, :]
    return np.floor(np.sqrt((diff**2).sum(axis=-1)) + 0.5)


def read_tour(path: Path) -> np.ndarray:
    """0-based city order of a .opt.tour file (without the closing repeat)."""
    _, body = _sections(path)
    order: list[int] = []
    for line in body:
        for tok in line.split():
            v = int(tok)
            if v == -1:
                return np.array(order, dtype=np.int64)
            order.append(v - 1)
    return np.array(order, dtype=np.int64)


def load(name: str) -> np.ndarray:
    """Distance matrix of instance `name` from the TSPLIB directory."""
    return euc2d_matrix(read_euc2d(tsplib_dir() / f"{name}.tsp"))
