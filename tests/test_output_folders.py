"""Output folders as a whole set (issue 9, item 8) and Ctrl-C (item 7).

A new result replaces the old one in one step (a folder written beside it takes its place),
a reader never sees two runs mixed, a failure or Ctrl-C leaves the old result untouched and
nothing beside it, a killed run's folder is cleaned by the next run, and the files that adcc
did not write are never deleted.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

import adcc.output
import adcc.plots
import adcc.run
from adcc.cli import main
from adcc.exceptions import ConfigError
from adcc.run import DATA_FILES, check_out_dir, run_setup, write_results
from adcc.scenario import build_setup, parse_scenario
from conftest import PLANAR2, REPO, short_scenario, write_yaml

INTERRUPTED = "adcc: interrupted: "


@pytest.fixture(scope="module")
def result():
    """A 30 ms planar2 run (its folder is written many times below)."""
    return run_setup(build_setup(parse_scenario(short_scenario(PLANAR2, duration=0.03))))


def fake_plots(names: list[str], tag: str = ""):
    """A stand-in for :func:`adcc.plots.plot_run` that writes ``names`` quickly, each holding
    ``tag`` (which write it came from)."""

    def plot_run(result, folder):
        for name in names:
            (Path(folder) / name).write_text(f"figure {name} {tag}")
        return list(names)

    return plot_run


def snapshot(folder: Path) -> dict:
    """Every entry below ``folder`` with its bytes (folders: None)."""
    return {str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes())
            for p in sorted(folder.rglob("*"))}  # fmt: skip


def beside(out: Path) -> list[str]:
    """What is beside ``out`` in its parent besides ``out`` itself."""
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name)


def call(argv):
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        rc = main(argv)
    return rc, so.getvalue(), se.getvalue()


def listed(out: Path) -> set[str]:
    return set(json.loads((out / "metrics.json").read_text())["files"])


# ------------------------------------------------------------------ one step, whole set


def test_a_new_result_replaces_the_old_one_in_one_step(result, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(adcc.plots, "plot_run", fake_plots(["force.png", "torques.png"]))
    write_results(result, out)
    figures = {"force.png", "torques.png", "report.html"}  # the page comes with the figures
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, *figures}
    assert listed(out) == {*DATA_FILES, *figures}
    (out / "notes.txt").write_text("mine")
    (out / "mine").mkdir()
    (out / "mine" / "data.csv").write_text("1,2")
    inode = out.stat().st_ino
    written = write_results(result, out, plots=False)
    # the folder itself was replaced (not edited file by file) ...
    assert out.stat().st_ino != inode
    # ... by exactly this run's files, and the user's entries came along untouched
    assert sorted(p.name for p in written) == sorted(DATA_FILES)
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, "notes.txt", "mine"}
    assert listed(out) == set(DATA_FILES)
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "mine" / "data.csv").read_text() == "1,2"
    assert beside(out) == []


def test_a_reader_never_sees_two_runs_mixed(result, tmp_path, monkeypatch):
    """A reader that holds the folder open while it lists and reads it, and finds it is still
    the current folder afterwards, sees exactly one run's files (its metrics.json's list),
    every figure from that same write."""
    out = tmp_path / "out"
    sets = [["force.png", "torques.png", "joint_errors.png"], ["position_error.png"]]
    monkeypatch.setattr(adcc.plots, "plot_run", fake_plots(sets[0], "w0"))
    write_results(result, out)
    (out / "notes.txt").write_text("mine")
    done = threading.Event()
    seen, problems = [], []

    def read_once():
        try:
            fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
        except FileNotFoundError:
            problems.append("the folder was missing")
            return
        try:
            inode = os.fstat(fd).st_ino
            if os.stat(out).st_ino != inode:
                return
            names = set(os.listdir(fd))
            with open(os.open("metrics.json", os.O_RDONLY, dir_fd=fd)) as fh:
                files = set(json.load(fh)["files"])
            tags = set()
            for name in names - set(DATA_FILES) - {"notes.txt", "report.html"}:
                with open(os.open(name, os.O_RDONLY, dir_fd=fd)) as fh:
                    tags.add(fh.read().split()[-1])
            if os.stat(out).st_ino != inode:  # replaced meanwhile: this look is not current
                return
            seen.append(len(tags))
            if names != files | {"notes.txt"} or len(tags) > 1:
                problems.append((sorted(names), sorted(files), sorted(tags)))
        except FileNotFoundError:
            if os.stat(out).st_ino == inode:
                problems.append("a file of the current folder vanished")
        finally:
            os.close(fd)

    def reader():
        while not done.is_set():
            read_once()

    thread = threading.Thread(target=reader)
    thread.start()
    try:
        for k in range(1, 25):
            monkeypatch.setattr(adcc.plots, "plot_run", fake_plots(sets[k % 2], f"w{k}"))
            write_results(result, out)
    finally:
        done.set()
        thread.join()
    assert problems == []
    assert len(seen) > 10
    assert beside(out) == []


# --------------------------------------------------------------- failures and Ctrl-C


def _raise_in_plots(exc):
    def plot_run(result, folder):
        (Path(folder) / "force.png").write_text("half")
        raise exc

    return plot_run


def _raise_at_exchange(a, b):
    raise OSError(5, "Input/output error", str(b))


@pytest.mark.parametrize("where", ["plots", "interrupt-in-plots", "exchange", "renames"])
def test_a_failure_leaves_the_old_result_untouched(where, result, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(adcc.plots, "plot_run", fake_plots(["force.png"], "old"))
    write_results(result, out)
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    if where == "plots":
        monkeypatch.setattr(adcc.plots, "plot_run", _raise_in_plots(RuntimeError("boom")))
    elif where == "interrupt-in-plots":
        monkeypatch.setattr(adcc.plots, "plot_run", _raise_in_plots(KeyboardInterrupt()))
    elif where == "exchange":  # the user's notes.txt was moved over: it must come back
        monkeypatch.setattr(adcc.output, "_exchange", _raise_at_exchange)
    else:  # no exchange on this system, and the second rename fails
        monkeypatch.setattr(adcc.output, "_exchange", lambda a, b: False)
        real_rename = os.rename

        def rename(src, dst):
            if ".adcc-new-" in str(src) and Path(dst) == out:
                raise OSError(5, "Input/output error", str(dst))
            return real_rename(src, dst)

        monkeypatch.setattr(adcc.output.os, "rename", rename)
    with pytest.raises((RuntimeError, KeyboardInterrupt, OSError)):
        write_results(result, out)
    assert snapshot(out) == before
    assert beside(out) == []


def test_without_an_exchange_the_folder_is_replaced_by_two_renames(result, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(adcc.output, "_exchange", lambda a, b: False)
    monkeypatch.setattr(adcc.plots, "plot_run", fake_plots(["force.png"]))
    write_results(result, out)
    (out / "notes.txt").write_text("mine")
    write_results(result, out, plots=False)
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, "notes.txt"}
    assert beside(out) == []


def test_a_failure_of_a_first_run_leaves_no_folder_at_all(result, tmp_path, monkeypatch):
    out = tmp_path / "a" / "b" / "out"
    monkeypatch.setattr(adcc.plots, "plot_run", _raise_in_plots(RuntimeError("boom")))
    with pytest.raises(RuntimeError):
        write_results(result, out)
    assert list(tmp_path.iterdir()) == []  # not even the parents it made


def test_ctrl_c_during_a_run_ends_with_one_line_and_keeps_the_earlier_result(
    make_scenario, tmp_path, monkeypatch
):
    scenario = make_scenario(duration=0.03)
    out = tmp_path / "out"
    assert call(["run", str(scenario), "--out", str(out), "--quiet", "--no-plots"])[0] == 0
    before = snapshot(out)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    for target, name in ((adcc.run, "run_setup"), (adcc.plots, "plot_run")):
        with monkeypatch.context() as patch:
            patch.setattr(target, name, interrupted)
            rc, _, stderr = call(["run", str(scenario), "--out", str(out), "--quiet"])
        assert rc == 130
        assert stderr.startswith(INTERRUPTED) and stderr.count("\n") == 1, stderr
        assert "Traceback" not in stderr and "earlier" in stderr
        assert snapshot(out) == before
        assert beside(out) == ["scenario.yaml"]


@pytest.fixture
def default_ctrl_c():
    """Python's own Ctrl-C handler for the test (a shell that starts the suite in the
    background ignores SIGINT for it, and Python then installs no handler)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def _default_sigint() -> None:
    """A child's SIGINT as a terminal gives it (``preexec_fn``: see :func:`default_ctrl_c`)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_is_held_while_the_folders_are_swapped(default_ctrl_c):
    held = adcc.output._ctrl_c_deferred
    reached = []
    with pytest.raises(KeyboardInterrupt), held():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the signal is delivered here, and held
        reached.append("end of the block")
    assert reached == ["end of the block"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def _script(body: str) -> str:
    """A Python program that builds the 30 ms planar2 result and runs ``body``."""
    return textwrap.dedent(f"""
        import os, signal, sys
        from pathlib import Path
        sys.path.insert(0, {str(REPO / "tests")!r})
        import adcc.output, adcc.plots, adcc.run
        from adcc.run import run_setup, write_results
        from adcc.scenario import build_setup, parse_scenario
        from conftest import PLANAR2, short_scenario
        result = run_setup(build_setup(parse_scenario(short_scenario(PLANAR2, duration=0.03))))
        out = Path(sys.argv[1])
        def die(*args, **kwargs):
            os.kill(os.getpid(), signal.SIGKILL)
    """) + textwrap.dedent(body)


def _run_killed(body: str, out: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", _script(body), str(out)], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.returncode == -signal.SIGKILL, proc.stderr[-2000:]


@pytest.mark.parametrize(
    "when", ["writing", "swapping", "swapping-without-links", "between-renames"]
)
def test_a_killed_run_leaves_the_old_result_and_the_next_run_cleans_up(
    when, result, tmp_path, monkeypatch
):
    out = tmp_path / "out"
    monkeypatch.setattr(adcc.plots, "plot_run", fake_plots(["force.png"], "old"))
    write_results(result, out)
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    body = {
        # a figure written, then the kill
        "writing": """
            def plots(result, folder):
                (Path(folder) / "force.png").write_text("new")
                die()
            adcc.plots.plot_run = plots
            write_results(result, out)
        """,
        # the new folder complete (the user's notes.txt linked into it), then the kill
        "swapping": """
            adcc.output._exchange = die
            write_results(result, out, plots=False)
        """,
        # where no hard link can be made, notes.txt is moved over just before the swap
        "swapping-without-links": """
            def no_link(*args, **kwargs):
                raise PermissionError(1, "Operation not permitted")
            os.link = no_link
            adcc.output._exchange = die
            write_results(result, out, plots=False)
        """,
        # no exchange: the old set moved aside, then the kill (the folder is missing)
        "between-renames": """
            real = os.rename
            def rename(src, dst):
                real(src, dst)
                if Path(src) == out:
                    die()
            adcc.output._exchange = lambda a, b: False
            adcc.output.os.rename = rename
            write_results(result, out, plots=False)
        """,
    }[when]
    _run_killed(body, out)
    assert len(beside(out)) >= 1, "the killed run left nothing to clean (it did not run?)"
    assert all(name.startswith(".out.adcc-") for name in beside(out))
    if when == "swapping-without-links":
        assert not (out / "notes.txt").exists()  # it waits in the new folder
    elif when != "between-renames":
        assert snapshot(out) == before
    adcc.output.recover(out, adcc.run._adcc_names)  # what the next run does first
    assert snapshot(out) == before
    assert beside(out) == []
    write_results(result, out, plots=False)
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, "notes.txt"}
    assert beside(out) == []


def test_the_folders_of_running_processes_are_left_alone(result, tmp_path):
    out = tmp_path / "out"
    write_results(result, out, plots=False)
    host = adcc.output._host_tag()
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        running = tmp_path / f".out.adcc-new-{host}-{sleeper.pid}-0badcafe"
        elsewhere = tmp_path / f".out.adcc-new-00000000-{os.getpid()}-0badcafe"
        for folder in (running, elsewhere):
            folder.mkdir()
            (folder / "timeseries.npz").write_bytes(b"being written")
        write_results(result, out, plots=False)
        assert running.is_dir() and elsewhere.is_dir()
    finally:
        sleeper.kill()
        sleeper.wait()
    write_results(result, out, plots=False)  # its process is gone now: cleaned
    assert not running.exists()
    assert elsewhere.is_dir()  # another machine's (shared file system): not ours to judge


# ------------------------------------------------------------------- the user's files


def test_files_adcc_did_not_write_are_never_deleted(make_scenario, tmp_path):
    scenario = make_scenario(duration=0.03)
    out = tmp_path / "out"
    out.mkdir()
    (out / "force.png").write_bytes(b"my own figure")
    (out / "notes.txt").write_text("mine")
    rc, _, stderr = call(["run", str(scenario), "--out", str(out), "--quiet", "--no-plots"])
    assert rc == 0, stderr
    assert (out / "force.png").read_bytes() == b"my own figure"
    assert (out / "notes.txt").read_text() == "mine"
    assert "force.png" not in listed(out)
    # a run that would write its own force.png refuses, in one line, and changes nothing
    before = snapshot(out)
    rc, stdout, stderr = call(["run", str(scenario), "--out", str(out), "--quiet"])
    assert rc == 2 and stdout == ""
    assert stderr.startswith("adcc: error: --out: got ") and stderr.count("\n") == 1
    assert "force.png" in stderr
    assert snapshot(out) == before
    assert beside(out) == ["scenario.yaml"]


def test_a_folder_of_an_older_adcc_is_replaced_and_the_users_files_kept(result, tmp_path):
    """An adcc before the ``files`` list wrote only the contract's names: those are replaced,
    every other entry is kept."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text(json.dumps({"status": "ok", "adcc_version": "0.1"}))
    for name in ("force.png", "generator.png", "units.json"):
        (out / name).write_text("old run")
    (out / "notes.txt").write_text("mine")
    write_results(result, out, plots=False)
    assert {p.name for p in out.iterdir()} == {*DATA_FILES, "notes.txt"}
    assert (out / "notes.txt").read_text() == "mine"


