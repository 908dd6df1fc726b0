"""The catalogue of bad input: ``tests/bad_inputs/*.yaml``, one case a file (issue 9, item 7).

Each file is a scenario with one defect (or a file that is not a scenario at all); its first
comment lines say what it is::

    # <what the case is>
    # field: <the field the error line must name>
    # exit: 2
    # expect: <substring> | <substring>        (optional: words the line must contain)
    # argv: run {case} --out /proc/x --quiet   (optional; default: validate, then run)
    # repeat: {"@@X@@": ["x", 50000000]}       (optional: text too big to keep in the repo)

``{case}`` is the case file and ``{dir}`` the folder it is run in (a copy of the catalogue's
``urdf/`` folder beside it; relative URDF paths are read from there). Every case, through
:func:`adcc.cli.main`, exits with its code and prints exactly one line
``adcc: error: <field>: got <value>, expected <what is valid>``, naming the case's field, in a
few seconds and a bounded amount of memory, prints nothing else (not even from C++ code, on
the file descriptors), and writes nothing (the folder it runs in is unchanged, no ``runs/``
folder, nothing outside).
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shlex
import shutil
import time
import tracemalloc
from pathlib import Path

import pytest

from adcc.cli import main

CATALOGUE = Path(__file__).resolve().parent / "bad_inputs"
CASES = sorted(CATALOGUE.glob("*.yaml"))
#: The one-line error of the command line.
LINE = re.compile(r"adcc: error: (?P<field>\S+): got (?P<value>.*?), expected (?P<expected>.+)")
#: Seconds a case may take (both commands), once the laws are compiled.
TIME_LIMIT = 5.0
#: Bytes of Python and NumPy memory a case may allocate at its peak.
MEMORY_LIMIT = 64 * 2**20
#: The longest error line (values echoed in it are cut short).
LINE_LIMIT = 600
#: Words of pydantic's internals that must not reach the user.
INTERNALS = ("list[", "literal[", "Input should", "input should", "instance of", "function-",
             "union[", "Traceback", "array(", "model_type", "float_type")  # fmt: skip
#: Where the absolute-name case would have written its results.
OUTSIDE = Path("/tmp/adcc-bad-input-absolute")


def read_header(path: Path) -> dict:
    """The case's ``# key: value`` comment lines (before the first line that is not one)."""
    raw = path.read_bytes()
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        text = raw.decode("utf-16")
    elif len(raw) > 1 and raw[1] == 0:  # UTF-16 LE without a byte order mark
        text = raw.decode("utf-16-le", errors="replace")
    else:
        text = raw.decode("latin-1")
    head = {"what": None, "expect": [], "exit": "2"}
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        key, sep, value = line[1:].strip().partition(": ")
        if head["what"] is None:
            head["what"] = line[1:].strip()
        elif sep and key in ("field", "exit", "argv", "repeat"):
            head[key] = value.strip()
        elif sep and key == "expect":
            head["expect"] = [s.strip() for s in value.split(" | ")]
    return head


def materialise(path: Path, head: dict, folder: Path) -> Path:
    """Copy the case (its repeats expanded), the URDF folder and ``base.yaml`` (the valid
    scenario every case edits, for the sweep files' ``base``) into ``folder``."""
    shutil.copytree(CATALOGUE / "urdf", folder / "urdf")
    good = (CATALOGUE / "bool-payload.yaml").read_text().replace("payload: true", "payload: 0.5")
    (folder / "base.yaml").write_text(good)
    data = path.read_bytes()
    repeats = json.loads(head.get("repeat", "{}"))
    if repeats:  # in the scenario's lines, not in the comment that says so
        lines = data.split(b"\n")
        for token, (text, count) in repeats.items():
            lines = [
                line
                if line.startswith(b"#")
                else line.replace(token.encode(), text.encode() * count)
                for line in lines
            ]
        data = b"\n".join(lines)
    target = folder / path.name
    target.write_bytes(data)
    return target


def snapshot(folder: Path) -> dict:
    """Every file and folder below ``folder`` with its size and modification time."""
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}  # fmt: skip


