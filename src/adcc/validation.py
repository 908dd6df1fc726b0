"""A spec's validation errors in the user's words: one :class:`ConfigError` naming the field.

pydantic reports where a value failed as a location in its own terms (``('controller', 'pd',
'gains', 'kq')``, with union tags such as ``list[float]``) and what failed in its own words
("Input should be a valid number"). :func:`validate` turns the first error into the line a user
reads: the dotted field as the file writes it (``controller.gains.kq``), the value written
there, what is valid (every option of a union, the bounds of a number, a field's own
:func:`adcc.spec.expect`), and a hint (a typo of a field name, a quoted number, a decimal
comma, a boolean where a number is meant).

Errors that a spec's validator raises on purpose keep their words: :func:`adcc.spec.refuse`
(the field and value are where it was raised) and a :class:`ConfigError` of a part's
constructor (which names its field itself).
"""

from __future__ import annotations

import difflib
import re
import types
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from adcc.exceptions import ConfigError, Said

if TYPE_CHECKING:
    from adcc.spec import Spec

__all__ = ["describe", "dotted", "validate", "value_at"]


def dotted(path: tuple, indices: bool = True) -> str:
    """``("controller", "gains", "kp")`` → ``controller.gains.kp`` (list indices kept or not)."""
    return ".".join(str(p) for p in path if indices or not isinstance(p, int))


def value_at(data: Any, path: tuple, default: Any = None) -> Any:
    """The value at ``path`` in nested mappings and lists, or ``default``."""
    node = data
    for key in path:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return default
    return node


def validate(
    model: type[BaseModel], data: Any, *, prefix: tuple = (), context: dict[str, Any] | None = None
) -> Any:
    """``model.model_validate(data)`` with a one-line :class:`ConfigError` on failure.

    Args:
        model: The spec (a pydantic model).
        data: Parsed YAML (plain mappings, lists and scalars).
        prefix: The path of ``data`` in the scenario (``("surface",)``), for the field names.
        context: pydantic's validation context (``{"joints": n}``).

    Raises:
        ConfigError: naming the first bad field, echoing what was written there and saying
            what is valid.
    """
    try:
        return model.model_validate(data, context=context)
    except ValidationError as err:
        raise format_error(err, model, data, prefix) from None


# ------------------------------------------------------------------ the schema's types


def _strip_optional(ann):
    if get_origin(ann) in (Union, types.UnionType):
        members = [a for a in get_args(ann) if a is not type(None)]
        if len(members) == 1:
            return members[0]
    return ann


def _is_model(ann) -> bool:
    return isinstance(ann, type) and issubclass(ann, BaseModel)


def _flatten_annotated(ann, metadata=()):
    """(the type, its constraints) of an ``Annotated[...]`` (or of a plain type)."""
    if get_origin(ann) is Annotated:
        base, *extra = get_args(ann)
        flat = list(metadata)
        for m in extra:
            flat.extend(getattr(m, "metadata", None) or [m])  # Field(gt=0) or annotated_types
        return _flatten_annotated(base, flat)
    return ann, list(metadata)


def _members(ann) -> list:
    ann = _flatten_annotated(ann)[0]
    if get_origin(ann) in (Union, types.UnionType):
        return [a for a in get_args(ann) if a is not type(None)]
    return [ann]


def union_members(ann: Any) -> dict[str, type[Spec]] | None:
    """The members of a discriminated union of models by their tag, or None if ``ann`` is
    not one (each member's discriminator is a one-value Literal)."""
    members = _members(ann)
    if len(members) < 2 or not all(_is_model(m) for m in members):
        return None
    out = {}
    for m in members:
        field = getattr(m, "tag_field", None)
        if field is None or field not in m.model_fields:
            return None
        values = get_args(m.model_fields[field].annotation)
        if len(values) != 1:
            return None
        out[str(values[0])] = m
    return out


def _bounds(metadata) -> str:
    parts = []
    for m in metadata:
        for attr, sign in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            bound = getattr(m, attr, None)
            if isinstance(bound, int | float):
                parts.append(f"{sign} {bound:g}")
    return (" " + " and ".join(parts)) if parts else ""


