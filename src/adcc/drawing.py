"""Drawing helpers every figure uses, the parts' own included: long series drawn as their
envelope (a figure 880 pixels wide cannot show more). A leaf module (numpy only), so that a
part's figure hook can use it without importing the generic layers (:mod:`adcc.plots`)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["MAX_POINTS", "envelope", "line", "semilogy"]

#: Largest number of points drawn per line; longer series are drawn as their envelope.
MAX_POINTS = 2000


def envelope(
    t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to at most 2·max_points points that keep every bin's min and max.

    A figure 880 pixels wide cannot show more, and the envelope keeps what a user looks for
    (the peak force at first contact, a spike) where plain subsampling could drop it.
    """
    y = np.asarray(y)
    n = t.size
    if n <= 2 * max_points:
        return t, y
    edges = np.linspace(0, n, max_points + 1).astype(int)
    lo = np.minimum.reduceat(y, edges[:-1], axis=0)
    hi = np.maximum.reduceat(y, edges[:-1], axis=0)
    tt = np.repeat(t[edges[:-1]], 2)
    yy = np.empty((2 * max_points, *y.shape[1:]))
    yy[0::2] = lo
    yy[1::2] = hi
    return tt, yy


def line(ax: Any, t: np.ndarray, y: np.ndarray, *args: Any, **kwargs: Any) -> Any:
    """``ax.plot`` of (t, y) reduced to its :func:`envelope`."""
    tt, yy = envelope(t, y)
    return ax.plot(tt, yy, *args, **kwargs)


def semilogy(ax: Any, t: np.ndarray, y: np.ndarray, *args: Any, **kwargs: Any) -> Any:
    """``ax.semilogy`` of (t, y) reduced to its :func:`envelope`."""
    tt, yy = envelope(t, y)
    return ax.semilogy(tt, yy, *args, **kwargs)
