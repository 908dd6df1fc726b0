"""The report on a finished run, composed from the generic checks and every part's hooks.

:func:`compute_report` is the one place that asks the run's parts (controller, reference
source, sensors, engine: :attr:`adcc.scenario.RunSetup.parts`) for what they alone know of a
finished run, through the ``compute_*`` hooks of :class:`adcc.parts.Part`, and adds them to
what every run is judged by (:mod:`adcc.metrics`, :mod:`adcc.plausibility`). The generic
layers that show a run (``plots.py``, ``run.py``, ``cli.py``) read the :class:`RunReport`
only, and name no part's signal.

Which hook runs when:

* metrics, events and warnings: on every record, a diverged one included (a part returns
  nothing it cannot compute on a record that stopped early);
* plausibility reasons and notes: only on a record that finished (``status == "ok"``);
  the generic warnings of :func:`adcc.plausibility.run_warnings` too;
* summary lines, overlays and figures: on every record.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from adcc.metrics import compute_metrics
from adcc.parts import Figure, Overlay

if TYPE_CHECKING:
    from adcc.scenario import RunSetup
    from adcc.sim.record import RunRecord

__all__ = ["RunReport", "compute_report"]


@dataclass(frozen=True)
class RunReport:
    """What a finished run says about itself.

    Attributes:
        metrics: Every metric: :func:`adcc.metrics.compute_metrics`, then each part's own
            (``namespace.name``, or a name of the README's metric table that one part alone
            defines, e.g. ``force_residual_predicted``), then ``fault_events`` (the number of
            ``events``). Numbers only, in the units of ``units.json``.
        implausible: Why the run is implausible (empty: it is not); sets ``status``.
        warnings: What a user should look at (generic, then each part's).
        notes: What a part's own state did that explains the results and needs no action.
        summary: Lines ``adcc run`` prints under its summary line (a part's own).
        events: The input guard's events (``events.json``): dicts with ``t`` [s], ``kind``.
        overlays: Curves parts add to the shared figures (:class:`adcc.parts.Overlay`).
        figures: Figures of the parts' own (:class:`adcc.parts.Figure`), drawn only when
            figures are asked for.
    """

    metrics: dict[str, float]
    implausible: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    summary: tuple[str, ...] = ()
    events: tuple[dict, ...] = ()
    overlays: tuple[Overlay, ...] = ()
    figures: tuple[Figure, ...] = ()


def compute_report(setup: RunSetup, record: RunRecord) -> RunReport:
    """The report of a finished (or diverged) run.

    Args:
        setup: The run's :class:`~adcc.scenario.RunSetup`.
        record: Its :class:`~adcc.sim.record.RunRecord`.
    """
    parts = setup.parts
    metrics = compute_metrics(record)
    for part in parts:
        metrics.update(part.compute_metrics(record))
    events = tuple(e for part in parts for e in part.compute_events(record))
    metrics["fault_events"] = len(events)
    implausible: list[str] = []
    warnings: list[str] = []
    notes: list[str] = []
    if record.status == "ok":
        from adcc.plausibility import check_plausibility, run_warnings

        implausible = check_plausibility(setup, record, metrics)
        implausible += [r for part in parts for r in part.compute_plausibility(record, metrics)]
        warnings = run_warnings(setup, record, metrics)
        notes = [n for part in parts for n in part.compute_notes(record, metrics)]
    warnings += [w for part in parts for w in part.compute_warnings(record, metrics)]
    notes += list(record.info.get("library_warnings", ()))  # a library's warnings (adcc.run)
    return RunReport(
        metrics=metrics,
        implausible=tuple(implausible),
        warnings=tuple(warnings),
        notes=tuple(notes),
        summary=tuple(s for part in parts for s in part.compute_summary(record, metrics)),
        events=events,
        overlays=tuple(o for part in parts for o in part.compute_overlays(record, metrics)),
        figures=tuple(f for part in parts for f in part.compute_figures(record, metrics)),
    )
