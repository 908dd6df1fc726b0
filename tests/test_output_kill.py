"""``kill -9`` during the write of an output set (issue 21, item 6: one output writer).

Each command (``adcc run``, ``compare``, ``sweep``, ``study residual``) is run in a subprocess
whose :func:`adcc.output._phase` hook stops it at a chosen step of the write (the new folder
complete and fsync'd; the folders exchanged; the old set moved aside where there is no
exchange); the test then kills it with SIGKILL and finds the folder holding exactly the old set
or exactly the new one (every file and its bytes), and the next run cleaning what the killed
one left. The journal of a sweep keeps every row written (fsync'd) before a kill.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import adcc.output
from adcc.cli import main
from conftest import PLANAR2, short_scenario, write_yaml

#: The sweep's working state, carried from set to set (not part of a set).
WORKSPACE = {".journal", "series"}

#: The program the killed commands run: the hook records the new set when it is complete
#: (``<mark>.new``), and at the step ``ADCC_TEST_KILL_AT`` writes ``<mark>`` and waits.
WRAPPER = textwrap.dedent("""
    import os, pickle, sys, time
    from pathlib import Path
    import adcc.output as output

    at, mark = os.environ["ADCC_TEST_KILL_AT"], Path(os.environ["ADCC_TEST_MARK"])
    if os.environ.get("ADCC_TEST_NO_EXCHANGE"):
        output._exchange = lambda a, b: False

    def snapshot(folder):
        return {str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes())
                for p in sorted(folder.rglob("*"))
                if p.relative_to(folder).parts[0] not in {".journal", "series"}}

    def phase(name, folder):
        if name == "ready":
            Path(str(mark) + ".new").write_bytes(pickle.dumps(snapshot(folder)))
        if name == at:
            mark.write_text(name)
            time.sleep(300)

    output._phase = phase
    from adcc.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def snapshot(folder: Path) -> dict:
    """Every entry below ``folder`` but the sweep's working state, with its bytes."""
    return {str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes())
            for p in sorted(folder.rglob("*"))
            if p.relative_to(folder).parts[0] not in WORKSPACE}  # fmt: skip


def beside(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name)


def call(argv: list[str]) -> int:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return main(argv)


