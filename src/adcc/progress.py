"""Progress of a long command on stderr, the same for ``run``, ``compare``, ``sweep``, ``study``.

What is shown depends on where stderr goes and on ``ADCC_PROGRESS``:

* on a terminal (the default, ``ADCC_PROGRESS=auto``): a tqdm bar rewritten in place;
* elsewhere (a pipe, a log file): nothing, unless ``ADCC_PROGRESS=log``, which writes plain
  lines instead: one every 10 % (at most one per :attr:`Progress.LOG_EVERY` seconds; the
  last one always), for a batch job's log;
* ``ADCC_PROGRESS=off`` or a command's ``--quiet``: nothing.

Messages a command writes while a bar is shown go through :meth:`Progress.write`, so that the
bar is not torn.
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import IO, Any

__all__ = ["MODES", "Progress", "progress_mode"]

#: Values of ``ADCC_PROGRESS``.
MODES = ("auto", "log", "off")


def progress_mode(stream: IO[str] | None = None, enabled: bool = True) -> str:
    """``"bar"``, ``"log"`` or ``"off"`` for ``stream`` (default stderr): see the module doc.

    Raises:
        ConfigError: ``ADCC_PROGRESS`` is not one of :data:`MODES`.
    """
    from adcc.exceptions import ConfigError

    setting = os.environ.get("ADCC_PROGRESS", "auto").strip().lower() or "auto"
    if setting not in MODES:
        raise ConfigError("ADCC_PROGRESS", setting, f"one of {list(MODES)}")
    stream = stream or sys.stderr
    if not enabled or setting == "off":
        return "off"
    if getattr(stream, "isatty", lambda: False)():
        return "bar"
    return "log" if setting == "log" else "off"


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """Progress of ``total`` steps (runs, or percent of a run with ``unit="%"``).

    Args:
        label: Shown first (``adcc run ur5-plane-gap``).
        total: Steps in all (> 0).
        unit: ``"%"`` (a run: the bar is the simulated time's share) or the name of a step
            (``"run"``).
        enabled: False (``--quiet``): nothing is shown.
        initial: Steps already done (a resumed sweep).
        stream: Where to write (default stderr).
    """

    #: Least time between two lines in a log [s].
    LOG_EVERY = 1.0

    def __init__(self, label: str, total: int, unit: str = "run", enabled: bool = True,
                 initial: int = 0, stream: IO[str] | None = None):  # fmt: skip
        self.label, self.total, self.unit = label, max(int(total), 1), unit
        self.stream = stream or sys.stderr
        self.mode = progress_mode(self.stream, enabled)
        self.n = self.first = initial
        self.failed = 0
        self.t0 = time.perf_counter()
        self.t_first: float | None = None  # the first step's end: the rate is measured from it
        self.last_pct = -1
        self.written = self.t0  # a short run's log: its last line only
        self.bar: Any = None
        if self.mode == "bar":
            from tqdm import tqdm

            fmt = ("{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}" if unit == "%"
                   else None)  # fmt: skip
            self.bar = tqdm(
                total=self.total,
                initial=initial,
                desc=label,
                unit=unit,
                file=self.stream,
                dynamic_ncols=True,
                bar_format=fmt,
                nrows=20,
            )  # fmt: skip  (a terminal of unknown height: shown)

    def set(self, n: int) -> None:
        """The steps done so far (a run's percent)."""
        self._advance(int(n) - self.n)

    def update(self, n: int = 1, failed: bool = False) -> None:
        """``n`` more steps done (``failed``: one of them did not end ok)."""
        self.failed += bool(failed)
        self._advance(n)

    def _advance(self, n: int) -> None:
        if n <= 0:  # nothing done, but a log may be due for its first line
            if self.mode == "log" and self.last_pct < 0:
                self._log(time.perf_counter())
            return
        self.n = min(self.n + n, self.total)
        now = time.perf_counter()
        if self.t_first is None:
            self.t_first, self.first = now, self.n
        if self.mode == "bar":
            if self.unit != "%":
                self.bar.set_postfix(failed=self.failed, refresh=False)
            self.bar.update(n)
        elif self.mode == "log":
            self._log(now)

    def _log(self, now: float) -> None:
        pct = 100 * self.n // self.total
        pct -= pct % 10
        done = self.n >= self.total
        if pct == self.last_pct or (not done and now - self.written < self.LOG_EVERY):
            return
        self.last_pct, self.written = pct, now
        elapsed = now - self.t0
        if self.unit == "%":
            line = f"{self.label}: {pct:3d}%  ({elapsed:.1f} s)"
        else:
            ran = self.n - self.first
            left = (self.total - self.n) * (now - (self.t_first or now)) / ran if ran else math.nan
            line = (f"{self.label}: {self.n}/{self.total} {self.unit}s done ({self.failed} "
                    f"failed), {elapsed:.0f} s, about {_duration(left)} left")  # fmt: skip
        self.stream.write(line + "\n")
        self.stream.flush()

    def write(self, line: str) -> None:
        """A message line (not progress: shown whatever the mode), above the bar if any."""
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            self.stream.write(line + "\n")
            self.stream.flush()

    def close(self) -> None:
        """End the bar (a finished run's bar stays on the screen)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
