"""adcc ships ``py.typed``: every public function of ``src/adcc`` annotates its parameters and
its return (``mypy src/adcc`` checks them; this test keeps them there).

A function is public when its name has no leading underscore and it is defined at a module's
top level or in a public class (methods: ``self``/``cls`` need no annotation). Functions inside
functions are not API and are not checked.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "adcc"


def untyped_functions(source: str, module: str) -> list[str]:
    """``module:qualified.name`` of each public function of ``source`` that lacks a parameter
    or return annotation."""
    found: list[str] = []

    def visit(node: ast.AST, prefix: str, in_class: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef) and not child.name.startswith("_"):
                visit(child, f"{prefix}{child.name}.", True)
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                if child.name.startswith("_"):
                    continue
                args = child.args
                params = [*args.posonlyargs, *args.args]
                static = any(isinstance(d, ast.Name) and d.id == "staticmethod"
                             for d in child.decorator_list)  # fmt: skip
                if in_class and not static and params:
                    params = params[1:]  # self / cls
                params += [*args.kwonlyargs, *(a for a in (args.vararg, args.kwarg) if a)]
                if child.returns is None or any(a.annotation is None for a in params):
                    found.append(f"{module}:{prefix}{child.name}")

    visit(ast.parse(source), "", False)
    return found


def _all_untyped() -> set[str]:
    out: set[str] = set()
    for path in sorted(SRC.rglob("*.py")):
        module = ".".join(("adcc", *path.relative_to(SRC).with_suffix("").parts))
        out.update(untyped_functions(path.read_text(encoding="utf-8"), module))
    return out


def test_the_check_finds_untyped_public_functions():
    source = (
        "def f(x: int) -> int: ...\n"
        "def g(x) -> int: ...\n"
        "def h(x: int): ...\n"
        "def k(*args: int, **kw) -> None: ...\n"
        "def _private(x): ...\n"
        "class A:\n"
        "    def m(self, y: float) -> float: ...\n"
        "    def n(self, y): ...\n"
        "    @staticmethod\n"
        "    def s(y) -> None: ...\n"
        "    def _p(self, y): ...\n"
        "class _B:\n"
        "    def m(self, y): ...\n"
        "def outer() -> None:\n"
        "    def inner(z): ...\n"
    )
    assert untyped_functions(source, "m") == ["m:g", "m:h", "m:k", "m:A.n", "m:A.s"]


def test_public_functions_are_annotated():
    missing = sorted(_all_untyped())
    assert not missing, f"public functions without annotations: {missing}"
