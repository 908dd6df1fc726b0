"""The catalogue's resource cases as a user's machine runs them (issue 25, item 7).

The cases that ask a sweep or a study for more than a machine has (huge grids, sample counts,
worker counts) run as separate ``adcc`` processes under an address-space
limit (``RLIMIT_AS``) and a wall-time limit: each must answer with its one-line error and exit
code 2 within the limits, having started no worker process (the refusal comes before the
pool). ``tests/test_bad_inputs.py`` runs every case in-process with a Python memory budget.
"""

from __future__ import annotations

import os
import resource
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from test_bad_inputs import CASES, LINE, commands, materialise, read_header

#: Address space a case may map [bytes]: numba, LLVM and Pinocchio map about 1.5 GiB at start.
ADDRESS_SPACE = 3 * 2**30
#: Seconds a case may take, start-up of Python included.
WALL_LIMIT = 60.0
#: The cases of commands that start work beside the run (a pool, a grid, a store): the
#: ``option`` class and the sweeps' and studies' caps (the run's own caps are timed and
#: measured in-process by tests/test_bad_inputs.py).
LIMITED = [p for p in CASES if p.name.startswith(("option-", "cap-sweep-", "cap-study-"))]


def _limit() -> None:  # in the child, before exec
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


@pytest.mark.parametrize("path", LIMITED, ids=[p.stem for p in LIMITED])
def test_resource_case_answers_within_the_limits(path: Path, tmp_path):
    head = read_header(path)
    folder = tmp_path / "case"
    folder.mkdir()
    case = materialise(path, head, folder)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    for argv in commands(head, case, folder):
        proc = subprocess.run([sys.executable, "-m", "adcc", *argv], cwd=folder, env=env,
                              capture_output=True, text=True, timeout=WALL_LIMIT,
                              preexec_fn=_limit)  # fmt: skip
        line = proc.stderr.rstrip("\n")
        assert proc.returncode == int(head["exit"]), (shlex.join(argv), proc.stderr[-600:])
        assert proc.stdout == "" and proc.stderr.count("\n") == 1, proc.stderr[-600:]
        match = LINE.fullmatch(line)
        assert match and match["field"] == head["field"], line
    assert sorted(p.name for p in folder.iterdir()) == sorted(["urdf", "base.yaml", case.name])


@pytest.mark.parametrize("path", LIMITED, ids=[p.stem for p in LIMITED])
def test_resource_case_starts_no_process(path: Path, tmp_path, monkeypatch):
    """The same cases in-process: refused before any worker pool or process is started (the
    process limit a user's machine would set; this machine runs as root, where RLIMIT_NPROC
    does not bind, so the pools are counted instead)."""
    import multiprocessing

    import adcc.sweep.execute as execute
    from test_bad_inputs import call

    started = []

    class Pool(execute.LocalPool):
        def __init__(self, *args, **kwargs):
            started.append(args)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(execute, "LocalPool", Pool)
    head = read_header(path)
    folder = tmp_path / "case"
    folder.mkdir()
    case = materialise(path, head, folder)
    monkeypatch.chdir(folder)
    for argv in commands(head, case, folder):
        rc, _, stderr = call(argv)
        assert rc == int(head["exit"]), stderr
        assert started == [], started  # refused before the sweep's pool starts
        assert multiprocessing.active_children() == []