def kill_at(step: str, argv: list[str], tmp_path: Path, exchange: bool = True) -> dict:
    """Run ``adcc <argv>`` until the writer reaches ``step``, SIGKILL it (with its workers), and
    return the new set it had written."""
    mark = tmp_path / f"mark-{step}"
    env = dict(os.environ, ADCC_TEST_KILL_AT=step, ADCC_TEST_MARK=str(mark))
    if not exchange:
        env["ADCC_TEST_NO_EXCHANGE"] = "1"
    proc = subprocess.Popen([sys.executable, "-c", WRAPPER, *argv], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not mark.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert mark.exists(), proc.stderr.read().decode()[-2000:] if proc.poll() else "late"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # pragma: no cover
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    return pickle.loads(Path(f"{mark}.new").read_bytes())


def _commands(tmp_path: Path) -> dict:
    """Per command: (argv of the old set, argv of the new one); they write different sets."""
    a = write_yaml(tmp_path / "a.yaml", short_scenario(PLANAR2, duration=0.03))
    b = write_yaml(tmp_path / "b.yaml", short_scenario(PLANAR2, duration=0.04))
    out = str(tmp_path / "w" / "out")  # alone in its parent: what is beside it is the writer's
    sweep = {"base": "a.yaml", "grid": {"surface.stiffness": [3.0e3, 5.0e3]}}
    sa = write_yaml(tmp_path / "sa.yaml", sweep)
    sb = write_yaml(tmp_path / "sb.yaml", dict(sweep, grid={"surface.stiffness": [4.0e3]}))
    study = ["study", "residual", str(a), "--lambda-f", "1", "--duration", "0.05", "--out",
             out, "--workers", "1", "--quiet", "--stiffness"]  # fmt: skip
    return {
        "run": (["run", str(a), "--out", out, "--no-plots", "--quiet"],
                ["run", str(b), "--out", out, "--no-plots", "--quiet"]),
        "compare": (["compare", str(a), "--controllers", "pd,pid", "--out", out, "--no-plots",
                     "--quiet"],
                    ["compare", str(b), "--controllers", "pd", "--out", out, "--no-plots",
                     "--quiet"]),
        "sweep": (["sweep", str(sa), "--out", out, "--workers", "1", "--no-plots", "--quiet"],
                  ["sweep", str(sb), "--out", out, "--workers", "1", "--no-plots", "--quiet"]),
        "study": ([*study, "3e3"], [*study, "5e3"]),
    }  # fmt: skip


@pytest.mark.parametrize("command", ["run", "compare", "sweep", "study"])
def test_a_killed_write_leaves_the_old_set_or_the_new_one_and_the_next_run_cleans_up(
    command, tmp_path
):
    old_argv, new_argv = _commands(tmp_path)[command]
    out = tmp_path / "w" / "out"
    assert call(old_argv) == 0
    (out / "notes.txt").write_text("the user's")  # carried from set to set
    old = snapshot(out)
    assert "notes.txt" in old and len(old) >= 3

    # killed with the new folder complete and fsync'd, before the exchange: the old set
    new = kill_at("ready", new_argv, tmp_path)
    assert new != old and "notes.txt" in new
    assert snapshot(out) == old
    assert beside(out) and all(n.startswith(".out.adcc-new-") for n in beside(out))

    # killed just after the exchange: the new set, the old one beside it (under the new name)
    new = kill_at("swapped", new_argv, tmp_path)
    assert snapshot(out) == new != old
    assert set(new) - set(old) or any(new[k] != old[k] for k in old)  # another set
    assert beside(out)

    # the next write removes what the killed ones left (its first step), and writes its set
    if command in ("run", "compare"):
        assert call(new_argv) == 0
        assert set(snapshot(out)) == set(new)
    else:  # (a sweep's rerun starts its workers: the first step alone, to keep the test short)
        from adcc.sweep.store import set_names

        adcc.output.recover(out, set_names)
        assert snapshot(out) == new
    assert beside(out) == []
    assert (out / "notes.txt").read_text() == "the user's"


def test_killed_between_the_two_renames_the_old_set_waits_aside_and_comes_back(tmp_path):
    """Where there is no exchange, the folder is missing for the time of two renames; a kill
    there leaves the complete old set aside, which the next run puts back before its own."""
    old_argv, new_argv = _commands(tmp_path)["run"]
    out = tmp_path / "w" / "out"
    assert call(old_argv) == 0
    (out / "notes.txt").write_text("the user's")
    old = snapshot(out)
    kill_at("aside", new_argv, tmp_path, exchange=False)
    assert not out.exists()
    aside = [out.parent / n for n in beside(out) if n.startswith(".out.adcc-old-")]
    assert len(aside) == 1 and snapshot(aside[0]) == old
    adcc.output.recover(out, adcc.run._adcc_names)  # the first step of the next write
    assert snapshot(out) == old and beside(out) == []


_PHASES = ["begin", "written", "ready", "swapped", "aside", "cleaned"]


@pytest.mark.parametrize("step", _PHASES)
def test_the_writer_killed_at_every_step(step, tmp_path):
    """The writer alone (a set of three files, one of them in a folder), killed at each of
    its steps, with and without the exchange."""
    program = textwrap.dedent("""
        import os, signal, sys
        from pathlib import Path
        import adcc.output as output
        step, out = sys.argv[1], Path(sys.argv[2])
        if step == "aside":
            output._exchange = lambda a, b: False
        def phase(name, folder):
            if name == step:
                os.kill(os.getpid(), signal.SIGKILL)
        output._phase = phase
        def fill(tmp):
            (tmp / "a.txt").write_text("new a")
            (tmp / "sub").mkdir()
            (tmp / "sub" / "b.txt").write_text("new b")
            return ["a.txt", "sub"]
        output.replace_folder(out, fill, output.static_names(["a.txt", "sub", "c.txt"]))
    """)
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.txt").write_text("old a")
    (out / "c.txt").write_text("old c")  # not in the new set: gone with the old one
    (out / "mine.txt").write_text("the user's")
    old = snapshot(out)
    new = {"a.txt": b"new a", "mine.txt": b"the user's", "sub": None, "sub/b.txt": b"new b"}
    proc = subprocess.run([sys.executable, "-c", program, step, str(out)], capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    ours = adcc.output.static_names(["a.txt", "sub", "c.txt"])
    if step == "aside":
        assert not out.exists()
    else:
        assert snapshot(out) == (new if step in ("swapped", "cleaned") else old)
    adcc.output.recover(out, ours)
    assert snapshot(out) == (new if step in ("swapped", "cleaned") else old)
    assert beside(out) == []


# ------------------------------------------------------------------------------ journal

JOURNAL_WRAPPER = textwrap.dedent("""
    import json, os, sys, time
    from pathlib import Path
    import adcc.sweep.store as store
    log = Path(os.environ["ADCC_TEST_LOG"])
    real = store.fsync_path
    def fsync_path(path):
        real(path)
        if Path(path).name == ".journal":  # the batch's rows are on the disk now
            done = sorted(p.stem for p in Path(path).glob("*.json"))
            log.write_text(json.dumps(done))
            if len(done) >= 3:
                time.sleep(300)
    store.fsync_path = fsync_path
    from adcc.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def test_every_row_journaled_before_a_kill_is_readable_after_it(tmp_path):
    write_yaml(tmp_path / "a.yaml", short_scenario(PLANAR2, duration=0.03))
    sweep = write_yaml(tmp_path / "s.yaml", {"base": "a.yaml",
                       "grid": {"surface.stiffness": [3e3, 4e3, 5e3, 6e3, 7e3, 8e3]}})  # fmt: skip
    out = tmp_path / "out"
    log = tmp_path / "log.json"
    argv = ["sweep", str(sweep), "--out", str(out), "--workers", "1", "--no-plots", "--quiet"]
    proc = subprocess.Popen([sys.executable, "-c", JOURNAL_WRAPPER, *argv],
                            env=dict(os.environ, ADCC_TEST_LOG=str(log)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while proc.poll() is None and time.monotonic() < deadline:
            if log.exists() and len(json.loads(log.read_text() or "[]")) >= 3:
                break
            time.sleep(0.01)
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # pragma: no cover
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    durable = json.loads(log.read_text())
    assert len(durable) >= 3
    present = {p.stem: json.loads(p.read_text()) for p in (out / ".journal").glob("*.json")}
    assert set(durable) <= set(present)
    assert all(row["point_id"] == stem and row["status"] == "ok" for stem, row in present.items())
    from adcc.sweep.store import Journal

    assert set(Journal(out).load()) == set(present)  # every entry is a whole row
    rc = call(argv)  # the resumed sweep runs only the others
    assert rc == 0
    assert len(Journal(out).load()) == 6
    assert not list((out / ".journal").glob(".*"))


def test_a_failed_journal_write_is_raised_in_the_callers_thread(tmp_path, monkeypatch):
    import adcc.sweep.store as store

    def fail(path, data, sync=False):
        raise OSError(28, "No space left on device", str(path))

    journal = store.Journal(tmp_path)
    journal.add({"point_id": "a", "controller": "pd", "status": "ok"})  # a row (valid_row)
    journal.flush()
    assert json.loads((tmp_path / ".journal" / "a.json").read_text())["status"] == "ok"
    monkeypatch.setattr(store, "atomic_write_bytes", fail)
    journal.add({"point_id": "b", "controller": "pd", "status": "ok"})
    with pytest.raises(OSError, match="No space"):
        journal.flush()
    journal.close()
    assert set(store.Journal(tmp_path).load()) == {"a"}
