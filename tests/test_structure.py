"""The size rules of docs/architecture.md as a check: one concept per module, small functions.

Across ``src/adcc`` no module is over 800 lines and no function (docstring included) over 100;
in the scenario package no file is over 500 lines and no function over 80 (issue 21, item 3).
"""

from __future__ import annotations

import ast

from conftest import REPO

SRC = REPO / "src" / "adcc"


def _limits(parts: tuple[str, ...]) -> tuple[int, int]:
    return (500, 80) if "scenario" in parts else (800, 100)


def _too_large() -> list[str]:
    out = []
    for path in sorted(SRC.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        module_limit, function_limit = _limits(path.relative_to(SRC).parts)
        lines = text.count("\n")
        name = path.relative_to(REPO)
        if lines > module_limit:
            out.append(f"{name}: {lines} lines (at most {module_limit})")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                size = node.end_lineno - node.lineno + 1
                if size > function_limit:
                    out.append(f"{name}:{node.lineno} {node.name}: {size} lines "
                               f"(at most {function_limit})")  # fmt: skip
    return out


def test_modules_and_functions_stay_small():
    assert _too_large() == []


def test_the_size_check_sees_a_large_function(tmp_path, monkeypatch):
    """The check is not blind: a 101-line function in a copy of the tree is reported."""
    pkg = tmp_path / "src" / "adcc"
    pkg.mkdir(parents=True)
    body = "\n".join(f"    x{i} = {i}" for i in range(100))
    (pkg / "big.py").write_text(f"def big():\n{body}\n", encoding="utf-8")
    monkeypatch.setattr(__import__(__name__), "SRC", pkg)
    monkeypatch.setattr(__import__(__name__), "REPO", tmp_path)
    assert _too_large() == ["src/adcc/big.py:1 big: 101 lines (at most 100)"]
