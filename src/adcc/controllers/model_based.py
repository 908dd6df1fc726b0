"""Base of the centralized controllers: a controller that carries its own model of the arm.

The controllers the paper argues against need the arm's model (gravity, the Jacobian, the
inertia) and the whole state at every joint. Each one is handed **its own** model when it is
built (``controller.model``: ``nominal`` — the arm without payload, link masses scaled by
``controller.model_mass_scale`` — or ``exact`` — the plant's parameters, payload included),
never the plant object, and evaluates it in compiled code through a Pinocchio handle of its
own (:mod:`adcc.dynamics`).

Parameter layout shared by the subclasses (``p``)::

    0 n    1 handle (int64 bits)    2 m (task rows)    3:9 task rows (then −1)    9: the law's own

The task rows are those the arm controls (:func:`adcc.robots.task_rows`): 6 for a spatial
arm with 6 or more joints, 3 for fewer, x, z (+ the angle about y) for planar arms.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from adcc import dynamics
from adcc._jit import float_bits, jit
from adcc.controllers.controller import Controller, ControllerSpec
from adcc.dynamics import copy_fields
from adcc.parts import NEEDS_MODEL, PLANS_CONTACT
from adcc.robots import task_rows

#: Offset of the law's own parameters.
P_LAW = 9


@jit
def model_handle(p: np.ndarray) -> int:
    """The controller's own dynamics handle from its parameters."""
    return float_bits(p[1])


class ModelBasedSpec(ControllerSpec):
    """``controller`` of a centralized controller: what model of the arm it is handed."""

    #: ``nominal`` (the arm without payload, link masses and inertias scaled by
    #: ``model_mass_scale``) or ``exact`` (the plant's parameters at t0, payload included).
    model: Literal["exact", "nominal"] = "nominal"
    #: Factor [-] on the link masses and inertias of the nominal model (model: nominal, which has no
    #: payload); not used with model: exact.
    model_mass_scale: float = Field(0.9, gt=0.0)


class ModelBasedController(Controller):
    """A controller with its own model of the arm, evaluated in compiled code.

    Args:
        robot: The controller's model of the arm (a :class:`~adcc.robots.Robot`; nominal or
            exact, never the plant object).
    """

    tags: ClassVar[frozenset[str]] = frozenset({PLANS_CONTACT, NEEDS_MODEL})
    Spec: ClassVar[type[ControllerSpec]] = ModelBasedSpec

    def __init__(self, robot):
        self.robot = robot
        self.rows = np.ascontiguousarray(task_rows(robot), dtype=np.int64)
        self._handle = dynamics.Handle(robot.model, int(robot.tool_frame_id))
        super().__init__(robot.nq)

    def __deepcopy__(self, memo):
        """A copy with its own handle, rebound in its parameters."""
        new = copy_fields(self, memo)
        new.params[1] = new._handle.as_float()
        return new

    def compute_head(self) -> np.ndarray:
        """``[n, handle, m, rows (6)]`` of the shared layout."""
        head = np.full(P_LAW, -1.0)
        head[0] = float(self.n)
        head[1] = self._handle.as_float()
        head[2] = float(self.rows.size)
        head[3 : 3 + self.rows.size] = self.rows
        return head

    def describe(self) -> dict:
        """What the outputs say about this controller (name, what it knows, its model)."""
        return {**super().describe(), "model": getattr(self, "model_name", None)}
