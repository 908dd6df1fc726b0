"""Generated blocks in the Markdown docs: a script writes the text between two markers.

A block is ``<!-- BEGIN GENERATED key -->`` … ``<!-- END GENERATED key -->``; the scripts that
make the docs' tables (``benchmarks/docs_comparison.py``, ``benchmarks/practice_summary.py``) write
them, and ``tests/test_docs_figures.py`` checks them against the scripts' output.
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _pattern(key: str) -> re.Pattern:
    k = re.escape(key)
    return re.compile(rf"(<!-- BEGIN GENERATED {k} -->\n)(.*?)(<!-- END GENERATED {k} -->)", re.S)


def read_block(path: Path, key: str) -> str:
    """The text of block ``key`` in ``path``; KeyError if it has none."""
    found = _pattern(key).search(path.read_text(encoding="utf-8"))
    if found is None:
        raise KeyError(f"{path.name} has no block {key!r}")
    return found.group(2)


def write_block(path: Path, key: str, text: str) -> None:
    """Replace the text of block ``key`` in ``path`` (which must have it)."""
    old = path.read_text(encoding="utf-8")
    pattern = _pattern(key)
    if pattern.search(old) is None:
        raise KeyError(f"{path.name} has no block {key!r}")
    body = text if text.endswith("\n") else text + "\n"
    path.write_text(pattern.sub(lambda m: m.group(1) + body + m.group(3), old), encoding="utf-8")


def check_or_write(path: Path, key: str, text: str, check: bool) -> int:
    """``check``: print the lines of block ``key`` that differ from ``text`` and return how
    many; else write ``text`` into the block, print it and return 0."""
    if not check:
        write_block(path, key, text)
        print(text)
        return 0
    bad = 0
    old = read_block(path, key)
    for a, b in zip(old.splitlines(), text.splitlines(), strict=False):
        if a != b:
            bad += 1
            print(f"{key}:\n  page: {a}\n  now:  {b}")
    return bad


def measured_on() -> str:
    """``commit <short hash> on <CPU model>, <n> cores`` (for the timing tables' captions)."""
    try:
        commit = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "src"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        commit += " (with uncommitted changes in src/)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"commit {commit} on {cpu}, {os.cpu_count()} cores"
