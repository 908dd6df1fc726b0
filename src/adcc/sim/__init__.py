"""Simulation: the compiled sampled loop, the continuous mode, integrators and the record."""

from adcc.sim.disturbance import InputDisturbance
from adcc.sim.integrators import INTEGRATORS, compute_n_steps
from adcc.sim.record import SIGNALS, RunRecord

__all__ = [
    "INTEGRATORS",
    "SIGNALS",
    "InputDisturbance",
    "RunRecord",
    "compute_n_steps",
]
