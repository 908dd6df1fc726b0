"""The scenario's fields, documented from the specs themselves: the JSON Schema that
``adcc validate --schema`` prints and the field tables of ``docs/fields.md``.

A spec documents a field with a ``#:`` comment on the lines above it (the convention of
Sphinx's autodoc); :func:`field_comments` reads them from the class's source, so the schema's
descriptions and the docs' tables are the comments beside the code, and nothing is written
twice. ``python -m adcc.scenario.fields --write docs/fields.md`` regenerates the tables; a test
checks that the file is what this module generates.
"""

from __future__ import annotations

import argparse
import functools
import inspect
import json
import re
import sys
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel

__all__ = ["field_comments", "field_tables", "scenario_json_schema"]

_FIELD = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*:")


@functools.cache
def _own_comments(cls: type) -> dict[str, str]:
    try:
        lines = inspect.getsource(cls).splitlines()
    except (OSError, TypeError):
        return {}
    out: dict[str, str] = {}
    block: list[str] = []
    for line in lines[1:]:
        text = line.strip()
        if text.startswith("#:"):
            block.append(text[2:].strip())
            continue
        m = _FIELD.match(line)
        if m and block and m.group(1) != "model_config":
            out[m.group(1)] = " ".join(block)
        if text:
            block = []
    return out


def field_comments(cls: type) -> dict[str, str]:
    """The ``#:`` comment of each field of a spec class (its bases' included), by name."""
    out: dict[str, str] = {}
    for base in reversed(cls.__mro__):
        if isinstance(base, type) and issubclass(base, BaseModel) and base is not BaseModel:
            out.update(_own_comments(base))
    fields = getattr(cls, "model_fields", {})
    return {k: v for k, v in out.items() if k in fields}


def _models(annotation: Any, seen: dict[str, type[BaseModel]]) -> None:
    """Every pydantic model reachable from an annotation, by its schema name."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        name = annotation.__name__
        if name in seen:
            return
        seen[name] = annotation
        for field in annotation.model_fields.values():
            _models(field.annotation, seen)
        return
    for arg in typing.get_args(annotation):
        _models(arg, seen)


def _classes(model: type[BaseModel]) -> dict[str, type[BaseModel]]:
    seen: dict[str, type[BaseModel]] = {}
    _models(model, seen)
    return seen


def scenario_json_schema() -> dict:
    """The JSON Schema of a scenario file with every registered part, each field described by
    its spec's ``#:`` comment (``adcc validate --schema``)."""
    from adcc.scenario.schema import scenario_model

    model = scenario_model()
    schema = model.model_json_schema(by_alias=True)
    classes = _classes(model)

    def fill(node: dict, cls: type[BaseModel] | None) -> None:
        if cls is None:
            return
        comments = field_comments(cls)
        aliases = {f.alias or k: k for k, f in cls.model_fields.items()}
        for key, prop in node.get("properties", {}).items():
            text = comments.get(aliases.get(key, key))
            if text and "description" not in prop:
                prop["description"] = text

    fill(schema, model)
    for name, node in schema.get("$defs", {}).items():
        fill(node, classes.get(node.get("title", name)) or classes.get(name))
    return schema


def _type_text(prop: dict) -> str:
    if "$ref" in prop:
        return "section"
    if "const" in prop:
        return f"`{prop['const']}`"
    if "enum" in prop:
        return " \\| ".join(f"`{v}`" for v in prop["enum"])
    for key in ("anyOf", "oneOf"):
        if key in prop:
            return " or ".join(dict.fromkeys(_type_text(p) for p in prop[key]))
    kind = prop.get("type", "any")
    if kind == "array":
        return f"list of {_type_text(prop.get('items', {}))}"
    bounds = [f"{op} {prop[k]:g}" for k, op in (("exclusiveMinimum", ">"), ("minimum", "≥"),
                                                   ("exclusiveMaximum", "<"), ("maximum", "≤"))
              if k in prop]  # fmt: skip
    names = {"number": "number", "integer": "integer", "string": "text", "boolean": "bool",
             "null": "null", "object": "mapping"}  # fmt: skip
    return names.get(kind, kind) + (f" ({', '.join(bounds)})" if bounds else "")


def _default_text(prop: dict) -> str:
    if "default" not in prop:
        return "required"
    value = prop["default"]
    if isinstance(value, dict | list) and len(json.dumps(value)) > 40:
        return "(section defaults)"
    return f"`{json.dumps(value)}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _table(title: str, node: dict) -> list[str]:
    rows = [f"### {title}", ""]
    doc = (node.get("description") or "").split("\n\n")[0].replace("\n", " ")
    if doc:
        rows += [doc, ""]
    rows += ["| field | type | default | meaning |", "|---|---|---|---|"]
    for key, prop in node.get("properties", {}).items():
        rows.append(f"| `{key}` | {_cell(_type_text(prop))} | {_cell(_default_text(prop))} | "
                    f"{_cell(prop.get('description', ''))} |")  # fmt: skip
    return [*rows, ""]


def field_tables() -> str:
    """``docs/fields.md``: one table per section of the scenario and per registered part."""
    schema = scenario_json_schema()
    defs = schema.get("$defs", {})
    out = [
        "# Scenario fields",
        "",
        "Generated by `python -m adcc.scenario.fields --write docs/fields.md` from the specs "
        "(each field's `#:` comment beside its code); `adcc validate --schema` prints the same "
        "as JSON Schema. Do not edit by hand: `tests/test_fields.py` checks this file.",
        "",
        *_table("scenario (top level)", schema),
    ]
    for name in sorted(defs):
        out += _table(name, defs[name])
    return "\n".join(out).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the field tables, or write them (``--write PATH``)."""
    parser = argparse.ArgumentParser(prog="python -m adcc.scenario.fields")
    parser.add_argument("--write", metavar="PATH", help="write the tables to PATH")
    args = parser.parse_args(argv)
    text = field_tables()
    if args.write:
        Path(args.write).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
