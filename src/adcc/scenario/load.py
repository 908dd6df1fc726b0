"""Reading a scenario file: its bytes, its text, its YAML (hardened), then its schema.

Only :mod:`adcc.scenario` reads scenario files: a file of at most :data:`MAX_FILE_BYTES`,
UTF-8, YAML 1.2 scalars (``1.0e1`` is a number, only ``true``/``false`` are booleans), no
duplicate key, no alias bomb, at most :data:`MAX_DEPTH` levels; then
:func:`adcc.scenario.schema.parse_scenario`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from adcc.exceptions import ConfigError, Said
from adcc.validation import dotted as _dotted

if TYPE_CHECKING:
    from adcc.scenario.schema import Scenario

#: The largest scenario file adcc reads [bytes] (a scenario is a few kB).
MAX_FILE_BYTES = 1_000_000
#: The most values (mappings, lists, scalars) a YAML text may hold, each use of an alias
#: counted again: an alias bomb expands a few lines into billions.
MAX_VALUES = 100_000
#: The deepest nesting of mappings and lists in a YAML text.
MAX_DEPTH = 50

#: The error of a text that is not YAML (what :func:`load_yaml` raises for it).
YAMLError = yaml.YAMLError

_YAML_BASE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when installed: faster


class _Loader(_YAML_BASE):  # type: ignore[misc, valid-type]  # a base chosen at import
    """Safe YAML loader with the scalars of YAML 1.2 (core schema): no tag runs code.

    PyYAML follows YAML 1.1, where an exponent needs a sign (``3.0e3`` is a string),
    ``on``/``off``/``yes``/``no`` are booleans (``controller.adaptation: off`` would be
    False), ``010`` is octal and ``2024-01-01`` a date. Here numbers are numbers wherever they
    are written (``1.0e1``, ``3e3``, ``.inf``), only ``true``/``false`` are booleans, and every
    other word is text.
    """


_Loader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in (
    ("bool", r"true|True|TRUE|false|False|FALSE", "tTfF"),
    ("int", r"[-+]?[0-9][0-9_]*|0o[0-7]+|0x[0-9a-fA-F]+", "-+0123456789"),
    ("float", r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)(?:[eE][-+]?[0-9]+)?"
              r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", "-+0123456789."),
    ("null", r"~|null|Null|NULL|", ["~", "n", "N", ""]),
    ("merge", r"<<", "<"),
):  # fmt: skip
    _Loader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}", re.compile(f"^(?:{_pattern})$"),
                                  list(_first))  # fmt: skip


def _construct_int(loader, node) -> int:
    text = loader.construct_scalar(node).replace("_", "")
    if text[:2] in ("0o", "0x"):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text)  # 010 is ten, as in YAML 1.2


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _check_nodes(root: yaml.Node, source: str) -> None:
    """Refuse a YAML node graph that is not a plain tree of reasonable size.

    Raises:
        ConfigError: a key given twice in one mapping (YAML keeps the last one silently),
            more than :data:`MAX_VALUES` values once aliases are expanded, an alias that
            contains itself, nesting deeper than :data:`MAX_DEPTH`.
    """
    count = 0
    stack: list = [(root, ())]
    open_ids: set[int] = set()  # the collections on the path being walked (a cycle: again)
    while stack:
        node, path = stack.pop()
        if node is None:  # the end of a collection
            open_ids.discard(path)
            continue
        count += 1
        if count > MAX_VALUES:
            raise ConfigError(_dotted(path, indices=False) or "scenario",
                              Said(f"more than {MAX_VALUES} values once its aliases are "
                                   "expanded"),
                              f"at most {MAX_VALUES} values in a scenario",
                              hint=f"in {source}; a YAML alias (*name) repeats its anchor's "
                              "value each time it is used")  # fmt: skip
        if isinstance(node, yaml.ScalarNode):
            continue
        line = node.start_mark.line + 1
        if id(node) in open_ids:
            raise ConfigError(_dotted(path, indices=False) or "scenario",
                              Said(f"an alias inside the value it names (line {line})"),
                              "a value that does not contain itself")  # fmt: skip
        if len(path) > MAX_DEPTH:
            raise ConfigError(_dotted(path[:MAX_DEPTH], indices=False) or "scenario",
                              Said(f"lists or mappings nested {len(path)} deep (line {line})"),
                              f"at most {MAX_DEPTH} levels")  # fmt: skip
        open_ids.add(id(node))
        stack.append((None, id(node)))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((child, (*path, k)) for k, child in reversed(list(enumerate(node.value))))
            continue
        seen: dict[str, int] = {}
        for key, child in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else "?"
            if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                if name in seen:
                    raise ConfigError(_dotted((*path, name)),
                                      Said(f"a second value on line {key.start_mark.line + 1}"),
                                      "each key once in a mapping",
                                      hint=f"the first is on line {seen[name]}; YAML would "
                                      "keep the last one silently")  # fmt: skip
                seen[name] = key.start_mark.line + 1
            stack.append((child, (*path, name)))


def load_yaml(text: str, source: str = "the YAML text") -> Any:
    """Parse YAML text with the scenario loader (safe: no tag runs code; YAML 1.2 scalars).

    Args:
        text: The YAML text.
        source: What the text is, for messages (e.g. the file name).

    Raises:
        yaml.YAMLError: the text is not YAML (the error's marks say where).
        ConfigError: a key given twice in a mapping, too many values (an alias bomb), an
            alias that contains itself, too deep a nesting (:func:`_check_nodes`).
    """
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_nodes(node, source)
        return loader.construct_document(node)
    except RecursionError:  # the pure-Python parser on deep nesting (libyaml refuses it)
        raise ConfigError("scenario", source, f"at most {MAX_DEPTH} levels of nesting") from None
    finally:
        loader.dispose()


def dump_yaml(data: Any) -> str:
    """YAML text of plain data (mappings, lists, scalars), keys in their order (safe: no tags)."""
    return yaml.safe_dump(data, sort_keys=False)


def _decode(raw: bytes, source: str) -> str:
    """The text of a scenario file's bytes: UTF-8 (a byte order mark is skipped)."""
    for bom, encoding in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                          (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):  # fmt: skip
        if raw.startswith(bom):
            raise ConfigError("scenario", source, "a UTF-8 text file",
                              hint=f"this one is {encoding}: save it as UTF-8")  # fmt: skip
    if b"\x00" in raw:
        line = raw[: raw.index(b"\x00")].count(b"\n") + 1
        raise ConfigError("scenario", source, "a UTF-8 text file",
                          hint=f"a NUL byte on line {line}: UTF-16 or not a text file; save it "
                          "as UTF-8")  # fmt: skip
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ConfigError("scenario", source, "a UTF-8 text file",
                          hint=f"byte 0x{raw[err.start]:02x} on line {line} is not UTF-8; save "
                          "the file as UTF-8") from None  # fmt: skip


def read_scenario_text(path: str | Path) -> str:
    """The text of a scenario (or sweep) file, checked before it is parsed.

    Raises:
        ConfigError: the file is missing or not a file, larger than :data:`MAX_FILE_BYTES`, or
            not UTF-8 text (UTF-16, NUL bytes, bytes that are not UTF-8).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError("scenario", str(p), "an existing YAML file")
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise ConfigError("scenario", str(p), "a file that can be read",
                          hint=err.strerror or str(err)) from None  # fmt: skip
    if len(raw) > MAX_FILE_BYTES:
        size = max(p.stat().st_size, len(raw))
        raise ConfigError("scenario", str(p), f"a scenario file of at most "
                          f"{MAX_FILE_BYTES / 1e6:g} MB", hint=f"this one has "
                          f"{size / 1e6:.3g} MB")  # fmt: skip
    return _decode(raw, str(p))


def _yaml_problem(err: yaml.YAMLError) -> str:
    """``parse error at line 3: mapping values are not allowed here`` for a YAML error."""
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    where = f"line {mark.line + 1}" if mark is not None else "?"
    problem = getattr(err, "problem", None) or getattr(err, "reason", None) or ""
    problem = " ".join(str(problem).split())[:100]
    return f"parse error at {where}" + (f": {problem}" if problem else "")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a YAML scenario file.

    Raises:
        ConfigError: the file is missing, too large, not UTF-8 or not YAML
            (:func:`read_scenario_text`, :func:`load_yaml`), or has a bad field.
    """
    data = read_yaml_file(path, "scenario")
    from adcc.scenario.schema import parse_scenario

    return parse_scenario(data)


def read_yaml_file(path: str | Path, field: str) -> Any:
    """The hardened YAML of a file the project reads (a scenario, a sweep file).

    Raises:
        ConfigError: named ``field``: the file is missing, too large, not UTF-8 or not YAML
            (what is wrong and where: a duplicate key names the key and its line).
    """
    try:
        text = read_scenario_text(path)
    except ConfigError as err:  # the same checks, named for this file
        raise ConfigError(field, err.value, err.expected, hint=err.hint) from None
    try:
        return load_yaml(text, source=str(path))
    except yaml.YAMLError as err:
        raise ConfigError(field, str(path), f"valid YAML ({_yaml_problem(err)})") from None
