"""The scenario's documentation comes from the specs: ``adcc validate --schema`` and
docs/fields.md (issue 21, item 1)."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

from adcc.cli import main
from adcc.controllers import CONTROLLERS
from adcc.scenario import load_yaml, parse_scenario
from adcc.scenario.fields import field_comments, field_tables
from adcc.scenario.schema import SimulationSpec
from conftest import SHIPPED

DOCS = Path(__file__).resolve().parents[1] / "docs" / "fields.md"


def _schema() -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["validate", "--schema"]) == 0
    return json.loads(out.getvalue())


def test_the_schema_has_every_section_and_every_registered_controller():
    schema = _schema()
    assert set(schema["properties"]) >= {"robot", "surface", "task", "controller", "simulation"}
    mapping = schema["properties"]["controller"]["discriminator"]["mapping"]
    assert set(mapping) == set(CONTROLLERS)
    impedance = schema["$defs"][mapping["impedance"].rsplit("/", 1)[1]]
    gains = schema["$defs"][impedance["properties"]["gains"]["$ref"].rsplit("/", 1)[1]]
    assert {"bandwidth", "damping_ratio", "rough_inertia"} <= set(gains["properties"])
    assert schema["$defs"]["SimulationSpec"]["additionalProperties"] is False


def test_the_schema_accepts_the_shipped_scenarios_where_the_specs_do():
    """Every shipped scenario's top-level keys are the schema's, and each parses."""
    props = set(_schema()["properties"])
    for path in SHIPPED:
        data = load_yaml(path.read_text(), source=str(path))
        assert set(data) <= props, path.name
        parse_scenario(data)


def test_field_comments_are_read_from_the_source():
    """The comments of a spec (its base's included) are its fields' descriptions."""
    spec = CONTROLLERS.spec("adaptive_decentralized")
    comments = field_comments(spec)
    assert {"law", "adaptation", "start", "stiffness", "coupling_check"} <= set(comments)
    assert "Theorem 3.1" in comments["stiffness"]  # the ControllerSpec base's comment
    assert set(comments) <= set(spec.model_fields)
    name = _schema()["properties"]["controller"]["discriminator"]["mapping"][
        "adaptive_decentralized"].rsplit("/", 1)[1]  # fmt: skip
    schema = _schema()["$defs"][name]["properties"]
    for key, text in comments.items():
        assert schema[key]["description"] == text
    assert field_comments(SimulationSpec).keys() <= SimulationSpec.model_fields.keys()


def test_docs_fields_md_is_what_the_specs_generate():
    assert DOCS.read_text() == field_tables(), (
        "docs/fields.md is stale: python -m adcc.scenario.fields --write docs/fields.md"
    )
