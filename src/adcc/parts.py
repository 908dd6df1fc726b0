"""What every part of a run shares: a namespace and named signals in a flat vector."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np


class Part:
    """A part of a run (controller, reference source, sensors) with its own signals.

    Its compiled law writes the signals into a flat vector per control instant; the record
    keeps them as ``namespace.name`` with the shapes of :meth:`signal_shapes` and the units of
    :attr:`signal_units`.
    """

    namespace: ClassVar[str] = "part"
    signal_units: ClassVar[dict[str, str]] = {}

    def signal_shapes(self) -> dict[str, tuple[int, ...]]:
        """Shapes of the part's own signals at one instant, in their flat order."""
        return {}

    @property
    def signal_size(self) -> int:
        """Length of the flat signal vector."""
        return int(sum(math.prod(s) for s in self.signal_shapes().values()))

    def split_signals(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """Named signals from flat rows: (…, size) → {name: (…, *shape)}.

        The signals are views into ``flat`` (no copy: the loop's records are several MB and
        nothing else holds them); pass a copy if ``flat`` is reused.
        """
        out, k = {}, 0
        lead = flat.shape[:-1]
        for key, shape in self.signal_shapes().items():
            m = math.prod(shape)
            out[key] = flat[..., k : k + m].reshape(lead + tuple(shape))
            k += m
        return out
