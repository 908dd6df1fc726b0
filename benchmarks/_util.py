"""Shared helpers of the benchmark scripts (not a test suite)."""

from __future__ import annotations

from pathlib import Path

from adcc.scenario import Scenario, load_yaml, merge_updates, parse_scenario

ROOT = Path(__file__).resolve().parent.parent


def load_with(name: str, **updates) -> Scenario:
    """A shipped scenario (scenarios/<name>.yaml) with nested fields replaced.

    ``updates`` maps top-level keys to dicts merged into the scenario, e.g.
    ``task={"duration": 10.0}``.
    """
    data = load_yaml((ROOT / "scenarios" / f"{name}.yaml").read_text())
    return parse_scenario(merge_updates(data, updates))