def describe(ann: Any, metadata: tuple = (), plural: bool = False) -> str:
    """What a value of type ``ann`` is, in words: ``a number > 0``, ``'known' or 'unknown'``."""
    ann, metadata = _flatten_annotated(ann, metadata)
    if ann is Any:
        return "values" if plural else "a value"
    tags = union_members(ann)
    if tags is not None:
        field = next(iter(tags.values())).tag_field
        return f"a mapping with {field}: one of {sorted(tags)}"
    members = _members(ann)
    if len(members) == 1 and members[0] is not ann:  # X | None: X (null is leaving it out)
        return describe(members[0], metadata, plural)
    if len(members) > 1:
        words = [describe(m, metadata) for m in members]
        numbers = [m for m in members if _flatten_annotated(m)[0] in (float, int)]
        lists = [m for m in members if get_origin(_flatten_annotated(m)[0]) is list]
        if numbers and lists and len(members) == 2:
            return f"{describe(numbers[0], metadata)} or {describe(lists[0], metadata)}, one " \
                   "per joint"  # fmt: skip
        return ", ".join(words[:-1]) + " or " + words[-1]
    if ann is type(None):
        return "null"
    if ann is bool:
        return "true or false"
    if ann is float:
        return ("numbers" if plural else "a number") + _bounds(metadata)
    if ann is int:
        return ("integers" if plural else "an integer") + _bounds(metadata)
    if ann is str:
        return "texts" if plural else "a text"
    if get_origin(ann) is Literal:
        values = [repr(v) for v in get_args(ann)]
        return values[0] if len(values) == 1 else ", ".join(values[:-1]) + " or " + values[-1]
    if get_origin(ann) is list:
        lo = next((m.min_length for m in metadata if hasattr(m, "min_length")), None)
        hi = next((m.max_length for m in metadata if hasattr(m, "max_length")), None)
        count = f"{lo} " if lo is not None and lo == hi else \
            f"{lo} or {hi} " if lo is not None and hi == lo + 1 else ""  # fmt: skip
        return f"a list of {count}" + describe(get_args(ann)[0], plural=True)
    if _is_model(ann):
        fields = ", ".join(_public_fields(ann))
        return f"mappings {{{fields}}}" if plural else f"a mapping {{{fields}}}"
    return getattr(ann, "__name__", str(ann))  # pragma: no cover - every field type is above


def _public_fields(model) -> list[str]:
    """The field names of a model as a file writes them (aliases)."""
    return [info.alias or name for name, info in model.model_fields.items()]


def _numbers_only(ann) -> bool:
    """True if every value the type takes is a number or a list of numbers (no words)."""
    out = []
    for m in _members(ann):
        m = _flatten_annotated(m)[0]
        while get_origin(m) is list:
            m = _flatten_annotated(get_args(m)[0])[0]
        out.append(m in (float, int))
    return bool(out) and all(out)


def _expected(info) -> str:
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    if "expected" in extra:
        return str(extra["expected"])
    return describe(info.annotation, info.metadata)


# ------------------------------------------------------------------ locations → fields


def _field_by_key(model, key):
    """(name, FieldInfo) of the field of ``model`` that the file writes as ``key``."""
    for name, info in model.model_fields.items():
        if key in (name, info.alias):
            return (info.alias or name), info
    return None, None


def _walk(root, loc) -> tuple[tuple, Any, Any]:
    """The field that a pydantic location is in.

    Returns:
        (its path as the file writes it: mapping keys down to the field, with the index of an
        item of a list of mappings (``plant.payload_changes.0.time``); its ``FieldInfo`` (None
        if the location is not a field); the model that holds it).
    """
    path: list[Any] = []
    model, info, holder = root, None, root
    items = list(loc)
    while items and model is not None:
        key = items.pop(0)
        name, info = _field_by_key(model, key) if isinstance(key, str) else (None, None)
        if info is None:
            return tuple(path), None, model
        path.append(name)
        holder = model
        ann = _strip_optional(_flatten_annotated(info.annotation)[0])
        model = None
        tags = union_members(ann)
        if tags is not None:  # a discriminated union: the next item is the tag
            if items and isinstance(items[0], str) and items[0] in tags:
                model = tags[items.pop(0)]
        elif _is_model(ann):
            model = ann
        elif get_origin(ann) is list and items and isinstance(items[0], int):
            item = _strip_optional(get_args(ann)[0])
            if _is_model(item):
                path.append(items.pop(0))
                model, info = item, None
    return tuple(path), info, holder


def _model_at(root, data, path: tuple):
    """The model of the mapping at ``path`` (the union member that ``data`` tags there)."""
    model = root
    for k, key in enumerate(path):
        if isinstance(key, int):
            continue
        _, info = _field_by_key(model, key)
        if info is None:
            return None
        ann = _strip_optional(_flatten_annotated(info.annotation)[0])
        if get_origin(ann) is list:
            ann = _strip_optional(get_args(ann)[0])
        tags = union_members(ann)
        if tags is not None:
            node = value_at(data, path[: k + 1])
            field = next(iter(tags.values())).tag_field
            tag = node.get(field) if isinstance(node, dict) else None
            ann = tags.get(tag) if isinstance(tag, str) else None
        if not _is_model(ann):
            return None
        model = ann
    return model


def _tagged_ancestor(root, data, path: tuple) -> str | None:
    """``controller.type pd``: the deepest part (a union member) that ``path`` lies in."""
    found = None
    for k in range(1, len(path) + 1):
        model = _model_at(root, data, path[:k])
        tag = getattr(model, "tag_field", None) if model is not None else None
        if tag is not None and tag in model.model_fields:
            values = get_args(model.model_fields[tag].annotation)
            if len(values) == 1:
                found = f"{dotted(path[:k])}.{tag} {values[0]}"
    return found


