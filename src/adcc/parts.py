"""What every part of a run shares: a namespace, named signals in a flat vector, capability
tags and the hooks through which it reports on a finished run.

A part (a controller, a reference source, the sensors, an engine) writes its own signals into a
flat vector per control instant; the record keeps them as ``namespace.name``. After the run
:func:`adcc.report.compute_report` asks every part for its metrics, events, warnings, notes,
plausibility reasons, figures, overlays on the shared figures and summary lines through the
``compute_*`` hooks below; the generic layers never name a part's signal themselves. What a
part is or needs is declared in its :attr:`Part.tags`, read instead of its name or attributes:

* :data:`PLANS_CONTACT`: its reference is planned with the contact depth (f_nd/k_f, (3.1));
* :data:`NEEDS_MODEL`: it is handed its own model of the arm (``controller.model``);
* :data:`READS_FORCE_SENSOR`: it closes a loop on the measured force;
* :data:`PAPER_GAINS`: it takes the whole per-joint design of the paper's servo
  (:class:`~adcc.controllers.gains.AdaptiveGains`), so that the per-joint servos share gains
  in a comparison;
* :data:`HAS_ESTIMATES`: it adapts estimates (β̂, d̂) that may sit on projection bounds;
* :data:`BUMPLESS`: it can start from the torque its drives hold (the engine then starts
  with that torque applied: :meth:`~adcc.controllers.controller.Controller.compute_initial_torque`);
* :data:`PER_JOINT`: each joint's law reads only that joint's signals (decentralized);
* :data:`JOINT_GAINS`: its torque comes from joint gains of the per-joint design (K_D, and the
  sliding term's γ and k_max where it has them) acting on the coupled arm, so that the coupling
  check of docs/derivation.md §8 applies to it;
* :data:`FROM_FILES`: it is built from files its section names (the ``exported`` controller's
  ``controller.from``), not from the default design alone, so a scenario cannot name it by
  its type only.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from adcc.sim.record import RunRecord

__all__ = [
    "BUMPLESS",
    "HAS_ESTIMATES",
    "JOINT_GAINS",
    "NEEDS_MODEL",
    "PAPER_GAINS",
    "PER_JOINT",
    "PLANS_CONTACT",
    "READS_FORCE_SENSOR",
    "TAGS",
    "Figure",
    "Overlay",
    "Part",
]

PLANS_CONTACT = "plans_contact"
NEEDS_MODEL = "needs_model"
READS_FORCE_SENSOR = "reads_force_sensor"
PAPER_GAINS = "paper_gains"
HAS_ESTIMATES = "has_estimates"
BUMPLESS = "bumpless"
PER_JOINT = "per_joint"
JOINT_GAINS = "joint_gains"
FROM_FILES = "from_files"
#: Every tag adcc's generic layers read.
TAGS = (PLANS_CONTACT, NEEDS_MODEL, READS_FORCE_SENSOR, PAPER_GAINS, HAS_ESTIMATES, BUMPLESS,
        PER_JOINT, JOINT_GAINS)  # fmt: skip


class Overlay(NamedTuple):
    """A curve a part adds to one of the run's shared figures (:data:`adcc.plots.FIGURES`:
    on ``force.png`` its upper axes, the force).

    Attributes:
        figure: The figure's file name, e.g. ``"force.png"``.
        label: The legend's text.
        t: Times (N,) [s].
        y: Values (N,), in the figure's unit.
        style: A matplotlib format string (``"C2:"``).
        lw: Line width [pt].
        zorder: Drawing order (None: matplotlib's; the shared curves are at 2-2.5).
        alpha: Opacity [0, 1].
        dashes: A dash pattern ``(offset, (on, off, ...))`` [pt], or None (``style``'s).
    """

    figure: str
    label: str
    t: np.ndarray
    y: np.ndarray
    style: str = "C7"
    lw: float = 1.2
    zorder: float | None = None
    alpha: float = 1.0
    dashes: tuple | None = None


class Figure(NamedTuple):
    """A figure of a part's own: its file name and the function that draws it.

    Attributes:
        name: File name, e.g. ``"adaptive_estimates.png"``.
        draw: ``draw(plt) -> matplotlib Figure``; ``plt`` stands for matplotlib's pyplot: its
            ``subplots`` and ``figure`` make figures outside pyplot (on an Agg canvas, saved
            with margins fitted to their text, :func:`adcc.plots.save_figure`), any other
            attribute is pyplot's.
    """

    name: str
    draw: Any


class Part:
    """A part of a run (controller, reference source, sensors, engine) with its own signals.

    Its compiled law writes the signals into a flat vector per control instant; the record
    keeps them as ``namespace.name`` with the shapes of :meth:`signal_shapes` and the units of
    :attr:`signal_units`. The ``compute_*`` report hooks return nothing by default.
    """

    namespace: ClassVar[str] = "part"
    signal_units: ClassVar[dict[str, str]] = {}
    #: Capability tags (module docstring).
    tags: ClassVar[frozenset[str]] = frozenset()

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

    # -- report hooks (adcc.report asks every part after a run) ------------------------------
    def compute_metrics(self, record: RunRecord) -> dict[str, float]:
        """The part's own metrics of a finished run (a :class:`~adcc.sim.record.RunRecord`),
        named ``namespace.name`` (or a name of the README's metric table that this part
        alone defines, e.g. ``force_residual_predicted``); default none."""
        return {}

    def compute_events(self, record: RunRecord) -> list[dict]:
        """Events of a finished run that ``events.json`` lists (dicts with ``time`` [s] and
        ``kind``; the input guard's); default none."""
        return []

    def compute_warnings(self, record: RunRecord, metrics: dict) -> list[str]:
        """What a user should look at in a finished run, as far as this part's own state
        goes (an estimate held at its bound); ``metrics`` holds every part's metrics."""
        return []

    def compute_notes(self, record: RunRecord, metrics: dict) -> list[str]:
        """What this part's own state did that explains the results but needs no action."""
        return []

    def compute_plausibility(self, record: RunRecord, metrics: dict) -> list[str]:
        """Reasons why the run is implausible as far as this part's own state goes (a state
        at its guard); default none."""
        return []

    def compute_summary(self, record: RunRecord, metrics: dict) -> list[str]:
        """Lines that ``adcc run`` prints under the run's summary line; default none."""
        return []

    def compute_overlays(self, record: RunRecord, metrics: dict) -> list[Overlay]:
        """Curves the part adds to the run's shared figures; default none."""
        return []

    def compute_figures(self, record: RunRecord, metrics: dict) -> list[Figure]:
        """Figures of the part's own (drawn only when figures are asked for); default none."""
        return []
