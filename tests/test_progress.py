"""Progress on stderr (:mod:`adcc.progress`): a bar on a terminal, nothing in a pipe unless
``ADCC_PROGRESS=log``, nothing with ``--quiet``; the same for run, compare, sweep and study."""

from __future__ import annotations

import io

import pytest

from adcc.exceptions import ConfigError
from adcc.progress import Progress, progress_mode
from adcc.sweep.execute import SweepProgress


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize(
    ("setting", "tty", "enabled", "mode"),
    [("auto", True, True, "bar"), ("auto", False, True, "off"), ("log", False, True, "log"),
     ("log", True, True, "bar"), ("off", True, True, "off"), ("auto", True, False, "off"),
     ("log", False, False, "off")],
)  # fmt: skip
def test_the_mode_follows_the_stream_the_setting_and_quiet(monkeypatch, setting, tty, enabled,
                                                           mode):  # fmt: skip
    monkeypatch.setenv("ADCC_PROGRESS", setting)
    stream = Terminal() if tty else io.StringIO()
    assert progress_mode(stream, enabled) == mode


def test_a_bad_setting_names_the_variable(monkeypatch):
    monkeypatch.setenv("ADCC_PROGRESS", "loud")
    with pytest.raises(ConfigError, match="ADCC_PROGRESS: got 'loud', expected one of"):
        progress_mode(io.StringIO())


def test_a_terminal_gets_a_bar_rewritten_in_place_and_messages_above_it(monkeypatch):
    monkeypatch.delenv("ADCC_PROGRESS", raising=False)
    term = Terminal()
    bar = Progress("adcc compare x", 4, "controller", stream=term)
    bar.update(1)
    bar.write("adcc compare x [1/4] pd: ok")
    bar.update(3, failed=True)
    bar.close()
    text = term.getvalue()
    assert "\r" in text and "4/4" in text and "failed=1" in text
    assert "adcc compare x [1/4] pd: ok\n" in text


def test_a_pipe_gets_nothing_but_messages(monkeypatch):
    monkeypatch.delenv("ADCC_PROGRESS", raising=False)
    pipe = io.StringIO()
    bar = SweepProgress("adcc sweep s", 10, stream=pipe)
    for _ in range(10):
        bar.update({"status": "ok"})
    bar.write("a message")
    bar.close()
    assert pipe.getvalue() == "a message\n"


def test_a_log_counts_runs_and_failures(monkeypatch):
    monkeypatch.setenv("ADCC_PROGRESS", "log")
    monkeypatch.setattr(Progress, "LOG_EVERY", 0.0)
    log = io.StringIO()
    bar = SweepProgress("adcc sweep s", 20, done=5, stream=log)
    for k in range(15):
        bar.update({"status": "ok" if k % 5 else "diverged"})
    lines = log.getvalue().splitlines()
    assert lines[-1].startswith("adcc sweep s: 20/20 runs done (3 failed)")
    assert "\r" not in log.getvalue()
    done = [int(line.split(": ")[1].split("/")[0]) for line in lines]
    assert done == sorted(done) and len(done) == len(set(done)) <= 8  # every 10 % at most
