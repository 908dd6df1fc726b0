"""Surface coordinates along a path: differences modulo a chart's period, both coordinates of a
path given by the ones the arm follows."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["chart_points", "wrap_difference"]


def wrap_difference(d: np.ndarray, period: np.ndarray | Sequence[float]) -> np.ndarray:
    """Coordinate differences d (N, k) [m] taken modulo each column's period (0: none)."""
    out = np.array(d, dtype=float)
    for j, p in enumerate(np.atleast_1d(period)[: out.shape[1]]):
        if p > 0.0:
            out[:, j] = (out[:, j] + 0.5 * p) % p - 0.5 * p
    return out


def chart_points(
    x_c: np.ndarray, coordinate_index: ArrayLike, period: np.ndarray | Sequence[float]
) -> np.ndarray:
    """Both surface coordinates (N, 2) [m] of a path given by its x_c columns (N, k), each
    angular one wrapped into its chart's period as the kernels report it (the surface's
    regions are tested on these)."""
    ci = [int(i) for i in np.atleast_1d(coordinate_index)]
    x = np.asarray(x_c, dtype=float).reshape(len(x_c), -1)
    full = np.zeros((x.shape[0], 2))
    full[:, ci] = x[:, : len(ci)]
    for j, p in zip(ci, period, strict=False):
        if p > 0.0:
            full[:, j] = (full[:, j] + 0.5 * p) % p - 0.5 * p
    return full
