"""Drawing helpers every figure uses, the parts' own included: long series drawn as their
envelope (a figure 880 pixels wide cannot show more). A leaf module (numpy only), so that a
part's figure hook can use it without importing the generic layers (:mod:`adcc.plots`)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["MAX_POINTS", "envelope", "legend_outside", "line", "semilogy", "wrap_label"]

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


def wrap_label(text: str, width: int = 24) -> str:
    """A legend's text broken into lines of about ``width`` characters at its spaces, never
    inside a ``$...$`` formula (each line stays valid mathtext); a text with line breaks is
    kept as it is."""
    if "\n" in text or len(text) <= width:
        return text
    words, word, math = [], "", False
    for ch in text:
        if ch == " " and not math:
            if word:
                words.append(word)
            word = ""
            continue
        math ^= ch == "$"
        word += ch
    words.append(word)
    lines: list[str] = []
    for w in words:
        if lines and len(lines[-1]) + 1 + len(w) <= width:
            lines[-1] += " " + w
        else:
            lines.append(w)
    return "\n".join(lines)


def legend_outside(ax: Any, handles: list | None = None, **kwargs: Any) -> Any:
    """The axes' legend to the right of it, outside the data (its top at the axes' top), in
    8 pt, each text broken into lines (:func:`wrap_label`); the figure's margins make room
    for it (:func:`adcc.plots.fit_margins`).

    Args:
        ax: A matplotlib Axes.
        handles: The artists to name, in order (default: every labelled one of the axes).
        **kwargs: Other arguments of ``Axes.legend``.
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    else:
        labels = [h.get_label() for h in handles]
    kwargs.setdefault("fontsize", 8)
    return ax.legend(handles, [wrap_label(str(t)) for t in labels], loc="upper left",
                     bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)  # fmt: skip
