"""``adcc export``: each joint's servo of a scenario as code a joint drive can run.

:mod:`adcc.export.c` writes C99 (``--target c``): the law of
:mod:`adcc.controllers.adaptive_law` (and the observer of ``dob_decentralized``), one
parameter struct per joint baked from the design the scenario's builder made, the same
parameters as JSON, a Makefile. The controller type ``exported``
(:mod:`adcc.controllers.exported`) compiles such a folder and runs it in the simulator's loop.
"""

from adcc.export.c import EXPORTABLE, TARGETS, export_scenario, joint_parameters

__all__ = ["EXPORTABLE", "TARGETS", "export_scenario", "joint_parameters"]