def call(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except Exception as exc:  # a traceback would reach the user
            return -1, out.getvalue(), f"Traceback: {type(exc).__name__}: {exc}"[:2000]
    return rc, out.getvalue(), err.getvalue()


def commands(head: dict, case: Path, folder: Path) -> list[list[str]]:
    if "argv" in head:
        argv = head["argv"].format(case=case, dir=folder)
        return [shlex.split(argv)]
    return [["validate", str(case)], ["run", str(case), "--quiet", "--no-plots"]]


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """Validate the scenario every case is an edit of (it is valid), with known and with
    unknown stiffness and with a gap, so that both planners' laws and the surface regions' are
    compiled before the cases are timed."""
    folder = tmp_path_factory.mktemp("warm")
    text = (CATALOGUE / "bool-payload.yaml").read_text().replace("payload: true", "payload: 0.5")
    unknown = "controller: {stiffness: unknown}\n"
    gap = text.replace("stiffness: 1.0e4}", "stiffness: 1.0e4, gaps: [{from: 0.02, to: 0.03}]}")
    for name, body in (("good.yaml", text), ("good-unknown.yaml", text + unknown),
                       ("good-gap.yaml", gap)):  # fmt: skip
        path = folder / name
        path.write_text(body)
        rc, stdout, stderr = call(["validate", str(path)])
        assert rc == 0, stderr
        assert stdout.startswith(f"{path}: ok")


def test_the_catalogue_is_large_and_covers_every_class():
    assert len(CASES) >= 80
    classes = {}
    for path in CASES:
        classes.setdefault(path.name.split("-")[0], []).append(path.name)
    want = {"file", "name", "bool", "text", "nan", "inf", "range", "cap", "type", "urdf", "plan",
            "out", "option"}  # fmt: skip
    assert want <= set(classes), sorted(want - set(classes))
    for path in CASES:
        head = read_header(path)
        assert head.get("field"), f"{path.name}: no '# field:' line"
        assert head["what"], path.name


def test_the_base_of_the_cases_runs(tmp_path):
    """The cases are edits of a valid scenario: without its defect a case runs (so a case
    fails for its defect, not for the scenario around it)."""
    text = (CATALOGUE / "bool-payload.yaml").read_text().replace("payload: true", "payload: 0.5")
    path = tmp_path / "good.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    rc, _, stderr = call(["run", str(path), "--out", str(out), "--quiet", "--no-plots"])
    assert rc == 0, stderr
    assert (out / "metrics.json").is_file()


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_bad_input(path, warm, tmp_path, monkeypatch, capfd):
    head = read_header(path)
    folder = tmp_path / "case"
    folder.mkdir()
    case = materialise(path, head, folder)
    monkeypatch.chdir(folder)
    before = snapshot(folder)
    for argv in commands(head, case, folder):
        tracemalloc.start()
        t0 = time.perf_counter()
        try:
            rc, stdout, stderr = call(argv)
            elapsed = time.perf_counter() - t0
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        line = stderr.rstrip("\n")
        leaked = capfd.readouterr()  # written past sys.stderr (C++: urdfdom, tinyxml)
        assert leaked.err == "" and leaked.out == "", leaked
        assert rc == int(head["exit"]), (argv[0], stderr[:600])
        assert stdout == ""
        assert stderr.endswith("\n") and stderr.count("\n") == 1, stderr[:600]
        match = LINE.fullmatch(line)
        assert match, line[:600]
        assert match["field"] == head["field"], line
        assert len(line) <= LINE_LIMIT, line[:LINE_LIMIT] + "..."
        for needle in head["expect"]:
            assert needle in line, (needle, line)
        for word in INTERNALS:
            assert word not in line, (word, line)
        assert elapsed < TIME_LIMIT, (argv[0], elapsed)
        assert peak < MEMORY_LIMIT, (argv[0], peak / 2**20)
        assert snapshot(folder) == before, "a bad input wrote a file"
    assert not OUTSIDE.exists()
