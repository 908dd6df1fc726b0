"""Registry of plant engines by the name used in scenario files (``simulation.engine``).

An engine registers itself where it is defined (``@ENGINES.register``); another package adds
one through the entry-point group ``adcc.engines``.
"""

from __future__ import annotations

from adcc.engines.base import Engine
from adcc.registry import Registry

ENGINES: Registry[type[Engine]] = Registry("engine", "simulation.engine", Engine, "adcc.engines")


def _builtin() -> None:
    import adcc.engines.mujoco_engine
    import adcc.engines.pinocchio_engine  # noqa: F401  (registers itself)


_builtin()