def test_the_folder_keeps_its_mode_and_a_link_to_it_stays_a_link(result, tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    os.chmod(real, 0o750)
    link = tmp_path / "link"
    link.symlink_to(real)
    written = write_results(result, link, plots=False)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert {p.name for p in real.iterdir()} == set(DATA_FILES)
    assert all(p.parent == link for p in written)
    assert stat.S_IMODE(real.stat().st_mode) == 0o750


# ------------------------------------------------------------------- checked before


@pytest.mark.parametrize("kind", ["proc", "file", "below-file", "cwd", "parent-of-cwd"])
def test_an_output_folder_that_cannot_take_a_result_is_refused(kind, tmp_path, monkeypatch):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "work" / "deep").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "work" / "deep")
    out = {"proc": Path("/proc/adcc-out"), "file": tmp_path / "afile",
           "below-file": tmp_path / "afile" / "sub", "cwd": Path("."),
           "parent-of-cwd": tmp_path / "work"}[kind]  # fmt: skip
    before = snapshot(tmp_path)
    with pytest.raises(ConfigError) as info:
        check_out_dir(out)
    assert info.value.field == "--out"
    assert snapshot(tmp_path) == before


def test_out_under_proc_is_refused_before_the_run(make_scenario, tmp_path):
    scenario = make_scenario(duration=20.0)  # 20 s of simulation if it were run first
    t0 = time.perf_counter()
    rc, stdout, stderr = call(["run", str(scenario), "--out", "/proc/adcc-out", "--quiet"])
    assert rc == 2 and stdout == "" and stderr.startswith("adcc: error: --out: got '/proc")
    assert time.perf_counter() - t0 < 5.0


