"""Base class of the joint-torque controllers.

A controller maps the sensed :class:`~adcc.types.Observation` and the
:class:`~adcc.types.Reference` to joint torques, a :class:`~adcc.types.Command`. Its law is a
compiled function (signatures in :mod:`adcc.signatures`) over its parameter vector
:attr:`Controller.params` and its state :attr:`Controller.state`; the Python methods below and
the compiled loop call that same function. The simulation drives it in one of two ways:

* **sampled** (what hardware does): :meth:`Controller.compute` once per control period ``dt``
  returns τ for the coming period (zero-order hold) and advances the state by ``dt``.
* **continuous** (what the theorems speak of): the state is part of one ODE;
  :meth:`Controller.compute_output` and :meth:`Controller.compute_state_derivative` evaluate
  the law without changing it.

A decentralized controller never sees the plant: no mass, no stiffness, no model. A
model-based controller is handed its own (nominal) robot model when it is built.

A controller carries its own configuration: :attr:`Controller.Spec`, the ``controller``
section of a scenario for this type (its gains, its settings); the scenario's ``controller``
is the union of the registered controllers' specs, discriminated on ``type``
(:data:`adcc.controllers.CONTROLLERS`). What a controller can do or needs is declared in its
:attr:`Controller.tags` (:mod:`adcc.parts`), which the generic layers read instead of its name.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal

import numpy as np

from adcc._jit import Kernel
from adcc.controllers.design import ControllerDesign
from adcc.controllers.gains import AdaptiveGains, DesignGains
from adcc.exceptions import ConfigError
from adcc.parts import PLANS_CONTACT, Part
from adcc.signatures import CONTROLLER_PERIOD, NO_DERIVATIVE, NO_STEP
from adcc.spec import Spec
from adcc.types import (
    Command,
    Observation,
    Reference,
    observation_size,
    pack_observation,
    pack_reference,
    reference_size,
)


class ControllerSpec(Spec):
    """``controller``: the settings every controller type has.

    A controller's own spec derives from this one and adds its gains (``gains``: a
    :class:`~adcc.controllers.gains.DesignGains` subclass) and its settings.
    """

    #: The registry name; the scenario's union is discriminated on it.
    type: str = "adaptive_decentralized"
    #: ``known``: the controller is told k_f (the plan's depth f_nd/k_f, Theorem 3.1);
    #: ``unknown``: the motion modification generator schedules the depth (Theorem 3.2).
    stiffness: Literal["known", "unknown"] = "known"
    #: What to do when the sampled-damping condition (S8) of docs/derivation.md §8 fails at a
    #: planned posture (:mod:`adcc.procedures.coupling`): ``refuse`` (a one-line error before
    #: the run), ``warn`` (run, and say so), ``off`` (do not check). (S3) failing only warns.
    coupling_check: Literal["refuse", "warn", "off"] = "refuse"
    #: ``controller.gains``: what the type's default design starts from (m̄_i, τ_r,i) and its own
    #: gains, each optional.
    gains: DesignGains = DesignGains()


class Controller(Part, ABC):
    """Joint-space controller: Observation and Reference in, τ out.

    Subclasses set the class attributes and implement :meth:`compute_params` (and, with a
    state, :meth:`compute_initial_state` and :meth:`signal_shapes`).

    Attributes:
        name: Registry name (``controller.type``).
        namespace: Prefix of the controller's signals in the record (e.g. ``"adaptive"``).
        model_knowledge: What the controller needs to know: ``"nothing"``, ``"gravity"``,
            ``"full model"``, ``"force sensor"``.
        step_kernel, output_kernel, derivative_kernel: The compiled law (sampled step,
            output at the current state, state derivative).
        n: Number of joints.
        params: Flat parameter vector (the layout is the subclass's).
        state: Flat state vector, updated in place by the sampled step.
    """

    name: ClassVar[str] = "controller"
    namespace: ClassVar[str] = "controller"
    model_knowledge: ClassVar[str] = "nothing"
    #: What the controller is and needs (:mod:`adcc.parts`): ``plans_contact`` (its reference
    #: is planned with the contact depth f_nd/k_f of (3.1)), ``needs_model``,
    #: ``reads_force_sensor``, ``paper_gains``, ``has_estimates``, ``bumpless``, ``per_joint``.
    tags: ClassVar[frozenset[str]] = frozenset({PLANS_CONTACT})
    #: The ``controller`` section of a scenario for this type.
    Spec: ClassVar[type[ControllerSpec]] = ControllerSpec
    #: The model a model-based design was handed (set by the scenario; unset: none).
    model_name: str | None
    #: Its section of the scenario, as validated (set by the builder; None when built by hand).
    spec: ControllerSpec | None = None
    #: The compiled law: the output at the current state (CONTROL_OUTPUT), the state's
    #: derivative (CONTROL_DERIVATIVE; None: no state) and, where one period is more than an
    #: explicit Euler step of that derivative, a step of its own (CONTROL_STEP; None: the
    #: loop steps the output and the derivative, :func:`adcc.signatures.step_controller`).
    output_kernel: ClassVar[Kernel]
    derivative_kernel: ClassVar[Kernel | None] = None
    step_kernel: ClassVar[Kernel | None] = None

    def __init__(self, n: int):
        self.n = int(n)
        if self.n < 1:
            raise ConfigError("controller", self.n, "at least one joint")
        self.params = np.ascontiguousarray(self.compute_params(), dtype=np.float64)
        self.reset()

    # -- what the generic layers ask --------------------------------------------------------
    @classmethod
    def has(cls, tag: str) -> bool:
        """Whether the controller declares the capability ``tag`` (:attr:`tags`)."""
        return tag in cls.tags

    @classmethod
    def plans_contact(cls, spec: ControllerSpec | None = None) -> bool:
        """Whether its reference is planned with the contact depth f_nd/k_f of (3.1): the tag
        ``plans_contact``; a controller built from files (``exported``) says it from them."""
        return PLANS_CONTACT in cls.tags

    @classmethod
    def from_gains(cls, gains: AdaptiveGains) -> Controller:
        """The controller built from the default gain design (:func:`default_gains`)."""
        return cls(gains)  # type: ignore[arg-type]  # (a subclass whose constructor takes gains)

    @classmethod
    def from_design(cls, design: ControllerDesign, spec: ControllerSpec | None = None
                    ) -> Controller:  # fmt: skip
        """The controller of the default design (a :class:`ControllerDesign`) and its section
        of the scenario (``spec``: its own gains and settings; None: the defaults).

        Per-joint controllers use the per-joint gains only (:meth:`from_gains`); model-based
        ones override this to use their model.
        """
        return cls.from_gains(design.gains)

    @classmethod
    def design_gains(cls, spec: ControllerSpec) -> dict[str, Any]:
        """The gains of ``spec`` that the per-joint design takes (:class:`AdaptiveGains`
        fields: a pd's kp and kd, the paper's servo's all), by name."""
        return spec.gains.design_overrides()

    def compute_gains_used(self, design: ControllerDesign) -> dict[str, Any]:
        """The gains as this controller used them, by their names in ``controller.gains``
        (written to the run folder's scenario.yaml: it reads back to the same controller).
        Default: the design's rough inertias and rated torques, and the per-joint gains the
        spec names: as the design made them, or, for a gain of this controller's own, as its
        section of the scenario (:attr:`spec`, set by the builder) gives it."""
        out: dict[str, Any] = {"rough_inertia": design.rough_inertia.tolist(),
                               "rated_torque": design.rated_torque.tolist()}  # fmt: skip
        fields = self.Spec.model_fields["gains"].annotation
        names = getattr(fields, "model_fields", {})
        own = getattr(getattr(self, "spec", None), "gains", None)
        for key in names:
            if key in out:
                continue
            value = getattr(design.gains, key, None)
            if value is None and own is not None:
                value = getattr(own, key, None)
            if value is not None:
                out[key] = value.tolist() if isinstance(value, np.ndarray) else value
        return out

    @abstractmethod
    def compute_params(self) -> np.ndarray:
        """The flat parameter vector of the law."""

    def compute_initial_state(self) -> np.ndarray:
        """The flat state at t0 (default: no state)."""
        return np.zeros(0)

    def continuous_resolution(
        self, state: np.ndarray, signals: np.ndarray, horizon: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """How finely a continuous run must resolve each joint over the next ``horizon`` [s].

        A law that is only piecewise smooth in (q, q̇) (a kink of τ, such as a boundary
        layer's edge) returns the half-widths in q_i [rad] and in q̇_i [rad/s] of its narrowest
        smooth piece near this state; the continuous loop holds its solver's error on q and q̇
        below a fraction of them (:func:`adcc.sim.continuous.joint_tolerances`). Default:
        None, a law smooth on the solver's scale.

        Args:
            state: The controller's state (flat, as :attr:`state`).
            signals: Its signals at this state (flat).
            horizon: How far ahead [s] the widths must hold.
        """
        return None

    def reset(self) -> None:
        """Put the state back to its initial value."""
        self.state = np.ascontiguousarray(self.compute_initial_state(), dtype=np.float64)

    def _pack(self, observation: Observation, reference: Reference):
        """Flat Observation and Reference, checked against the number of joints.

        The compiled law does not check sizes, so a mismatch is refused here.
        """
        obs = pack_observation(observation)
        ref = pack_reference(reference)
        if obs.size != observation_size(self.n) or np.size(observation.qdot) != self.n:
            raise ConfigError("observation", f"q of {np.size(observation.q)} joints",
                              f"q and q̇ of {self.n} joints")  # fmt: skip
        if ref.size != reference_size(self.n) or np.size(reference.qdot_d) != self.n:
            raise ConfigError("reference", f"q_d of {np.size(reference.q_d)} joints",
                              f"q_d and q̇_d of {self.n} joints")  # fmt: skip
        return obs, ref

    def laws(self) -> tuple:
        """(step, output, derivative, euler): the compiled laws as the loop calls them
        (:func:`adcc.signatures.step_controller`; stand-ins where the controller has none)."""
        cls = type(self)
        return ((cls.step_kernel or NO_STEP).dispatcher, cls.output_kernel.dispatcher,
                (cls.derivative_kernel or NO_DERIVATIVE).dispatcher,
                cls.step_kernel is None)  # fmt: skip

    def compute(self, observation: Observation, reference: Reference, dt: float) -> Command:
        """One sampled control step: τ for the coming period, then the state advanced by dt [s]."""
        obs, ref = self._pack(observation, reference)
        tau = np.zeros(self.n)
        sig = np.zeros(self.signal_size)
        CONTROLLER_PERIOD(*self.laws(), self.params, self.state, obs, ref, float(dt), tau, sig)
        return Command(tau, self.split_signals(sig))

    def compute_output(self, observation: Observation, reference: Reference) -> Command:
        """τ at the current state, without changing it (continuous mode)."""
        obs, ref = self._pack(observation, reference)
        tau = np.zeros(self.n)
        sig = np.zeros(self.signal_size)
        self.output_kernel(self.params, self.state, obs, ref, tau, sig)
        return Command(tau, self.split_signals(sig))

    def compute_state_derivative(
        self, observation: Observation, reference: Reference
    ) -> np.ndarray:
        """Time derivative of the flat state at the current state (continuous mode)."""
        obs, ref = self._pack(observation, reference)
        ds = np.zeros(self.state.size)
        if self.derivative_kernel is not None:
            self.derivative_kernel(self.params, self.state, obs, ref, ds)
        return ds

    def compute_initial_torque(self) -> np.ndarray:
        """τ at t0 with zero errors (the torque a bumpless start applies; default 0) [N·m]."""
        return np.zeros(self.n)

    def get_state(self) -> np.ndarray:
        """Copy of the flat state."""
        return self.state.copy()

    def set_state(self, x: np.ndarray) -> None:
        """Overwrite the flat state (same size as :meth:`compute_initial_state`)."""
        x = np.array(x, dtype=np.float64).ravel()
        if x.size != self.state.size:
            raise ConfigError("controller state", f"{x.size} values",
                              f"{self.state.size} values")  # fmt: skip
        self.state = x

    def describe(self) -> dict:
        """What the outputs say about this controller (name, what it knows)."""
        return {"type": self.name, "model_knowledge": self.model_knowledge}