def _what(model, path: tuple) -> str:
    tag = getattr(model, "tag_field", None)
    where = dotted(path) or "a scenario"
    if tag is not None:
        value = get_args(model.model_fields[tag].annotation)
        if len(value) == 1:
            where += f" ({tag} {value[0]})"
    return where


def _text_hint(text: str) -> str | None:
    """Advice for text written where a number is meant."""
    if re.fullmatch(r"\s*[-+]?\d+,\d*\s*", text):
        return "the decimal mark is a point: 0.5"
    try:
        float(text)
    except ValueError:
        if re.match(r"\s*[-+]?\.?\d", text):
            return "write the number alone: units are SI and implied"
        return None
    return "a number in quotes is text: write it without quotes"


def _scalars(value):
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list | tuple):
            stack.extend(v)
        else:
            yield v


def format_error(
    err: ValidationError, root: type[BaseModel], data: Any = None, prefix: tuple = ()
) -> ConfigError:
    """The first error of pydantic as a :class:`ConfigError` in the user's words."""
    first = err.errors()[0]
    loc = tuple(first["loc"])
    kind = first["type"]
    ctx = first.get("ctx") or {}
    error = ctx.get("error")
    if isinstance(error, ConfigError):  # a part's own check, naming its field
        return error
    path, info, _ = _walk(root, loc)
    full = (*prefix, *path)
    hint: str | None
    if kind in ("extra_forbidden", "invalid_key"):
        parent = _model_at(root, data, path)
        key = loc[-1] if loc else "?"
        value = first.get("input") if kind == "extra_forbidden" else Said(f"the key {key!r}")
        where = (*prefix, *path)
        hint = "unknown keys are errors"
        if parent is not None:
            fields = _public_fields(parent)
            close = difflib.get_close_matches(str(key), fields, n=1, cutoff=0.75)
            hint += f"; the fields of {_what(parent, where)} are {', '.join(fields)}"
            if close:
                hint = f"did you mean {close[0]!r}? " + hint
        owner = _tagged_ancestor(root, data, path)
        expected = f"no such field for {owner}" if owner else "no such field"
        return ConfigError(dotted((*where, key)), value, expected, hint=hint)
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        ann = _strip_optional(info.annotation) if info is not None else None
        tags = union_members(ann) if ann is not None else None
        field = ctx.get("discriminator", "'type'").strip("'")
        names = sorted(tags) if tags else []
        if kind == "union_tag_not_found":
            return ConfigError(dotted((*full, field)), Said("nothing"), f"one of {names}",
                               hint="this field is required")  # fmt: skip
        tag = ctx.get("tag")
        close = difflib.get_close_matches(str(tag), names, n=1)
        hint = f"did you mean {close[0]!r}?" if close else None
        return ConfigError(dotted((*full, field)), tag, f"one of {names}", hint=hint)
    if info is None:
        msg = re.sub(r"^(Value error, )?(Input should be )?", "", str(first.get("msg", "")))
        return ConfigError(dotted((*prefix, *loc)), first.get("input"),
                           (msg[:1].lower() + msg[1:]) or "a valid value")  # fmt: skip
    expected = _expected(info)
    if kind == "adcc":
        expected = ctx.get("expected") or expected
    if kind == "missing":
        hint = "this field is required"
        parent = value_at(data, path[:-1]) if data is not None else None
        model = _model_at(root, data, path[:-1])
        if isinstance(parent, dict) and model is not None:  # a typo of the missing key?
            valid = set(_public_fields(model))
            keys = [k for k in parent if isinstance(k, str) and k not in valid]
            near = difflib.get_close_matches(str(path[-1]), keys, n=1, cutoff=0.75)
            if near:
                hint = f"this field is required; {dotted((*prefix, *path[:-1], near[0]))} " \
                       "is set: a typo?"  # fmt: skip
        return ConfigError(dotted(full), Said("nothing"), expected, hint=hint)
    value = value_at(data, path, first.get("input")) if data is not None else first.get("input")
    hint = ctx.get("hint") if kind == "adcc" else None
    if hint is None and any(e["type"] == "finite_number" and _walk(root, e["loc"])[0] == path
                            for e in err.errors()):  # fmt: skip
        hint = "finite: not .nan or .inf"
    elif hint is None and any(isinstance(v, bool) for v in _scalars(value)) \
            and _numbers_only(info.annotation):  # fmt: skip
        hint = "true and false are not numbers"
    elif hint is None and isinstance(value, str) and _numbers_only(info.annotation):
        hint = _text_hint(value)
    return ConfigError(dotted(full), value, expected, hint=hint)
