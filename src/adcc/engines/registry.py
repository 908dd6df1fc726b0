"""Registry of plant engines by the name used in scenario files (``simulation.engine``)."""

from __future__ import annotations

from adcc.engines.base import Engine
from adcc.engines.pinocchio_engine import PinocchioEngine

ENGINES: dict[str, type[Engine]] = {PinocchioEngine.name: PinocchioEngine}