# ----------------------------------------------------------------- a real Ctrl-C


def test_ctrl_c_on_the_command_line_prints_one_line_and_keeps_the_result(tmp_path):
    data = short_scenario(PLANAR2, {"name": "long-run"}, duration=300.0)
    scenario = write_yaml(tmp_path / "long.yaml", data)
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text(json.dumps({"adcc_version": "x", "files": []}))
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    proc = subprocess.Popen([sys.executable, "-m", "adcc", "run", str(scenario), "--out",
                             str(out), "--no-plots"], stderr=subprocess.PIPE, text=True,
                            stdout=subprocess.PIPE, cwd=tmp_path,
                            env={**os.environ, "ADCC_PROGRESS": "log"},
                            preexec_fn=_default_sigint)  # fmt: skip
    lines = []
    try:
        for line in proc.stderr:  # progress: a line every 10 % (ADCC_PROGRESS=log)
            lines.append(line)
            if "%" in line:
                proc.send_signal(signal.SIGINT)
                break
        rest = proc.stderr.read()
        rc = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert any("%" in line for line in lines), "".join(lines)
    assert rc == 130, "".join(lines) + rest
    # after the progress lines (a line every 10 %), one line says it, without a traceback
    *progress, last = rest.splitlines() or [""]
    assert last.startswith(INTERRUPTED) and rest.endswith("\n"), rest
    assert all(line.startswith("adcc run long-run: ") for line in progress), rest
    assert snapshot(out) == before
    assert beside(out) == ["long.yaml"]
