"""The public API for writing a part of your own: a controller, a surface, a profile.

Everything a new part needs, from one module, so that no user code imports a private one
(docs/extending.md walks through a controller, from the law to ``adcc compare``)::

    from adcc.extend import (CONTROLLERS, CONTROL_OUTPUT, Controller, ControllerSpec,
                             DesignGains, Figure, kernel, jit, obs_q, obs_qdot, ref_q_d)

* **compile**: :func:`jit` (numba's ``njit`` with adcc's cache and options), :func:`kernel`
  (a law of a fixed signature, passed to the compiled loop as a first-class function),
  :func:`inline` (inlined into its callers), :func:`view` and :func:`stack_empty` (slices and
  scratch arrays without reference counting, for laws on the loop's path);
* **signatures** of the laws (:mod:`adcc.signatures`): ``CONTROL_OUTPUT`` (τ at the current
  state), ``CONTROL_DERIVATIVE`` (the state's derivative; without one the controller has no
  state), ``CONTROL_STEP`` (a sampled step of its own);
* **layouts** of the flat vectors: the Observation and the Reference (offsets as functions of
  the number of joints n, usable in compiled code: :func:`obs_q`, :func:`ref_q_d`, ...), and
  :func:`layout` / :func:`joint_layout` for a part's own parameter and state vectors;
* **bases and specs**: :class:`Controller`, :class:`ControllerSpec` (``type``, ``stiffness``,
  ``coupling_check``, ``gains``), :class:`DesignGains` (the design gains every controller
  takes: ``rough_inertia``, ``rated_torque``), :class:`Spec` (a strict
  pydantic model) and its field types;
* **reports**: :class:`Part`'s ``compute_*`` hooks return metrics, warnings, notes, summary
  lines, :class:`Overlay` curves and :class:`Figure` files; the capability tags;
* **registries**: :data:`CONTROLLERS`, :data:`SURFACES`, :data:`FORCE_PROFILES`,
  :data:`PATHS`, :data:`ENGINES`: ``@CONTROLLERS.register`` on the class, or name the class by
  its import path in a scenario (``controller: {type: "my_module:MyController"}``), or declare
  an entry point in the group ``adcc.controllers`` (``adcc.surfaces``, ...) of your package.
"""

from __future__ import annotations

from adcc._jit import inline, jit, kernel, stack_empty, view
from adcc.controllers.controller import Controller, ControllerSpec
from adcc.controllers.gains import DesignGains
from adcc.controllers.registry import CONTROLLERS
from adcc.engines.registry import ENGINES
from adcc.layout import at, joint_layout, layout
from adcc.parts import (
    BUMPLESS,
    HAS_ESTIMATES,
    JOINT_GAINS,
    NEEDS_MODEL,
    PAPER_GAINS,
    PER_JOINT,
    PLANS_CONTACT,
    READS_FORCE_SENSOR,
    Figure,
    Overlay,
    Part,
)
from adcc.signatures import CONTROL_DERIVATIVE, CONTROL_OUTPUT, CONTROL_STEP, REFERENCE_STEP
from adcc.spec import PerJoint, Positive, Spec
from adcc.surfaces.registry import SURFACES
from adcc.tasks.registry import FORCE_PROFILES, PATHS
from adcc.types import (
    Command,
    Observation,
    Reference,
    obs_depth,
    obs_fn,
    obs_force,
    obs_frame,
    obs_position,
    obs_q,
    obs_qdot,
    obs_torque,
    obs_xc,
    observation_size,
    ref_depth_d,
    ref_f_nd,
    ref_q_d,
    ref_qdot_d,
    ref_x_cd,
    reference_size,
)

__all__ = [
    "BUMPLESS",
    "CONTROLLERS",
    "CONTROL_DERIVATIVE",
    "CONTROL_OUTPUT",
    "CONTROL_STEP",
    "ENGINES",
    "FORCE_PROFILES",
    "HAS_ESTIMATES",
    "JOINT_GAINS",
    "NEEDS_MODEL",
    "PAPER_GAINS",
    "PATHS",
    "PER_JOINT",
    "PLANS_CONTACT",
    "READS_FORCE_SENSOR",
    "REFERENCE_STEP",
    "SURFACES",
    "Command",
    "Controller",
    "ControllerSpec",
    "DesignGains",
    "Figure",
    "Observation",
    "Overlay",
    "Part",
    "PerJoint",
    "Positive",
    "Reference",
    "Spec",
    "at",
    "inline",
    "jit",
    "joint_layout",
    "kernel",
    "layout",
    "obs_depth",
    "obs_fn",
    "obs_force",
    "obs_frame",
    "obs_position",
    "obs_q",
    "obs_qdot",
    "obs_torque",
    "obs_xc",
    "observation_size",
    "ref_depth_d",
    "ref_f_nd",
    "ref_q_d",
    "ref_qdot_d",
    "ref_x_cd",
    "reference_size",
    "stack_empty",
    "view",
]
